"""The 6-direction FCC box spline (fcc-box6): its reference checked on the lattice and for the
box spline's properties, its 16 points and why 12 fetches are the fewest, the kernel's lattice
samples, and its interpolating prefilter. Against the reference at random points on both
storages: test_fcc_filters.py; its derivatives: test_derivatives.py; its fetch count:
test_fetches.py. Programs: the sampling build of fcc-box6 on each storage, which
test_fcc_filters.py does already (the prefilter measures its weights through it)."""
import itertools

import numpy as np
import pytest

import bcl
from bcl.filters.prefilter import best_method
from support.references import (
    FCC6_LATTICE,
    FCC_OFFSETS,
    FETCHES,
    fcc_box6_kernel,
    index_to_world,
    world_to_index,
)
from support.tolerances import atol
from support.volumes import random_fcc

NAME = "fcc-box6"
DIRECTIONS = np.array([[1, 1, 0], [1, -1, 0], [1, 0, 1], [1, 0, -1], [0, 1, 1], [0, 1, -1]]) / 2


def lattice_near(reach: int = 2) -> np.ndarray:
    """Every FCC point (cube units) within `reach` of the origin along each axis."""
    grid = np.array(list(itertools.product(range(-reach, reach + 1), repeat=3)), float)
    return np.concatenate([grid + o for o in FCC_OFFSETS])


def test_reference_kernel_on_the_lattice():
    """Its samples derived by hand (support/references.py: FCC6_LATTICE); 13 nonzero, summing
    to 1."""
    d = np.array([p for p, _ in FCC6_LATTICE], float)
    want = np.array([v for _, v in FCC6_LATTICE])
    np.testing.assert_allclose(fcc_box6_kernel(d), want, rtol=0, atol=1e-15)
    assert np.count_nonzero(want) == 13 and want.sum() == pytest.approx(1)


def test_reference_is_a_symmetric_partition_of_unity_reproducing_linears():
    """At random points: the 48 signed permutations of the offset give the same value (the
    centring shift and the directions right), the translates over the lattice sum to 1 and
    their first moments to the point (linear reproduction)."""
    rng = np.random.default_rng(2)
    d = rng.uniform(-0.6, 0.6, size=(4, 3))
    ops = [np.eye(3)[list(p)] * s for p in itertools.permutations(range(3))
           for s in itertools.product((1, -1), repeat=3)]
    values = fcc_box6_kernel(np.concatenate([d @ m.T for m in ops])).reshape(len(ops), -1)
    assert values.min() > 0
    np.testing.assert_allclose(values, np.broadcast_to(values[0], values.shape), rtol=0,
                               atol=1e-14)
    lattice = lattice_near()
    for r in rng.uniform(-0.5, 0.5, size=(3, 3)):
        w = fcc_box6_kernel(r - lattice)
        assert w.sum() == pytest.approx(1, abs=1e-13)
        np.testing.assert_allclose(w @ lattice, r, rtol=0, atol=1e-13)


def nonzero_points(r) -> np.ndarray:
    """The lattice points whose M6 reaches r (reference weight above rounding)."""
    lattice = lattice_near()
    return lattice[fcc_box6_kernel(r - lattice) > 1e-12]


def cosets_of(points) -> list[np.ndarray]:
    """points split by coset (which coordinates are half-integers)."""
    frac = np.mod(points, 1.0)
    return [points[np.all(frac == o, axis=1)] for o in FCC_OFFSETS]


def degrees(points) -> list[int]:
    """Per point, how many of the others lie one cube edge away (a linear fetch's pair)."""
    gap = np.abs(points[:, None, :] - points[None, :, :]).sum(axis=2)
    return sorted(int(n) for n in np.count_nonzero(gap == 1, axis=1))


def test_sixteen_points_reach_every_point_and_twelve_fetches_are_the_fewest():
    """The support, |x_i| <= 1 and |x| + |y| + |z| <= 3/2 (volume 4, the sum of |det| over
    the direction triples), holds 16 lattice points around any point (density 4), 4 per
    coset. Where |d| sorted (d = r - nearest lattice point) has x + y + z > 1/2 each coset's
    four are a star, one point and three neighbours one cube edge away (degrees 1, 1, 1, 3):
    one linear fetch takes two of them at most, so that cell needs 4 x 3 = 12 fetches; below
    it three cosets' are squares (degrees 2, 2, 2, 2: two pairs)."""
    volume = sum(abs(np.linalg.det(t)) for t in itertools.combinations(DIRECTIONS, 3))
    assert volume == pytest.approx(4)
    assert FETCHES[NAME] == bcl.FILTERS[NAME].fetches == 12
    lattice = lattice_near()
    rng = np.random.default_rng(1)
    seen = set()
    for r in rng.uniform(-0.5, 0.5, size=(12, 3)):
        near = lattice[np.argmin(np.linalg.norm(lattice - r, axis=1))]
        outer = np.abs(r - near).sum() > 0.5
        points = nonzero_points(r)
        assert len(points) == 16 == 4 * volume
        shapes = [degrees(c) for c in cosets_of(points)]
        assert all(len(c) == 4 for c in cosets_of(points))
        if outer:
            assert shapes == [[1, 1, 1, 3]] * 4
        else:
            assert sorted(shapes) == [[1, 1, 1, 3]] + [[2, 2, 2, 2]] * 3
        seen.add(outer)
    assert seen == {False, True}


def test_kernel_samples_on_the_lattice(device, storage):
    """A unit sample at one coset-0 point reconstructs, at the lattice points around it, to
    the kernel's own lattice samples, FCC6_LATTICE (both storages)."""
    shape = (7, 7, 7)
    planes = [np.zeros(shape) for _ in range(4)]
    planes[0][3, 3, 3] = 1.0
    vol = bcl.FCCVolume(*planes, spacing=(0.6, 0.8, 1.1), origin=(0.4, -1.0, 1.5))
    d = np.array([p for p, _ in FCC6_LATTICE], float)
    pts = index_to_world(3 + d, vol.origin, vol.spacing).astype(np.float32)
    got = bcl.sample(vol, pts, NAME, device=device, storage=storage)
    np.testing.assert_allclose(got, [v for _, v in FCC6_LATTICE], rtol=0,
                               atol=atol(device, storage))


def test_interpolating_prefilter_reproduces_every_sample(device, storage):
    """Its symbol on the lattice, 1/2 + (1/24) sum over the 12 neighbours of cos(w . p), is at
    least 1/2 - 4/24 = 1/3 (the neighbours' cosines sum to -4 at the least), so the 4 x 4
    per-frequency system is invertible: bcl.prefilter's coefficients reconstruct to every
    sample of every coset, borders included."""
    assert not bcl.FILTERS[NAME].interpolating
    assert best_method(NAME, device) == "interpolating"
    vol = random_fcc()
    coeffs = bcl.prefilter(vol, NAME, device=device)
    assert coeffs.coefficients_for == NAME and isinstance(coeffs, bcl.FCCVolume)
    k, j, i = (g.ravel() for g in np.meshgrid(*map(np.arange, vol.shape), indexing="ij"))
    r = np.concatenate([np.stack([i, j, k], axis=1) + o for o in FCC_OFFSETS])
    pts = index_to_world(r, vol.origin, vol.spacing).astype(np.float32)
    assert np.abs(world_to_index(pts, vol.origin, vol.spacing) - r).max() < 1e-5
    got = bcl.sample(coeffs, pts, NAME, device=device, storage=storage)
    want = np.concatenate([p.ravel() for p in vol.planes])
    scale = max(1.0, max(float(np.abs(p).max()) for p in coeffs.planes))
    np.testing.assert_allclose(got, want, rtol=0, atol=max(2e-5, atol(device, storage) * scale))

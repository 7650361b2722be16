"""Each filter against its independent reference (tests/reference.py), and the properties the
filters must have: partition of unity, linear reproduction, interpolation, border behaviour."""
import itertools

import numpy as np
import pytest

import bcl
from bcl.filters.registry import filters_for, get_filter
from support.coverage import FULL, REPRESENTATIVE, filter_storage_cases, tiered
from support.references import index_to_world, reference, reference_subset, world_to_index
from support.tolerances import atol
from support.volumes import random_bcc

BCC_FILTERS = filters_for("bcc")
INTERPOLATING = [n for n in BCC_FILTERS if bcl.FILTERS[n].interpolating]


def points_for(volume, r) -> np.ndarray:
    """float32 world points for a-index positions r, and r recomputed from those points."""
    pts = index_to_world(r, volume.origin, volume.spacing).astype(np.float32)
    return pts, world_to_index(pts, volume.origin, volume.spacing)


def check(volume, name, r, device, storage):
    pts, r_exact = points_for(volume, r)
    got = bcl.sample(volume, pts, name, device=device, storage=storage)
    keep = reference_subset(name, len(r))
    want = reference(name, volume, r_exact[keep])
    assert got.dtype == np.float32 and got.shape == (len(r),)
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got[keep], want, rtol=0, atol=atol(device, storage))


# every filter on buffers and one per storage path on images in the first tier, the
# second shape (odd and even sizes) with the filters that stand for the others
@pytest.mark.parametrize("name, storage, shape", tiered(
    [(n, s, shape) for n in BCC_FILTERS for s in ("buffer", "image")
     for shape in ((7, 9, 11), (6, 5, 8))],
    lambda c: (c[0], c[1]) in set(filter_storage_cases(BCC_FILTERS))
    and (c[2] == (7, 9, 11) or c[0] in REPRESENTATIVE)))
def test_bcc_filter_matches_reference(name, shape, device, storage):
    vol = random_bcc(shape=shape, seed=shape[0])
    nz, ny, nx = shape
    rng = np.random.default_rng(2)
    r = rng.uniform([-1.5, -1.5, -1.5], [nx + 0.5, ny + 0.5, nz + 0.5], size=(3000, 3))
    check(vol, name, r, device, storage)


@pytest.mark.parametrize("name", filters_for("cc"))
def test_cc_filters_match_their_references(name, device, storage):
    rng = np.random.default_rng(3)
    vol = bcl.CCVolume(rng.random((5, 8, 13)), spacing=(0.3, 1.1, 0.6), origin=(4, -2, 0.5))
    r = rng.uniform(-1.5, 13.5, size=(3000, 3)) * [1, 8 / 13, 5 / 13]
    check(vol, name, r, device, storage)


@pytest.mark.parametrize("name", BCC_FILTERS)
def test_singular_points_are_finite_and_exact(name, volume, device, storage):
    """Points on faces, edges and vertices of the tetrahedra (multiples of 1/8 of a cell,
    ties between |d| components, zero components, |d| = 1/2): the removable singularity of
    Eq. 19 must give the limit value, never NaN or inf."""
    grid = np.arange(2.0, 4.01, 0.125)
    r = np.array(list(itertools.product(grid, repeat=3)))
    check(volume, name, r, device, storage)


@pytest.mark.parametrize("name", BCC_FILTERS)
def test_partition_of_unity(name, device, storage):
    shape = (6, 7, 5)
    vol = bcl.BCCVolume(np.full(shape, 0.75), np.full(shape, 0.75), spacing=0.4)
    pts = np.random.default_rng(4).uniform(-3, 5, size=(2000, 3))
    got = bcl.sample(vol, pts, name, device=device, storage=storage)
    np.testing.assert_allclose(got, 0.75, rtol=0, atol=atol(device, storage))


@pytest.mark.parametrize("name", BCC_FILTERS + filters_for("cc"))
def test_linear_functions_are_reproduced(name, device, storage):
    def lin(x, y, z):
        return 0.3 + 0.5 * x - 0.2 * y + 0.1 * z

    bounds = ((-1, 2), (0, 1.5), (-2, 1))
    cls = bcl.CCVolume if bcl.FILTERS[name].lattice == "cc" else bcl.BCCVolume
    vol = cls.from_function(lin, (9, 8, 10), bounds)
    rng = np.random.default_rng(5)
    # `reach` cells inside the box of a: nearer the faces, clamped samples enter (not linear).
    h = np.array(vol.spacing) * bcl.FILTERS[name].reach
    lo, hi = np.array(bounds)[:, 0] + h, np.array(bounds)[:, 1] - h
    pts = rng.uniform(lo, hi, size=(3000, 3)).astype(np.float32)
    got = bcl.sample(vol, pts, name, device=device, storage=storage)
    np.testing.assert_allclose(got, lin(*pts.astype(np.float64).T), rtol=0,
                               atol=3 * atol(device, storage))


def test_the_interpolating_filters_are_those_known_to_interpolate():
    assert set(INTERPOLATING) == {"box-nearest", "box-linear", "dc-linear", "cwb-linear"}


@pytest.mark.parametrize("name", INTERPOLATING)
def test_interpolating_filters_hit_the_samples(name, volume, device, storage):
    nz, ny, nx = volume.shape
    k, j, i = (g.ravel() for g in np.meshgrid(*map(np.arange, volume.shape), indexing="ij"))
    ra = np.stack([i, j, k], axis=1).astype(np.float64)
    for r, samples in ((ra, volume.a[k, j, i]), (ra + 0.5, volume.b[k, j, i])):
        pts, _ = points_for(volume, r)
        got = bcl.sample(volume, pts, name, device=device, storage=storage)
        np.testing.assert_allclose(got, samples, rtol=0, atol=atol(device, storage))


def test_bspline_is_not_interpolating(volume, device):
    """A sanity check that the B-spline reference is not secretly the box spline."""
    pts, _ = points_for(volume, np.array([[3.0, 4.0, 2.0]]))
    got = bcl.sample(volume, pts, "bspline-linear", device=device, storage="buffer")
    assert abs(got[0] - volume.a[2, 4, 3]) > 1e-3


def test_box_nearest_equals_box_linear(volume, device, storage):
    pts = np.random.default_rng(6).uniform(-2, 12, size=(5000, 3))
    near = bcl.sample(volume, pts, "box-nearest", device=device, storage=storage)
    lin = bcl.sample(volume, pts, "box-linear", device=device, storage=storage)
    np.testing.assert_allclose(near, lin, rtol=0, atol=2 * atol(device, storage))


@pytest.mark.parametrize("name", ["box-linear", "box-nearest", "bspline-linear",
                                  "box-quintic-nearest", "box-quintic"])
def test_border_is_clamp_to_edge_far_outside(name, device, storage):
    """Far outside, values are those of the clamp-extended lattice: finite and exact.
    Power-of-two spacing keeps the float32 world-to-index step exact at 1e5 cells."""
    volume = random_bcc(spacing=(0.5, 0.25, 2.0), origin=(-1.0, 0.5, 2.0))
    r = np.array([[-40.3, 2.2, 3.1], [5.5, -17.25, 1.0], [2.0, 3.0, 250.75],
                  [-1e4, -1e4, -1e4], [1e5 + 0.3, 4.4, -2.6], [10.9, 8.9, 6.9]])
    check(volume, name, r, device, storage)


@pytest.mark.parametrize("name", ["cwb-linear:lam=0.25", "cwb-cubic:lam=1",
                                  pytest.param("cwb-cubic:lam=0.5", marks=FULL)])
def test_parameters_reach_the_kernel(name, volume, device, storage):
    rng = np.random.default_rng(11)
    r = rng.uniform(-1.5, 12.5, size=(2000, 3)) * [1, 9 / 11, 7 / 11]
    check(volume, name, r, device, storage)


def test_cwb_linear_interpolates_only_at_lambda_one(volume, device):
    k, j, i = 3, 4, 2
    pts, _ = points_for(volume, np.array([[i, j, k]], float))
    assert bcl.sample(volume, pts, "cwb-linear", device=device)[0] == pytest.approx(
        volume.a[k, j, i], abs=2e-5)
    far = bcl.sample(volume, pts, "cwb-linear:lam=0.25", device=device)[0]
    assert abs(far - volume.a[k, j, i]) > 1e-3
    assert not bcl.FILTERS["cwb-linear"].with_params(lam=0.25).interpolating


def test_filter_objects_and_specs_agree(volume, device):
    pts = np.random.default_rng(12).uniform(0, 6, size=(300, 3))
    by_name = bcl.sample(volume, pts, "cwb-cubic:lam=0.5", device=device)
    by_object = bcl.sample(volume, pts, bcl.FILTERS["cwb-cubic"].with_params(lam=0.5),
                           device=device)
    np.testing.assert_array_equal(by_name, by_object)
    assert bcl.FILTERS["cwb-cubic"].with_params(lam=0.5).label == "cwb-cubic:lam=0.5"


def test_spec_names_the_filter_exactly():
    """spec (what a coefficient volume records) round-trips; label rounds for display."""
    f = bcl.FILTERS["cwb-cubic"].with_params(lam=0.123456789)
    assert f.spec == "cwb-cubic:lam=0.123456789" and f.label == "cwb-cubic:lam=0.123457"
    assert get_filter(f.spec).param("lam") == 0.123456789
    assert bcl.FILTERS["cwb-cubic"].with_params(lam=1).spec == "cwb-cubic"


@pytest.mark.parametrize("spec, words", [
    ("cwb-linear:lam=0", "lam must be a number in (0, 1]"),
    ("cwb-linear:lam=1.5", "lam must be a number in (0, 1]"),
    ("cwb-linear:lam=nan", "lam must be a number in (0, 1]"),
    ("cwb-linear:mu=1", "has no parameter 'mu'"),
    ("box-linear:lam=1", "has no parameter 'lam'"),
    ("cwb-cubic:lam", "NAME=NUMBER"),
    ("cwb-cubic:lam=x", "NAME=NUMBER"),
])
def test_bad_filter_parameters(spec, words, volume, device):
    with pytest.raises(ValueError) as err:
        bcl.sample(volume, [[1.0, 1.0, 1.0]], spec, device=device)
    assert words in str(err.value)

"""The quintic box spline (box-quintic-nearest, box-quintic): its definition checked through
the reference, the kernels' lattice samples, polynomial reproduction, symmetry and the two
variants against each other. Against the reference at random points, on faces and vertices
and far outside: the registry-driven tests of test_filters.py."""
import itertools

import numpy as np
import pytest

import bcl
from support.references import (
    QUARTIC7_LATTICE,
    QUINTIC_LATTICE,
    box_quintic_by_quadrature,
    box_quintic_kernel,
)
from support.tolerances import atol

QUINTIC = ["box-quintic-nearest", "box-quintic"]
# The 7-direction quartic box spline has the same second moments (1/6 per axis: M4's 1/12
# plus the unit cube's 1/12) and the same 48 symmetries: the tests of both properties cover it.
SAME_MOMENTS = [*QUINTIC, "box-quartic7"]

# Each kernel's samples on the lattice (support/references.py derives them).
LATTICE_SAMPLES = {"box-quintic-nearest": QUINTIC_LATTICE, "box-quintic": QUINTIC_LATTICE,
                   "box-quartic7": QUARTIC7_LATTICE}


def test_reference_kernel_on_the_lattice():
    d = np.array([p for p, _ in QUINTIC_LATTICE], float)
    want = np.array([v for _, v in QUINTIC_LATTICE])
    np.testing.assert_allclose(box_quintic_kernel(d), want, rtol=0, atol=1e-15)


def test_reference_is_the_convolution_of_two_linear_box_splines():
    """The segment construction of the reference against 2 int M4(u) M4(d - u) du by
    quadrature (its own error, Richardson-extrapolated, is about 5e-6 here)."""
    d = np.array([[0.31, 0.67, -0.21], [1.23, 0.41, 0.17], [0.05, 0.02, 0.01],
                  [-0.8, 0.45, 0.3], [1.7, 0.1, -0.05]])
    np.testing.assert_allclose(box_quintic_kernel(d), box_quintic_by_quadrature(d),
                               rtol=0, atol=2e-5)


def unit_volume(a, b):
    """Index coordinates = world coordinates."""
    return bcl.BCCVolume(a, b, spacing=1.0, origin=(0.0, 0.0, 0.0))


@pytest.mark.parametrize("lattice", ["a", "b"])
@pytest.mark.parametrize("name", list(LATTICE_SAMPLES))
def test_kernel_samples_on_the_lattice(name, lattice, device, storage):
    """One sample 1 among zeros: the filter read at lattice points around it is its kernel
    there (M8; M7 for box-quartic7)."""
    zero, one = np.zeros((9, 9, 9)), np.zeros((9, 9, 9))
    one[4, 4, 4] = 1.0
    vol = unit_volume(one, zero) if lattice == "a" else unit_volume(zero, one)
    centre = np.full(3, 4.0 if lattice == "a" else 4.5)
    pts = centre + np.array([p for p, _ in LATTICE_SAMPLES[name]], float)
    got = bcl.sample(vol, pts, name, device=device, storage=storage)
    want = [v for _, v in LATTICE_SAMPLES[name]]
    np.testing.assert_allclose(got, want, rtol=0, atol=atol(device, storage))


def interior(n, count, seed, margin=2.0):
    """Points whose samples all lie inside an n^3 x 2 volume (the support reaches 2 cells)."""
    return np.random.default_rng(seed).uniform(margin, n - 1 - margin, size=(count, 3))


@pytest.mark.parametrize("name", SAME_MOMENTS)
def test_cubics_come_out_as_p_plus_laplacian_over_12(name, device, storage):
    """Approximation order 4: for every cubic p the samples p(k) reconstruct to p + Lap p / 12
    (the second moment of M8 is 1/6 per axis, odd moments vanish): linear functions and
    harmonic cubics (xyz, x^2 - y^2) exactly, |x|^2 up to + 1/2. The spline is not an
    interpolator, but with a prefilter it reproduces cubics."""
    n = 12
    c = (n - 1) / 2
    rng = np.random.default_rng(9)
    coef = rng.uniform(-1, 1, size=(4, 4, 4)) * 0.02
    coef[np.add.outer(np.add.outer(np.arange(4), np.arange(4)), np.arange(4)) > 3] = 0

    def p(x, y, z):
        return np.polynomial.polynomial.polyval3d(x - c, y - c, z - c, coef)

    def laplacian(x, y, z):
        total = 0
        for axis in range(3):
            d2 = np.polynomial.polynomial.polyder(coef, 2, axis=axis)
            total = total + np.polynomial.polynomial.polyval3d(x - c, y - c, z - c, d2)
        return total

    k, j, i = np.meshgrid(*[np.arange(n)] * 3, indexing="ij")
    vol = unit_volume(p(i, j, k), p(i + 0.5, j + 0.5, k + 0.5))
    r = interior(n, 2000, 3)
    got = bcl.sample(vol, r, name, device=device, storage=storage)
    want = p(*r.T) + laplacian(*r.T) / 12
    scale = np.abs(want).max()
    np.testing.assert_allclose(got, want, rtol=0, atol=3 * atol(device, storage) * scale)
    assert np.abs(laplacian(*r.T)).max() > 0.05      # the test would see a missing term


@pytest.mark.parametrize("name", SAME_MOMENTS)
def test_symmetries(name, device, storage):
    """Swapping axes of the data swaps them in the result everywhere (clamping commutes); a
    point reflection of the data reflects the result at interior points."""
    n = 8
    rng = np.random.default_rng(4)
    a, b = rng.random((n, n, n)), rng.random((n, n, n))
    r = rng.uniform(-2, n + 1, size=(1500, 3))
    base = bcl.sample(unit_volume(a, b), r, name, device=device, storage=storage)
    tol = 2 * atol(device, storage)
    swapped = unit_volume(a.transpose(2, 1, 0), b.transpose(2, 1, 0))   # x <-> z
    got = bcl.sample(swapped, r[:, ::-1], name, device=device, storage=storage)
    np.testing.assert_allclose(got, base, rtol=0, atol=tol)
    # r -> (n - 1) - r maps a[i] to a[n-1-i] and b[i] (at i + 1/2) to b[n-2-i]; b's last
    # layer wraps to garbage that interior points never reach.
    flipped = unit_volume(a[::-1, ::-1, ::-1], np.roll(b[::-1, ::-1, ::-1], -1, axis=(0, 1, 2)))
    inner = interior(n, 1500, 5, margin=2.5)
    got = bcl.sample(flipped, (n - 1) - inner, name, device=device, storage=storage)
    want = bcl.sample(unit_volume(a, b), inner, name, device=device, storage=storage)
    np.testing.assert_allclose(got, want, rtol=0, atol=tol)


def test_nearest_and_linear_fetches_agree(volume, device, storage):
    """The 16-fetch scheme is the 32-fetch sum regrouped: random points in and around the
    volume and the 1/8-grid of faces, edges and vertices of the tetrahedra."""
    grid = np.arange(2.0, 4.01, 0.125)
    r = np.concatenate([np.random.default_rng(6).uniform(-3, 13, size=(5000, 3)),
                        np.array(list(itertools.product(grid, repeat=3)))])
    pts = np.asarray(volume.origin) + r * np.asarray(volume.spacing)
    near = bcl.sample(volume, pts, "box-quintic-nearest", device=device, storage=storage)
    lin = bcl.sample(volume, pts, "box-quintic", device=device, storage=storage)
    assert np.all(np.isfinite(near)) and np.all(np.isfinite(lin))
    np.testing.assert_allclose(near, lin, rtol=0, atol=2 * atol(device, storage))


def test_is_not_interpolating(volume, device):
    k, j, i = 3, 4, 2
    pts = np.asarray(volume.origin) + np.array([[i, j, k]]) * np.asarray(volume.spacing)
    got = bcl.sample(volume, pts, "box-quintic", device=device)[0]
    assert abs(got - volume.a[k, j, i]) > 1e-3
    assert not bcl.FILTERS["box-quintic"].interpolating

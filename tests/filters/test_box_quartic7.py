"""The 7-direction quartic box spline (box-quartic7): its reference checked on the lattice and
against brute-force quadrature, its 30 points, and its prefilter (singular: the
quasi-interpolant only). Against the reference at random points, on faces and vertices,
partition of unity and linear reproduction: the registry-driven tests of test_filters.py;
the kernel's lattice samples, cubics and symmetries: test_box_quintic.py (the same second
moments); its derivatives: test_derivatives.py; its fetch count: test_fetches.py."""
import itertools

import numpy as np
import pytest

import bcl
from support.references import FETCHES, QUARTIC7_LATTICE, box_kernel, box_quartic7_kernel

NAME = "box-quartic7"


def test_reference_kernel_on_the_lattice():
    """Its samples derived by hand (support/references.py: QUARTIC7_LATTICE); the kernel's
    own: test_box_quintic.py, test_kernel_samples_on_the_lattice."""
    d = np.array([p for p, _ in QUARTIC7_LATTICE], float)
    want = np.array([v for _, v in QUARTIC7_LATTICE])
    np.testing.assert_allclose(box_quartic7_kernel(d), want, rtol=0, atol=1e-15)


def test_reference_is_the_cube_average_of_the_linear_box_spline():
    """The axis-segment construction of the reference against int_cube M4(d - t) dt by the
    midpoint rule on n^3 cells, Richardson-extrapolated from n = 128 and 64 (its own error
    is at most 3e-6 at these points)."""
    d = np.array([[0.31, 0.67, -0.21], [1.23, 0.41, 0.17], [0.05, 0.02, 0.01],
                  [-0.8, 0.45, 0.3], [1.3, 0.1, -0.05]])

    def midpoint(m):
        c = (np.arange(m) + 0.5) / m - 0.5
        t = np.stack(np.meshgrid(c, c, c, indexing="ij"), axis=-1).reshape(-1, 3)
        return np.array([box_kernel(p - t).mean() for p in d])

    want = (4 * midpoint(128) - midpoint(64)) / 3
    np.testing.assert_allclose(box_quartic7_kernel(d), want, rtol=0, atol=5e-6)


def test_thirty_points_reach_every_point():
    """The support, |x_i| < 3/2 and |x_i| + |x_j| < 2 (volume 15, the sum of |det| over the
    direction triples), holds 30 lattice points around any point (density 2): counted where
    the reference is nonzero, at random points, as the kernel fetches them."""
    directions = np.vstack([[[1, -1, -1], [-1, 1, -1], [-1, -1, 1], [1, 1, 1]], 2 * np.eye(3)]) / 2
    volume = sum(abs(np.linalg.det(t)) for t in itertools.combinations(directions, 3))
    assert volume == pytest.approx(15)
    grid = np.array(list(itertools.product(range(-2, 3), repeat=3)), float)
    lattice = np.concatenate([grid, grid - 0.5])      # every point within 3/2 of [-1/2, 1/2]^3
    for r in np.random.default_rng(1).uniform(-0.5, 0.5, size=(2, 3)):
        assert np.count_nonzero(box_quartic7_kernel(r - lattice) > 1e-12) == 30
    assert FETCHES[NAME] == bcl.FILTERS[NAME].fetches == 2 * volume


def test_no_interpolating_prefilter_but_a_quasi_one(volume, device):
    """The checkerboard reconstructs to 0 (LATTICE_SAMPLES), so the interpolating prefilter
    is refused as singular; the quasi-interpolant brings the samples closer than the spline
    alone does."""
    assert not bcl.FILTERS[NAME].interpolating
    with pytest.raises(ValueError, match="no interpolating prefilter"):
        bcl.prefilter(volume, NAME, device=device)
    coeffs = bcl.prefilter(volume, NAME, method="quasi", device=device)
    assert coeffs.coefficients_for == NAME
    k, j, i = np.meshgrid(*[np.arange(3, 6)] * 3, indexing="ij")
    pts = np.asarray(volume.origin) + np.stack([i, j, k], -1).reshape(-1, 3) * volume.spacing
    want = volume.a[k, j, i].ravel()
    plain = np.abs(bcl.sample(volume, pts, NAME, device=device) - want).max()
    quasi = np.abs(bcl.sample(coeffs, pts, NAME, device=device) - want).max()
    assert quasi < plain / 2

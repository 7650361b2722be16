"""bcl.prefilter on FCC volumes: the 4 x 4 per-frequency solve against a dense matrix built
point by point, the FCC B-splines' quasi-interpolant and the cosine-weighted ones' exact
prefilters against the filters' references (tests/support/references.py: numpy, no kernel).
Programs: the FCC filters on the buffer and image storages and fcc-cwb-linear at lam = 0.5 on
buffers, the builds tests/filters/test_fcc_filters.py does already; fcc-cwb-cubic at lam = 0.5
on buffers (its stencil) in the second tier."""
import itertools

import numpy as np
import pytest

import bcl
from bcl.filters.prefilter import QUASI_TERMS, PeriodicInverse, best_method, solve
from bcl.filters.registry import filters_for
from bcl.filters.stencil import Stencil
from support.coverage import FULL
from support.references import FCC_OFFSETS, index_to_world, reference
from support.tolerances import atol
from support.volumes import random_fcc

FCC_FILTERS = filters_for("fcc")
# the mean of the cosets' own B-splines: singular, quasi-interpolants only (fcc-box6 has an
# interpolating prefilter: test_fcc_box6.py)
FCC_BSPLINES = ["fcc-trilinear", "fcc-tricubic"]


def coset_index_points(shape) -> np.ndarray:
    """a-index positions (x, y, z) of every point of coset 0, then 1, 2, 3 of `shape`."""
    k, j, i = (g.ravel() for g in np.meshgrid(*map(np.arange, shape), indexing="ij"))
    r = np.stack([i, j, k], axis=1).astype(np.float64)
    return np.concatenate([r + o for o in FCC_OFFSETS])


def reference_at_lattice(name: str, planes) -> list[np.ndarray]:
    """The reference of `name` at every lattice point of coefficient planes c0..c3."""
    shape = planes[0].shape
    values = reference(name, bcl.FCCVolume(*planes), coset_index_points(shape))
    return [v.reshape(shape) for v in np.split(values, 4)]


@pytest.mark.parametrize("name", FCC_BSPLINES)
def test_fcc_b_splines_have_no_interpolating_prefilter(name, device):
    """Coefficients constant on each coset and summing to 0 come back as 0 at every lattice
    point (each coset's interpolant reproduces its constant; the mean cancels): no
    coefficients reproduce such samples, so bcl refuses and offers the quasi-interpolant."""
    shape = (4, 5, 6)
    pattern = [np.full(shape, v) for v in (1.0, -1.0, 0.5, -0.5)]
    for values in reference_at_lattice(name, pattern):
        np.testing.assert_allclose(values, 0.0, rtol=0, atol=1e-12)
    assert best_method(name, device) == "quasi"
    with pytest.raises(ValueError, match="has no interpolating prefilter") as err:
        bcl.prefilter(random_fcc(), name, device=device)
    assert "(c0, c1, c2, c3) = (" in str(err.value) and "method='quasi'" in str(err.value)


@pytest.mark.parametrize("terms", [1, QUASI_TERMS])
@pytest.mark.parametrize("name", FCC_BSPLINES)
def test_quasi_interpolant_leaves_the_documented_residual(name, terms, device, storage):
    """s - K c = (1 - K)^(terms + 1) s at every point of every coset, borders included,
    with K the reference and K c sampled through the kernels."""
    vol = random_fcc()
    c = bcl.prefilter(vol, name, method="quasi", terms=terms, device=device)
    assert c.coefficients_for == name and isinstance(c, bcl.FCCVolume)
    assert (c.shape, c.spacing, c.origin) == (vol.shape, vol.spacing, vol.origin)
    residual = [p.astype(np.float64) for p in vol.planes]
    for _ in range(terms + 1):
        residual = [r - k for r, k in zip(residual, reference_at_lattice(name, residual))]
    pts = index_to_world(coset_index_points(vol.shape), vol.origin, vol.spacing)
    got = bcl.sample(c, pts.astype(np.float32), name, device=device, storage=storage)
    samples = np.concatenate([p.ravel() for p in vol.planes])
    want = np.concatenate([r.ravel() for r in residual])
    scale = max(1.0, max(float(np.abs(p).max()) for p in c.planes))
    np.testing.assert_allclose(samples - got, want, rtol=0,
                               atol=max(2e-5, atol(device, storage) * scale))


@pytest.mark.parametrize("name", FCC_BSPLINES)
def test_quasi_interpolant_gain_is_terms_plus_one(name, device):
    """A lost pattern (constant per coset, summing to 0) is amplified terms + 1 times."""
    shape = (4, 5, 6)
    values = (1.0, -1.0, 0.25, -0.25)
    vol = bcl.FCCVolume(*(np.full(shape, v) for v in values))
    c = bcl.prefilter(vol, name, method="quasi", terms=3, device=device)
    for plane, v in zip(c.planes, values):
        np.testing.assert_allclose(plane, 4.0 * v, rtol=0, atol=1e-6)


# The cosine-weighted FCC B-splines' exact prefilters: fcc-cwb-cubic decoupled at lam = 1 (each
# coset's own cubic B-spline prefilter), both coupling the cosets below it (the weights of the
# other cosets, (1 - lam) / 4, are no longer 0). fcc-cwb-linear interpolates at lam = 1.
EXACT = ["fcc-cwb-cubic", "fcc-cwb-linear:lam=0.5",
         pytest.param("fcc-cwb-cubic:lam=0.5", marks=FULL)]


@pytest.mark.parametrize("name", EXACT)
def test_cosine_weighted_fcc_prefilters_reproduce_the_samples(name, device):
    """K c = s at every point of every coset, borders included, with K the reference."""
    vol = random_fcc(seed=21)
    assert best_method(name, device) == "interpolating"
    c = bcl.prefilter(vol, name, device=device)
    assert c.coefficients_for == name and isinstance(c, bcl.FCCVolume)
    for got, want in zip(reference_at_lattice(name, c.planes), vol.planes, strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-5)


def test_the_cosine_weighted_fcc_linear_needs_no_prefilter_at_lam_1(device):
    assert best_method("fcc-cwb-linear", device) is None
    with pytest.raises(ValueError, match="interpolates the samples already"):
        bcl.prefilter(random_fcc(), "fcc-cwb-linear", device=device)


@pytest.mark.parametrize("name", ["fcc-cwb-cubic",
                                  pytest.param("fcc-cwb-cubic:lam=0.5", marks=FULL)])
def test_prefiltered_cosine_weighted_fcc_cubic_reproduces_cubics(name, device):
    """Order 4: from the samples of a cubic polynomial the prefiltered filter (its reference)
    gives the polynomial between the lattice points away from the faces (the exact prefilter
    is global: its border effect decays by about 0.27 a cell), which the filter alone does not
    (it misses by the B-spline's (h^2 / 6) Laplacian p)."""
    def cubic(x, y, z):
        return 0.3 * x**3 - 0.2 * x * y * z + 0.1 * y**2 * z + 0.05 * z**3 - x * y + 0.4

    vol = bcl.FCCVolume.from_function(cubic, (16, 16, 16), ((-1, 1), (-1.2, 1.1), (-0.9, 1)))
    nz, ny, nx = vol.shape
    r = np.random.default_rng(3).uniform(6, [nx - 7, ny - 7, nz - 7], size=(200, 3))
    truth = cubic(*index_to_world(r, vol.origin, vol.spacing).T)
    c = bcl.prefilter(vol, name, device=device)
    np.testing.assert_allclose(reference(name, c, r), truth, rtol=0, atol=1e-4)
    assert np.abs(reference(name, vol, r) - truth).max() > 5e-4


# An invertible FCC stencil written out: each point keeps 0.6 of its own coefficient and takes
# its 12 nearest neighbours (4 on each other coset, at distance sqrt(2)/2) with weights that
# differ by direction (so a transposed or mirrored system fails); the neighbours' weights sum
# to at most 0.42 < 0.6, so H(w) is invertible at every frequency.
def neighbour_weight(v) -> float:
    return 0.02 + 0.01 * (v[0] > 0) + 0.005 * (v[2] > 0)


def fcc_stencil() -> Stencil:
    rows = []
    for t, s in itertools.product(range(4), repeat=2):
        if t == s:
            rows.append((((0, 0, 0), 0.6),))
            continue
        taps = []
        for d in itertools.product((-1, 0, 1), repeat=3):   # (x, y, z) index steps
            v = np.array(d) + FCC_OFFSETS[s] - FCC_OFFSETS[t]
            if np.isclose(v @ v, 0.5):
                taps.append(((d[2], d[1], d[0]), neighbour_weight(v)))
        assert len(taps) == 4
        rows.append(tuple(taps))
    return Stencil("fcc-test-stencil", tuple(tuple(rows[4 * t: 4 * t + 4]) for t in range(4)))


def dense_matrix(shape, index) -> np.ndarray:
    """K as a matrix over the 4 planes' points, one row per point, built tap by tap with
    the neighbour's index mapped by `index` (clamp-to-edge or periodic wrap), from the
    definition of the neighbours rather than from the Stencil's taps."""
    n = int(np.prod(shape))
    k = np.zeros((4 * n, 4 * n))
    for t, m in itertools.product(range(4), np.ndindex(*shape)):
        row = t * n + np.ravel_multi_index(m, shape)
        k[row, row] += 0.6
        for s in set(range(4)) - {t}:
            for d in itertools.product((-1, 0, 1), repeat=3):
                v = np.array(d) + FCC_OFFSETS[s] - FCC_OFFSETS[t]
                if np.isclose(v @ v, 0.5):
                    at = index(np.array(m) + np.array(d[::-1]), np.array(shape))
                    k[row, s * n + np.ravel_multi_index(tuple(at), shape)] += \
                        neighbour_weight(v)
    return k


def test_the_4x4_solve_matches_a_dense_solve_with_clamped_borders():
    """bcl's solve (FFT preconditioner, BiCGSTAB on the clamp-to-edge operator) against
    np.linalg.solve of the dense matrix, in float64."""
    shape = (4, 5, 6)
    samples = [np.random.default_rng(s).random(shape) for s in range(4)]
    k = dense_matrix(shape, lambda m, n: np.clip(m, 0, n - 1))
    want = np.linalg.solve(k, np.concatenate([p.ravel() for p in samples]))
    got = solve(fcc_stencil(), samples)
    np.testing.assert_allclose(np.concatenate([p.ravel() for p in got]), want, rtol=0,
                               atol=1e-8)


def test_the_per_frequency_4x4_inverse_matches_a_dense_periodic_solve():
    """The FFT inverse alone (the transfer matrix inverted per frequency), on a periodic
    lattice, against the dense periodic system: float32 (the preconditioner's precision)."""
    shape = (4, 5, 6)
    samples = [np.random.default_rng(10 + s).random(shape) for s in range(4)]
    k = dense_matrix(shape, lambda m, n: m % n)
    want = np.linalg.solve(k, np.concatenate([p.ravel() for p in samples]))
    inverse = PeriodicInverse(fcc_stencil(), shape, extend=lambda p, i: p, period=shape)
    got = inverse(samples)
    np.testing.assert_allclose(np.concatenate([p.ravel() for p in got]), want, rtol=0,
                               atol=2e-6)

"""bcl.prefilter against references written differently from it.

Which filters have which prefilter is decided here from the registry and the independent
references (tests/support/references.py): each filter's weights at the lattice points come
from its reference evaluated on delta volumes (float64 numpy, no kernel), its transfer
matrix from direct sums of complex exponentials (no FFT). Then: where that matrix is the
identity the filter interpolates and a prefilter is refused; where it is singular (some
frequency is lost) an exact prefilter is refused and the quasi-interpolant's properties
hold; everywhere else the prefiltered volume, sampled through the kernels, reproduces the
samples at every lattice point, borders included.
"""
import dataclasses
import itertools

import numpy as np
import pytest
from scipy.ndimage import spline_filter, spline_filter1d

import bcl
from bcl.filters.prefilter import MAX_GAIN, QUASI_TERMS, solve
from bcl.filters.registry import FILTERS, filters_for, get_filter
from bcl.filters.stencil import Stencil, stencil
from bcl.report.accuracy import interior_points
from support.references import index_to_world, reference
from support.tolerances import atol
from support.volumes import random_bcc

SIZE = 9        # delta volumes: 9^3 per sub-lattice, the delta at the centre
FRACTIONS = (0.25, 0.5, 1.0)   # parameter values tried: low + fraction * (high - low)


def specs() -> list[str]:
    """Every registered BCC filter; one with parameters at each fraction of their range."""
    out = []
    for name in filters_for("bcc"):
        f = FILTERS[name]
        if not f.params:
            out.append(name)
        for fraction in FRACTIONS if f.params else ():
            values = {p.name: p.low + fraction * (p.high - p.low) for p in f.params}
            out.append(f.with_params(**values).spec)
    return out


def lattice_index_points(shape) -> np.ndarray:
    """a-index positions (x, y, z) of every a point, then every b point, of `shape`."""
    k, j, i = (g.ravel() for g in np.meshgrid(*map(np.arange, shape), indexing="ij"))
    ra = np.stack([i, j, k], axis=1).astype(np.float64)
    return np.concatenate([ra, ra + 0.5])


def reference_at_lattice(spec: str, a: np.ndarray, b: np.ndarray) -> list[np.ndarray]:
    """The reference of `spec` at every lattice point of coefficient planes (a, b)."""
    vol = bcl.BCCVolume(a, b)
    values = reference(spec, vol, lattice_index_points(a.shape))
    return [v.reshape(a.shape) for v in np.split(values, 2)]


def reference_weights(spec: str) -> dict:
    """{(target, source): {offset (dz, dy, dx): weight}} from deltas through the reference."""
    centre = SIZE // 2
    weights = {}
    for source in range(2):
        planes = [np.zeros((SIZE,) * 3), np.zeros((SIZE,) * 3)]
        planes[source][centre, centre, centre] = 1.0
        for target, v in enumerate(reference_at_lattice(spec, *planes)):
            assert np.all(v[[0, -1]] == 0) and np.all(v[:, [0, -1]] == 0)
            assert np.all(v[:, :, [0, -1]] == 0), "the delta volume is too small"
            weights[target, source] = {tuple(centre - int(c) for c in idx): float(v[tuple(idx)])
                                       for idx in np.argwhere(np.abs(v) > 1e-12)}
    return weights


def kind(spec: str) -> str:
    """'identity', 'singular' or 'exact', from the reference's transfer matrix on a grid of
    sub-lattice frequencies that holds 0 and pi."""
    weights = reference_weights(spec)
    identity = all(w == ({(0, 0, 0): pytest.approx(1.0)} if t == s else {})
                   for (t, s), w in weights.items())
    if identity:
        return "identity"
    grid = np.linspace(-np.pi, np.pi, 13)
    freqs = np.array(list(itertools.product(grid, repeat=3)))
    h = np.zeros((len(freqs), 2, 2), complex)
    for (t, s), w in weights.items():
        for offset, weight in w.items():
            h[:, t, s] += weight * np.exp(1j * freqs @ np.array(offset, float))
    det = np.abs(h[:, 0, 0] * h[:, 1, 1] - h[:, 0, 1] * h[:, 1, 0])
    return "singular" if det.min() < 1e-9 else "exact"


SPECS = specs()
KINDS = {s: kind(s) for s in SPECS}
EXACT = [s for s in SPECS if KINDS[s] == "exact"]
SINGULAR = [s for s in SPECS if KINDS[s] == "singular"]
IDENTITY = [s for s in SPECS if KINDS[s] == "identity"]


def test_the_known_cases_are_classified_as_known():
    """The facts of issue 9 and BCC-NOTES, so that the lists above cannot silently empty."""
    assert {"cwb-cubic", "cwb-cubic:lam=0.25", "cwb-cubic:lam=0.5",
            "cwb-linear:lam=0.25"} <= set(EXACT)
    assert {"bspline-linear", "bspline-cubic"} <= set(SINGULAR)
    assert {"box-nearest", "box-linear", "dc-linear", "cwb-linear"} <= set(IDENTITY)


@pytest.mark.parametrize("spec", SPECS)
def test_measured_weights_match_the_reference(spec, device):
    """The stencil bcl measures through its kernel equals the reference's, and bcl's
    classification (identity, gain) agrees with the one here."""
    st = stencil(get_filter(spec), device)
    ref = reference_weights(spec)
    for t, s in itertools.product(range(2), repeat=2):
        got = dict(st.taps[t][s])
        assert set(got) == set(ref[t, s])
        np.testing.assert_allclose([got[o] for o in ref[t, s]], list(ref[t, s].values()),
                                   rtol=0, atol=1e-6)
    assert st.is_identity() == (KINDS[spec] == "identity")
    if KINDS[spec] == "exact":
        assert st.gain() < MAX_GAIN
    if KINDS[spec] == "singular":
        assert st.gain() > MAX_GAIN


def test_the_delta_volume_grows_until_it_holds_the_kernel(device):
    """A filter whose registered reach is too small is still measured whole."""
    f = get_filter("cwb-cubic:lam=0.5")
    short, whole = stencil(dataclasses.replace(f, reach=0), device), stencil(f, device)
    for t, s in itertools.product(range(2), repeat=2):
        got, want = dict(short.taps[t][s]), dict(whole.taps[t][s])
        assert set(got) == set(want) and len(want) == (27 if t == s else 64)
        np.testing.assert_allclose([got[o] for o in want], list(want.values()), atol=1e-6)


def reproduction_error(volume, coefficients, spec, device, storage) -> float:
    """Largest |filter(coefficients) - sample| over every a and b point, borders included."""
    r = lattice_index_points(volume.shape)
    pts = index_to_world(r, volume.origin, volume.spacing).astype(np.float32)
    got = bcl.sample(coefficients, pts, spec, device=device, storage=storage)
    return float(np.abs(got - np.concatenate([volume.a.ravel(), volume.b.ravel()])).max())


@pytest.mark.parametrize("shape", [(7, 9, 11), (6, 5, 8)])
@pytest.mark.parametrize("spec", EXACT)
def test_exact_prefilter_reproduces_every_sample(spec, shape, device, storage):
    vol = random_bcc(shape=shape, seed=shape[1])
    c = bcl.prefilter(vol, spec, device=device)
    assert c.coefficients_for == spec and c.a.dtype == np.float32
    assert (c.shape, c.spacing, c.origin) == (vol.shape, vol.spacing, vol.origin)
    before = reproduction_error(vol, vol, spec, device, storage)
    scale = max(1.0, max(float(np.abs(x).max()) for x in c.planes))
    assert reproduction_error(vol, c, spec, device, storage) <= atol(device, storage) * scale
    assert before > 0.05   # without the prefilter the samples are far from reproduced


def test_cwb_cubic_at_lambda_one_is_each_sub_lattice_own_cubic_prefilter(device):
    """At lam = 1 the system decouples; with clamp-to-edge kernels each sub-lattice's exact
    cubic B-spline prefilter is scipy's with the half-sample symmetric ('reflect') border."""
    vol = random_bcc()
    c = bcl.prefilter(vol, "cwb-cubic", device=device)
    for got, samples in zip(c.planes, vol.planes):
        want = spline_filter(samples.astype(np.float64), order=3, mode="reflect")
        np.testing.assert_allclose(got, want, rtol=0, atol=2e-5)


def test_the_solver_on_one_plane_is_scipys_cubic_spline_prefilter():
    """The CC path (one plane), with a stencil written out: the cubic B-spline's [1, 4, 1] / 6
    along z alone. Clamp-to-edge is scipy's half-sample 'reflect' border."""
    along_z = (((-1, 0, 0), 1 / 6), ((0, 0, 0), 4 / 6), ((1, 0, 0), 1 / 6))
    st = Stencil("cubic-along-z", ((along_z,),))
    samples = np.random.default_rng(8).random((9, 4, 5))
    got = solve(st, [samples])[0]
    want = spline_filter1d(samples, order=3, axis=0, mode="reflect")
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


@pytest.mark.parametrize("spec", IDENTITY)
def test_interpolating_filters_need_no_prefilter(spec, volume, device):
    with pytest.raises(ValueError, match="interpolates the samples already"):
        bcl.prefilter(volume, spec, device=device)


@pytest.mark.parametrize("spec", SINGULAR)
def test_singular_filters_have_no_exact_prefilter(spec, volume, device):
    with pytest.raises(ValueError, match="has no interpolating prefilter") as err:
        bcl.prefilter(volume, spec, device=device)
    assert "(a, b) = (+1, -1)" in str(err.value) and "method='quasi'" in str(err.value)


@pytest.mark.parametrize("terms", [1, QUASI_TERMS])
@pytest.mark.parametrize("spec", SINGULAR)
def test_quasi_interpolant_leaves_the_documented_residual(spec, terms, volume, device):
    """s - K c = (1 - K)^(terms + 1) s at every lattice point, with K the reference."""
    c = bcl.prefilter(volume, spec, method="quasi", terms=terms, device=device)
    residual = [x.astype(np.float64) for x in volume.planes]
    for _ in range(terms + 1):
        k = reference_at_lattice(spec, *residual)
        residual = [r - kr for r, kr in zip(residual, k)]
    r = lattice_index_points(volume.shape)
    pts = index_to_world(r, volume.origin, volume.spacing).astype(np.float32)
    got = bcl.sample(c, pts, spec, device=device, storage="buffer")
    samples = np.concatenate([volume.a.ravel(), volume.b.ravel()])
    want = np.concatenate([x.ravel() for x in residual])
    np.testing.assert_allclose(samples - got, want, rtol=0, atol=2e-5)


@pytest.mark.parametrize("spec", SINGULAR)
def test_quasi_interpolant_gain_is_terms_plus_one(spec, device):
    """The lost pattern (a, b) = (+1, -1) is amplified terms + 1 times, no more."""
    shape = (5, 6, 7)
    vol = bcl.BCCVolume(np.ones(shape), -np.ones(shape))
    c = bcl.prefilter(vol, spec, method="quasi", terms=3, device=device)
    np.testing.assert_allclose(c.a, 4.0, rtol=0, atol=1e-6)
    np.testing.assert_allclose(c.b, -4.0, rtol=0, atol=1e-6)


def cubic(x, y, z):
    return 0.2 + 0.3 * x - 0.1 * y**2 + 0.05 * x * y * z + 0.02 * z**3 - 0.04 * x**2 * y


CUBIC_CASES = ([(spec, "interpolating", None) for spec in EXACT if get_filter(spec).reach == 2]
               + [(spec, "quasi", terms) for spec in SINGULAR if get_filter(spec).reach == 2
                  for terms in (1, 2)])


@pytest.mark.parametrize("spec, method, terms", CUBIC_CASES)
def test_prefiltered_cubic_kernels_reproduce_cubics(spec, method, terms, device):
    """The cubic kernels' full approximation order (4) once prefiltered: cubics come back
    everywhere away from the faces (the quasi-interpolant reads `2 terms` cells, the kernel
    2 more; the exact prefilter is global, its border effect decays by about 0.27 a cell),
    which the kernels alone do not do (p + (h^2 / 6) Laplacian p for the B-splines)."""
    bounds = ((-2.0, 2.0), (-2.0, 2.2), (-2.0, 2.4))
    vol = bcl.BCCVolume.from_function(cubic, (25, 23, 21), bounds)
    margin = (2 * terms + 3 if terms else 8) * np.array(vol.spacing)
    lo, hi = np.array(bounds)[:, 0] + margin, np.array(bounds)[:, 1] - margin
    pts = np.random.default_rng(7).uniform(lo, hi, size=(3000, 3)).astype(np.float32)
    truth = cubic(*pts.astype(np.float64).T)
    c = bcl.prefilter(vol, spec, method, terms=terms, device=device)
    got = bcl.sample(c, pts, spec, device=device, storage="buffer")
    np.testing.assert_allclose(got, truth, rtol=0, atol=1e-4)
    plain = bcl.sample(vol, pts, spec, device=device, storage="buffer")
    # The kernel alone misses by (second moment / 2) Laplacian p: h^2/6 for the B-splines,
    # h^2/12 for the quintic box spline; at least 5x the tolerance above for this cubic.
    assert np.abs(plain - truth).max() > 5e-4


def test_quasi_bspline_linear_reproduces_cubics_at_the_lattice_points(device):
    """The linear B-spline reproduces only linear functions between the lattice points, but
    at interior lattice points its quasi-interpolant returns any cubic: (1 - K) p is linear
    for a cubic p there, and (1 - K) of a linear function is 0."""
    shape = (12, 13, 14)
    vol = bcl.BCCVolume.from_function(cubic, shape, ((-1, 1), (-1, 1.2), (-1, 1.4)))
    c = bcl.prefilter(vol, "bspline-linear", method="quasi", terms=2, device=device)
    r = lattice_index_points(shape)
    inner = np.all((r >= 4) & (r <= np.array(shape[::-1]) - 5), axis=1)
    pts = index_to_world(r[inner], vol.origin, vol.spacing)
    got = bcl.sample(c, pts.astype(np.float32), "bspline-linear", device=device, storage="buffer")
    np.testing.assert_allclose(got, cubic(*pts.T), rtol=0, atol=1e-4)


def ml_rms(n: int, spec: str, prefiltered: bool, device) -> float:
    vol = bcl.datasets.marschner_lobb(n)
    if prefiltered:
        method = "quasi" if KINDS[spec] == "singular" else "interpolating"
        vol = bcl.prefilter(vol, spec, method, device=device)
    pts = interior_points(vol, 20_000, seed=3)
    got = bcl.sample(vol, pts, spec, device=device, storage="buffer")
    return float(np.sqrt(np.mean((got - vol.signal(*pts.T)) ** 2)))


@pytest.mark.parametrize("spec", EXACT + SINGULAR)
def test_prefilter_raises_the_order_of_convergence(spec, device):
    """Marschner-Lobb at n = 16, 32, 64 per sub-lattice (interior points): the prefiltered
    error falls faster as the resolution doubles and ends lower. n = 16 is far from
    asymptotic, so the orders are compared at the step 32 -> 64. Cubic kernels (order 4 with
    a prefilter, 2 without) gain at least a whole order there; linear ones are order 2 either
    way and gain only their pre-asymptotic part (0.3 to 0.8 measured)."""
    plain = [ml_rms(n, spec, False, device) for n in (16, 32, 64)]
    pre = [ml_rms(n, spec, True, device) for n in (16, 32, 64)]
    order_plain, order_pre = np.log2(plain[1] / plain[2]), np.log2(pre[1] / pre[2])
    assert pre[1] < plain[1] and pre[2] < 0.7 * plain[2], (plain, pre)
    gain = 1.0 if get_filter(spec).reach == 2 else 0.15
    assert order_pre > order_plain + gain, (plain, pre)


def test_coefficient_volumes_reconstruct_with_their_own_filter_only(device):
    """A coefficient volume names the filter (and parameters) it was made for; every other
    filter is refused by every entry point. cwb-linear with a parameter: its programs are
    the ones test_measured_weights_match_the_reference builds, and cheap to render (a cubic
    filter's render program took minutes to build on two cores)."""
    spec = "cwb-linear:lam=0.25"
    vol = bcl.datasets.marschner_lobb(12)
    c = bcl.prefilter(vol, spec, device=device)
    pts = [[0.1, 0.2, 0.3]]
    bcl.sample(c, pts, spec, device=device)
    bcl.sample(c, pts, FILTERS["cwb-linear"].with_params(lam=0.25), device=device)
    for wrong in ("cwb-linear", "cwb-linear:lam=0.5", "box-linear"):
        with pytest.raises(ValueError, match=f"holds coefficients for filter '{spec}'"):
            bcl.sample(c, pts, wrong, device=device)
        with pytest.raises(ValueError, match="holds coefficients for filter"):
            bcl.count_fetches(c, pts, wrong, device=device)
        with pytest.raises(ValueError, match="holds coefficients for filter"):
            bcl.Renderer(c, wrong, device=device)
        with pytest.raises(ValueError, match="holds coefficients for filter"):
            bcl.render(c, wrong, size=(8, 8), device=device)
    image = bcl.render(c, spec, size=(8, 8), device=device)
    assert image.shape == (8, 8, 4)


@pytest.mark.parametrize("call, words", [
    (lambda v: bcl.prefilter(v, "cwb-quintic"), "unknown filter 'cwb-quintic'"),
    (lambda v: bcl.prefilter(v, "cwb-cubic:lam=0"), "lam must be a number in (0, 1]"),
    (lambda v: bcl.prefilter(v, "cwb-cubic:lam=1.5"), "lam must be a number in (0, 1]"),
    (lambda v: bcl.prefilter(v, "cwb-linear:mu=1"), "has no parameter 'mu'"),
    (lambda v: bcl.prefilter(v, "cwb-cubic", method="exact"), "unknown prefilter method"),
    (lambda v: bcl.prefilter(v, "cwb-cubic", terms=3), "needs method='quasi'"),
    (lambda v: bcl.prefilter(v, "bspline-cubic", "quasi", terms=0), "terms must be a whole"),
    (lambda v: bcl.prefilter(v, "bspline-cubic", "quasi", terms=2.5), "terms must be a whole"),
    (lambda v: bcl.prefilter(v, "cc-trilinear"), "needs a bcl.CCVolume"),
    (lambda v: bcl.prefilter(bcl.prefilter(v, "cwb-cubic"), "cwb-cubic"),
     "already holds coefficients for filter 'cwb-cubic'"),
    (lambda v: bcl.prefilter(bcl.prefilter(v, "bspline-cubic", "quasi"), "cwb-cubic", "quasi"),
     "already holds coefficients for filter 'bspline-cubic'"),
])
def test_bad_input(call, words, volume, device):
    with pytest.raises(ValueError) as err:
        call(volume)
    assert words in str(err.value)


def test_a_cc_volume_of_coefficients_is_not_converted():
    cc = bcl.CCVolume(np.zeros((4, 4, 4)), coefficients_for="cc-trilinear")
    for convert in (bcl.upsample_cc_to_bcc, bcl.resample_cc_to_bcc):
        with pytest.raises(ValueError, match="holds coefficients for filter 'cc-trilinear'"):
            convert(cc)


def test_cc_trilinear_needs_no_prefilter(device):
    with pytest.raises(ValueError, match="'cc-trilinear' interpolates the samples already"):
        bcl.prefilter(bcl.CCVolume(np.ones((4, 5, 6))), "cc-trilinear", device=device)

"""Prefilters: the coefficients for which a filter reproduces the samples (generalized
interpolation), or a quasi-interpolant where no such coefficients exist.

A filter evaluated at the lattice points applies its sampled kernel (bcl/filters/stencil.py)
to the coefficients: s = K c. The interpolating prefilter solves K c = s. Per coset
frequency w that is a P x P system, P the lattice's cosets (CC 1, BCC 2, FCC 4): H(w)[t, s]
sums the stencil's weights from coset s to coset t times exp(i w . offset), the offsets
between cosets taking up the descriptor's shifts (bcl/filters/stencil.py). It is inverted by
FFT for a periodic extension of the planes, and that inverse preconditions BiCGSTAB on the
true operator, whose border is the kernels' clamp-to-edge, so the samples are reproduced at
every lattice point, faces and corners included (no periodic extension equals clamp-to-edge
for a kernel that couples a and b and reads across a face: docs/filters.md, "Prefilters").
Where H(w) is singular (the B-splines of BCC and FCC, the mean of their cosets' own
interpolants, at w = 0) there is no interpolating prefilter;
`method="quasi"` gives the truncated Neumann series c = sum_{j <= J} (1 - K)^j s instead, a
quasi-interpolant of the kernel's full order.

Planes are float64 while they are solved (the preconditioner runs in float32: it only
steers the iteration, whose residual is float64) and float32 in the returned volume. In
memory: about 250 bytes per lattice point at its peak (docs/filters.md).
"""
from __future__ import annotations

import numpy as np
import scipy.fft
import scipy.sparse.linalg as spla

from ..device import Device
from ..lattice.lattices import LATTICES
from ..lattice.mirror import mirror
from ..lattice.volume import Volume
from .registry import Filter, get_filter
from .stencil import Stencil, stencil

METHODS = ("interpolating", "quasi")
MAX_GAIN = 1e4      # an exact prefilter amplifying some frequency more than this is refused
TOLERANCE = 1e-9    # largest |K c - s| of the exact solve, relative to the largest |s|
MAX_ITERATIONS = 200
QUASI_TERMS = 8     # J of the quasi-interpolant: gain at most J + 1 (docs/filters.md, "Prefilters")


def prefilter(
    volume: Volume,
    filter: str | Filter,
    method: str = "interpolating",
    *,
    terms: int | None = None,
    device: Device | None = None,
) -> Volume:
    """The coefficient volume for `filter`: a volume of the same shape and placement whose
    reconstruction with `filter` reproduces `volume`'s samples at every lattice point
    (method 'interpolating'), or the quasi-interpolant c = sum_{j <= terms} (1 - K)^j s
    ('quasi', `terms` default QUASI_TERMS), K the filter at the lattice points, on every
    lattice (CC, BCC, FCC). 'quasi' is for the B-splines of BCC and FCC, which have no
    interpolating prefilter: it keeps their polynomial reproduction, leaves
    (1 - K)^(terms + 1) s of the samples unreproduced and amplifies no frequency more than
    terms + 1 times (docs/filters.md, "Prefilters").

    The result records `coefficients_for = filter.spec`: bcl.sample, bcl.Renderer and
    bcl.render reconstruct it with that filter only. Refused, with a ValueError: a volume of
    coefficients already, a filter that interpolates already (prefilter the identity: sample
    the volume itself), 'interpolating' for a filter without such a prefilter."""
    f = get_filter(filter)
    if method not in METHODS:
        raise ValueError(f"unknown prefilter method {method!r}; expected one of {METHODS}")
    if method == "interpolating" and terms is not None:
        raise ValueError("terms is the length of the quasi-interpolant: it needs method='quasi'")
    terms = QUASI_TERMS if terms is None else terms
    if isinstance(terms, bool) or not isinstance(terms, (int, np.integer)) or terms < 1:
        raise ValueError(f"terms must be a whole number >= 1, got {terms!r}")
    held = getattr(volume, "coefficients_for", None)
    if held is not None:
        raise ValueError(f"this volume already holds coefficients for filter {held!r} (made by "
                         f"bcl.prefilter): prefilter the samples it was made from, once")
    f.check_volume(volume)
    f, st = check_prefilter_request(f, method, device)
    samples = [np.asarray(p, np.float64) for p in volume.planes]
    if method == "quasi":
        coefficients = quasi_interpolant(st, samples, int(terms))
    else:
        coefficients = solve(st, samples)
    return _coefficient_volume(volume, coefficients, f)


def check_prefilter_request(filter: str | Filter, method: str = "interpolating",
                            device: Device | None = None) -> tuple[Filter, Stencil]:
    """(filter, its stencil) if `method` can prefilter for `filter`, else the ValueError
    bcl.prefilter would raise, before any volume is read (bcl convert --prefilter)."""
    f = get_filter(filter)
    if method not in METHODS:
        raise ValueError(f"unknown prefilter method {method!r}; expected one of {METHODS}")
    st = stencil(f, device)
    if st.is_identity():
        raise ValueError(f"filter {f.spec!r} interpolates the samples already (its prefilter is "
                         f"the identity): sample the volume itself, without bcl.prefilter")
    if method == "interpolating":
        check_invertible(st)
    return f, st


def best_method(filter: str | Filter, device: Device | None = None) -> str | None:
    """The best prefilter `filter` has: 'interpolating' where it exists, 'quasi' where the
    system is singular (the BCC and FCC B-splines), None where the filter interpolates already."""
    st = stencil(get_filter(filter), device)
    if st.is_identity():
        return None
    try:
        check_invertible(st)
    except ValueError:
        return "quasi"
    return "interpolating"


def check_invertible(st: Stencil) -> None:
    """A ValueError unless the stencil has an exact prefilter of gain at most MAX_GAIN."""
    smallest, w, pattern = st.worst_frequency()
    if smallest * MAX_GAIN >= 1.0:
        return
    names = next(lat.coset_names for lat in LATTICES.values() if lat.cosets == st.planes)
    first = np.argmax(np.abs(pattern) > 0.999 * np.abs(pattern).max())  # scale it to +1
    values = ", ".join(f"{x.real:+.3g}" if abs(x.imag) < 1e-9 else f"{x:.3g}"
                       for x in pattern / pattern[first])
    raise ValueError(
        f"filter {st.spec!r} has no interpolating prefilter: coefficients "
        f"({', '.join(names)}) = ({values}) at sub-lattice frequency "
        f"w = ({', '.join(f'{x:.3g}' for x in w[::-1])}) (x, y, z; radians per cell) "
        f"come back at the lattice points with gain {smallest:.2g} (an exact prefilter "
        f"would amplify them more than {MAX_GAIN:g} times); method='quasi' gives "
        f"its quasi-interpolating prefilter (docs/filters.md, 'Prefilters')")


def quasi_interpolant(st: Stencil, samples: list[np.ndarray], terms: int) -> list[np.ndarray]:
    """c = sum_{j <= terms} (1 - K)^j s, the Neumann series of K^-1 cut after `terms` terms:
    then s - K c = (1 - K)^(terms + 1) s."""
    term = samples
    c = [s.copy() for s in samples]
    for _ in range(terms):
        term = [t - k for t, k in zip(term, st.apply(term))]
        c = [a + t for a, t in zip(c, term)]
    return c


def half_sample(plane: np.ndarray, index: int) -> np.ndarray:
    """Plane `index` extended half-sample symmetrically on every axis (period 2n): c[-1] =
    c[0] and c[n] = c[n-1] on each plane, as clamp-to-edge reads them one layer out. Exact
    for a stencil that keeps a and b apart and reads one layer out (cwb-cubic at lam = 1)."""
    return mirror(plane, (0, 1, 2))


def _invert(h: np.ndarray) -> np.ndarray:
    """(..., P, P) matrices inverted, in place for P = 1 or 2 (CC, BCC): half the peak
    memory of np.linalg.inv, whose result is a second array of the symbol's size. FCC's
    4 x 4 ones go through np.linalg.inv."""
    if h.shape[-1] > 2:
        return np.linalg.inv(h)
    if h.shape[-1] == 1:
        np.reciprocal(h, out=h)
        return h
    det = h[..., 0, 0] * h[..., 1, 1] - h[..., 0, 1] * h[..., 1, 0]
    h[..., 0, 1] *= -1
    h[..., 1, 0] *= -1
    h[..., 0, 0], h[..., 1, 1] = h[..., 1, 1], h[..., 0, 0].copy()
    h /= det[..., None, None]
    return h


class PeriodicInverse:
    """K^-1 for coefficients extended periodically by `extend(plane, index)` to `period`
    (nz, ny, nx) points (default: the half-sample mirror, 2n): the FFT of each extended plane,
    the transfer matrix inverted per frequency, the inverse FFT, cut back to `shape`. In
    float32 / complex64 (half the memory and time of float64; a preconditioner needs no more)."""

    def __init__(self, st: Stencil, shape: tuple[int, ...], extend=half_sample,
                 period: tuple[int, ...] | None = None) -> None:
        self.shape, self.extend = shape, extend
        self.period = tuple(2 * n for n in shape) if period is None else period
        self.inverse = _invert(st.symbol(self.period)).astype(np.complex64)

    def __call__(self, planes: list[np.ndarray]) -> list[np.ndarray]:
        spectra = [scipy.fft.rfftn(self.extend(p.astype(np.float32), i), workers=-1)
                   for i, p in enumerate(planes)]
        nz, ny, nx = self.shape
        out = []
        for t in range(len(planes)):
            spectrum = sum(self.inverse[..., t, s] * spectra[s] for s in range(len(planes)))
            out.append(scipy.fft.irfftn(spectrum, s=self.period, axes=(0, 1, 2),
                                        workers=-1)[:nz, :ny, :nx].astype(np.float64))
        return out


def solve(st: Stencil, samples: list[np.ndarray]) -> list[np.ndarray]:
    """c with K c = s at every lattice point, K with the clamp-to-edge border: BiCGSTAB
    preconditioned by the half-sample periodic inverse, from that inverse's c (which is the
    answer already where the extension is exact, e.g. cwb-cubic at lam = 1)."""
    shape = samples[0].shape
    n = samples[0].size
    inverse = PeriodicInverse(st, shape)

    def split(v: np.ndarray) -> list[np.ndarray]:
        return [v[i * n : (i + 1) * n].reshape(shape) for i in range(len(samples))]

    def join(planes: list[np.ndarray]) -> np.ndarray:
        return np.concatenate([p.ravel() for p in planes])

    size = n * len(samples)
    k = spla.LinearOperator((size, size), matvec=lambda v: join(st.apply(split(v))))
    m = spla.LinearOperator((size, size), matvec=lambda v: join(inverse(split(v))))
    s = join(samples)
    scale = max(float(np.abs(s).max()), np.finfo(np.float64).tiny)
    c = join(inverse(samples))
    if np.abs(s - k.matvec(c)).max() > TOLERANCE * scale:
        # rtol bounds the 2-norm; over sqrt(size) it bounds the largest |K c - s| as well
        c, _ = spla.bicgstab(k, s, x0=c, M=m, rtol=TOLERANCE / np.sqrt(size), atol=0.0,
                             maxiter=MAX_ITERATIONS)
    residual = float(np.abs(s - k.matvec(c)).max()) / scale
    if residual > TOLERANCE:
        raise RuntimeError(f"the prefilter for {st.spec!r} did not converge on a volume of "
                           f"shape {shape}: relative residual {residual:.2g} after "
                           f"{MAX_ITERATIONS} iterations")
    return split(c)


def _coefficient_volume(volume: Volume, planes: list[np.ndarray], f: Filter) -> Volume:
    return type(volume)(*planes, spacing=volume.spacing, origin=volume.origin,
                        signal=volume.signal, coefficients_for=f.spec)

"""CC to BCC and FCC by frequency-domain methods (Csebfalvi & Domonkos, VMV 2009).

`upsample_cc(data, lattice)` keeps the CC samples as coset 0 and computes every other coset
of the lattice (bcl.LATTICES) as the band-limited interpolation of the CC signal at that
coset's offset: a phase shift along each axis its offset moves, separable, one 1D FFT per
line (BCC's b: +1/2 on every axis; FCC's cosets: +1/2 on two axes each). `upsample_cc_to_bcc`
is its BCC case and keeps the CC samples as sub-lattice `a` and computes `b` at the cell
centres as the band-limited (trigonometric) interpolation of the CC signal: a half-sample
phase shift along each axis, separable, one 1D FFT per line. `resample_cc_to_bcc` builds a
sparser BCC lattice (sub-lattice spacing sqrt(2) times the CC spacing, about 29% fewer
samples) by evaluating the same interpolant at the new points.

Boundaries: "periodic" is the plain DFT (exact for periodic band-limited signals);
"mirror" first extends each line half-sample symmetrically (x0..x[n-1], x[n-1]..x0, period
2n), so a non-periodic scan does not ring from the jump between its two ends.

Along an under-sampled axis (thick slices) the interpolant rings at every edge; there both
functions use a local, non-ringing kernel instead (`interpolation`, bcl/conversion/
interpolation.py), chosen per axis.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import scipy.fft

from ..lattice.lattices import Offset, get_lattice
from ..lattice.mirror import mirror
from ..lattice.volume import VOLUMES, BCCVolume, CCVolume, Volume, owned
from .interpolation import axis_interpolations, local_axis

BOUNDARIES = ("mirror", "periodic")
SLAB_BYTES = 64 << 20  # input bytes per slab of the in-place shifts, at most
SLAB_FRACTION = 16     # and at most 1/16 of the volume: the temporaries stay small beside it


def check_boundary(boundary: str) -> str:
    if boundary not in BOUNDARIES:
        raise ValueError(f"unknown boundary {boundary!r}; expected one of {BOUNDARIES}")
    return boundary


def _phase(n: int, shift: float) -> np.ndarray:
    """rfft multipliers that move a period-n signal by `shift` samples (value at m + shift).
    For even n the Nyquist term cos(pi m) becomes cos(pi (m + shift)) sampled at the grid,
    whose sine part is invisible to the DFT: its multiplier is cos(pi shift), keeping the
    result real (0 for a half-sample shift)."""
    k = np.arange(n // 2 + 1)
    phase = np.exp(2j * np.pi * k * shift / n)
    if n % 2 == 0:
        phase[-1] = np.cos(np.pi * shift)
    return phase.astype(np.complex64)


def shift_lines(
    x: np.ndarray, axis: int, boundary: str = "mirror", shift: float = 0.5
) -> np.ndarray:
    """The band-limited interpolation of x at `shift` samples further along `axis` (float32)."""
    check_boundary(boundary)
    x = np.asarray(x, dtype=np.float32)
    n = x.shape[axis]
    if boundary == "mirror":
        x = mirror(x, (axis,))
    period = x.shape[axis]
    spectrum = scipy.fft.rfft(x, axis=axis, workers=-1)
    shape = [1] * x.ndim
    shape[axis] = -1
    spectrum *= _phase(period, shift).reshape(shape)
    out = scipy.fft.irfft(spectrum, n=period, axis=axis, workers=-1)
    return np.take(out, np.arange(n), axis=axis) if boundary == "mirror" else out


def _slabs(shape: Sequence[int], axis: int, itemsize: int = 4):
    """Index tuples cutting an array into slabs across an axis other than `axis`, each about
    min(SLAB_BYTES, volume / SLAB_FRACTION): a slab's temporaries (the mirrored copy, its
    spectrum, the inverse) are about 7 slabs, so they stay below half the volume."""
    cut = 0 if axis != 0 else 1
    total = int(np.prod(shape)) * itemsize
    line = total // shape[cut]
    budget = min(SLAB_BYTES, max(total // SLAB_FRACTION, 1 << 20))
    per = max(1, budget // max(line, 1))
    for start in range(0, shape[cut], per):
        idx = [slice(None)] * len(shape)
        idx[cut] = slice(start, min(start + per, shape[cut]))
        yield tuple(idx)


def shift_axis(x: np.ndarray, axis: int, boundary: str = "mirror",
               kind: str = "fourier", shift: float = 0.5) -> np.ndarray:
    """x interpolated `shift` samples (default half a sample) further along `axis` by `kind`
    (float32): "fourier" (`shift_lines`) or a local kernel ("cubic", "linear")."""
    if kind == "fourier":
        return shift_lines(x, axis, boundary, shift)
    return local_axis(x, axis, np.arange(x.shape[axis]) + shift, kind, boundary)


def coset_shift(data: np.ndarray, offset: Offset, boundary: str = "mirror",
                progress: bool = False, kinds: Sequence[str] = ("fourier",) * 3) -> np.ndarray:
    """float32 samples of the interpolated signal at the points `offset` (x, y, z, in
    samples) from the grid's, computed axis by axis (those the offset moves) in slabs, in
    place in the result: peak memory is the result plus one slab's temporaries. `kinds` is
    the interpolation along x, y, z (`shift_axis`); `progress` shows a tqdm bar over the
    slabs."""
    from tqdm import tqdm

    check_boundary(boundary)
    out = np.array(data, dtype=np.float32, order="C", copy=True)
    # x, y, then z, as the out-of-core passes do (a clamped kernel does not commute exactly)
    work = [(axis, idx) for axis in (2, 1, 0) if offset[2 - axis]
            for idx in _slabs(out.shape, axis)]
    for axis, idx in tqdm(work, desc="coset shift", unit="slab", disable=not progress):
        out[idx] = shift_axis(out[idx], axis, boundary, kinds[2 - axis], offset[2 - axis])
    return out


def half_shift(data: np.ndarray, boundary: str = "mirror", progress: bool = False,
               kinds: Sequence[str] = ("fourier",) * 3) -> np.ndarray:
    """float32 samples of the interpolated signal at the cell centres (+1/2 on every axis):
    BCC's b (`coset_shift`)."""
    return coset_shift(data, (0.5, 0.5, 0.5), boundary, progress, kinds)


def _cc_input(cc: Any, spacing: Any, origin: Any) -> CCVolume:
    """A checked CCVolume of samples: `cc` itself, or an array placed by spacing and origin."""
    if not isinstance(cc, CCVolume):
        return CCVolume(cc, spacing=spacing, origin=origin)
    if cc.coefficients_for is not None:
        raise ValueError(f"this CC volume holds coefficients for filter {cc.coefficients_for!r}"
                         f", not samples: convert the samples it was made from")
    return cc


def upsample_cc_to_bcc(
    cc: Any,
    spacing: float | Sequence[float] = 1.0,
    origin: Sequence[float] = (0.0, 0.0, 0.0),
    boundary: str = "mirror",
    interpolation: str | Sequence[str] = "auto",
) -> BCCVolume:
    """A BCCVolume whose `a` is the CC data and `b` its interpolation at the cell centres:
    band-limited, or along an under-sampled axis a non-ringing local one (`interpolation`:
    "auto", "fourier", "cubic", "linear", or one of the last three per axis x, y, z;
    bcl/conversion/interpolation.py). `cc` is a
    (nz, ny, nx) array (placed by `spacing`, `origin`) or a CCVolume."""
    return upsample_cc(cc, "bcc", spacing, origin, boundary, interpolation)


def upsample_cc(
    cc: Any,
    lattice: str = "fcc",
    spacing: float | Sequence[float] = 1.0,
    origin: Sequence[float] = (0.0, 0.0, 0.0),
    boundary: str = "mirror",
    interpolation: str | Sequence[str] = "auto",
) -> Volume:
    """A volume of `lattice` ("bcc", "fcc"; bcl.LATTICES) at the CC grid's spacing: coset 0
    is the CC data, every other coset its interpolation at that coset's offset, band-limited
    (exact for band-limited periodic data with boundary="periodic") or along an under-sampled
    axis a non-ringing local one (`interpolation`, as in `upsample_cc_to_bcc`). `cc` is a
    (nz, ny, nx) array (placed by `spacing`, `origin`) or a CCVolume. The result holds
    lattice.cosets times the CC samples (BCC 2, FCC 4)."""
    lat = get_lattice(lattice)
    check_boundary(boundary)
    cc = _cc_input(cc, spacing, origin)
    kinds = axis_interpolations(cc.spacing, interpolation)
    cosets = [cc.a] + [owned(coset_shift(cc.a, offset, boundary, kinds=kinds))
                       for offset in lat.offsets[1:]]
    return VOLUMES[lat.name](*cosets, spacing=cc.spacing, origin=cc.origin, signal=cc.signal)


def interpolation_matrix(n: int, positions: np.ndarray, boundary: str = "mirror") -> np.ndarray:
    """(len(positions), n) float32 weights of the trigonometric interpolant of n samples
    (index units) at `positions`, with the same boundary and Nyquist handling as the shifts."""
    check_boundary(boundary)
    period = 2 * n if boundary == "mirror" else n
    k = np.arange(period // 2 + 1)
    c = np.full(len(k), 2.0)
    c[0] = 1.0
    if period % 2 == 0:
        c[-1] = 1.0
    # w_j(x) = (1/P) sum_k c_k cos(2 pi k (x - j) / P), j over one period
    j = np.arange(period)
    x = np.asarray(positions, dtype=np.float64)
    w = np.zeros((len(x), period))
    for kk, ck in zip(k, c):
        w += ck * np.cos(2 * np.pi * kk * (x[:, None] - j[None, :]) / period)
    w /= period
    if boundary == "mirror":
        w = w[:, :n] + w[:, ::-1][:, :n]  # sample j and its mirror 2n - 1 - j
    return w.astype(np.float32)


def resample_axis(data: np.ndarray, axis: int, positions: np.ndarray, boundary: str,
                  kind: str = "fourier") -> np.ndarray:
    """The interpolation of `data` at `positions` (index units) along `axis`: band-limited,
    or by a local kernel (`kind` "cubic", "linear")."""
    if kind != "fourier":
        return local_axis(data, axis, positions, kind, boundary)
    t = interpolation_matrix(data.shape[axis], positions, boundary)
    moved = np.moveaxis(np.asarray(data, dtype=np.float32), axis, -1)
    return np.moveaxis(moved @ t.T, -1, axis)


def _resample_grid(
    data: np.ndarray, start: float, step: Sequence[float], counts: Sequence[int], boundary: str,
    kinds: Sequence[str],
) -> np.ndarray:
    out = data
    for axis in range(3):  # axis 0 = z: step and counts are given in (z, y, x) order here
        pos = (start + np.arange(counts[axis])) * step[axis]
        out = resample_axis(out, axis, pos, boundary, kinds[2 - axis])
    return np.ascontiguousarray(out)


def resample_cc_to_bcc(
    cc: Any,
    spacing: float | Sequence[float] = 1.0,
    origin: Sequence[float] = (0.0, 0.0, 0.0),
    boundary: str = "mirror",
    factor: float = float(np.sqrt(2.0)),
    interpolation: str | Sequence[str] = "auto",
) -> BCCVolume:
    """A BCC lattice of sub-lattice spacing `factor` times the CC spacing (sqrt(2): about 29%
    fewer samples than the CC grid, for the same spherical band), by evaluating the CC data's
    band-limited interpolant (along an under-sampled axis a local one, as in
    `upsample_cc_to_bcc`). `a` starts at the CC origin and stays inside the CC box."""
    cc = _cc_input(cc, spacing, origin)
    check_boundary(boundary)
    if not factor > 0:
        raise ValueError(f"factor must be positive, got {factor}")
    counts = [int(np.floor((n - 1) / factor + 1e-9)) + 1 for n in cc.shape]
    step = [factor] * 3
    kinds = axis_interpolations(cc.spacing, interpolation)
    a = _resample_grid(cc.a, 0.0, step, counts, boundary, kinds)
    b = _resample_grid(cc.a, 0.5, step, counts, boundary, kinds)
    return BCCVolume(
        a, b, spacing=tuple(factor * h for h in cc.spacing), origin=cc.origin, signal=cc.signal
    )

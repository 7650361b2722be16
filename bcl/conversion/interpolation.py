"""Which interpolation each axis of a conversion uses, and the non-ringing ones.

The band-limited (Fourier) interpolation is exact for a signal sampled above its Nyquist
rate, but a thick-slice scan is not: along 5 mm slices a bone or skin edge is a jump from one
sample to the next, and the trigonometric interpolant overshoots it (Gibbs), putting `b`
far outside the scan's range. Along such an under-sampled axis a local kernel does not ring:
"cubic" is Catmull-Rom clamped to the two samples around each point (monotone between them,
so never outside the data's range; fourth-order accurate where the signal is smooth),
"linear" the average of the two. "auto" picks "cubic" along an axis whose spacing is more
than ANISOTROPY times the finest, "fourier" elsewhere.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

INTERPOLATIONS = ("auto", "fourier", "cubic", "linear")
LOCAL = ("cubic", "linear")
ANISOTROPY = 2.0   # an axis coarser than this times the finest spacing is under-sampled
DESCRIPTION = {"fourier": "band-limited (Fourier) interpolation",
               "cubic": "clamped cubic (Catmull-Rom) interpolation",
               "linear": "linear interpolation"}


def check_interpolation(name: str) -> str:
    if name not in INTERPOLATIONS:
        raise ValueError(f"unknown interpolation {name!r}; expected one of {INTERPOLATIONS}")
    return name


def axis_interpolations(spacing: Sequence[float], interpolation: str | Sequence[str] = "auto"
                        ) -> tuple[str, str, str]:
    """The interpolation along x, y, z: `interpolation` itself (one name, or one per axis),
    or for "auto" "cubic" where an axis' spacing exceeds ANISOTROPY times the finest and
    "fourier" elsewhere."""
    if not isinstance(interpolation, str):
        kinds = tuple(interpolation)
        if len(kinds) != 3 or any(k not in INTERPOLATIONS[1:] for k in kinds):
            raise ValueError(f"per-axis interpolations are three of {INTERPOLATIONS[1:]}, got "
                             f"{interpolation!r}")
        return kinds  # type: ignore[return-value]
    check_interpolation(interpolation)
    if interpolation != "auto":
        return (interpolation,) * 3  # type: ignore[return-value]
    finest = min(spacing)
    return tuple("cubic" if h > ANISOTROPY * finest else "fourier"  # type: ignore[return-value]
                 for h in spacing)


def describe_choice(spacing: Sequence[float], chosen: Sequence[str], unit: str | None = None,
                    operation: str = "half-sample shift") -> list[str]:
    """One line per axis that is not interpolated band-limited, for the user to see why."""
    finest = min(spacing)
    units = f" {unit}" if unit else ""
    return [f"{axis} spacing {h:g}{units} is {h / finest:.3g}x the finest: {operation} "
            f"along {axis} by {DESCRIPTION[kind]} (--interpolation fourier keeps the "
            f"band-limited one, which rings on thick slices)"
            for axis, h, kind in zip("xyz", spacing, chosen) if kind != "fourier"]


def _kernel(kind: str, t: np.ndarray) -> np.ndarray:
    """Weights of a sample at distance t (index units): Catmull-Rom or the hat."""
    t = np.abs(t)
    if kind == "linear":
        return np.maximum(0.0, 1.0 - t)
    near = 1.5 * t**3 - 2.5 * t**2 + 1.0
    far = -0.5 * t**3 + 2.5 * t**2 - 4.0 * t + 2.0
    return np.where(t <= 1.0, near, np.where(t < 2.0, far, 0.0))


def _fold(index: np.ndarray, n: int, boundary: str) -> np.ndarray:
    """Indices beyond the line mapped inside it, as the Fourier boundaries extend it: mirror
    is half-sample symmetric (x[-1] = x[0], x[n] = x[n - 1]), periodic wraps."""
    if boundary == "periodic":
        return np.mod(index, n)
    m = np.mod(index, 2 * n)
    return np.where(m >= n, 2 * n - 1 - m, m)


def local_axis(data: np.ndarray, axis: int, positions: np.ndarray, kind: str,
               boundary: str = "mirror") -> np.ndarray:
    """`data` interpolated by `kind` ("cubic" or "linear") at `positions` (index units)
    along `axis`, float32. Cubic is clamped to the two samples around each position."""
    if kind not in LOCAL:
        raise ValueError(f"local interpolation is one of {LOCAL}, got {kind!r}")
    x = np.asarray(data, dtype=np.float32)
    n = x.shape[axis]
    pos = np.asarray(positions, dtype=np.float64)
    base = np.floor(pos).astype(np.int64)
    taps = (0, 1) if kind == "linear" else (-1, 0, 1, 2)
    shape = [1] * x.ndim
    shape[axis] = -1
    out = np.zeros([len(pos) if a == axis else s for a, s in enumerate(x.shape)], np.float32)
    for tap in taps:
        weight = _kernel(kind, pos - (base + tap)).astype(np.float32).reshape(shape)
        out += weight * np.take(x, _fold(base + tap, n, boundary), axis=axis)
    if kind == "cubic":
        left = np.take(x, _fold(base, n, boundary), axis=axis)
        right = np.take(x, _fold(base + 1, n, boundary), axis=axis)
        np.clip(out, np.minimum(left, right), np.maximum(left, right), out=out)
    return out

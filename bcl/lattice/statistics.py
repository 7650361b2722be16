"""What a volume's values are like, so that every setting a user leaves out fits the data: the
value range, robust percentiles (the MIP window, the DVR presets' span) and a default
iso-value (Otsu's threshold: the value that best splits the histogram in two classes, on a
CT the air from the body, on an MRI the background noise from the head). Made from the
samples of `a` only: on a converted scan `a` holds the scan itself, while `b` is interpolated
and can ring beyond the scan's range. Computed once at conversion and stored in the BCC file
(bcl.files.lattice_file); a file without it gets it computed on load.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

PERCENTILES = (0.5, 99.5)   # of `a`: the robust span (a few hot voxels do not stretch it)
MAX_SAMPLES = 1 << 21       # `a` is strided down to about this many samples (a second at most)
KNOWN_ISO = 0.5             # Marschner-Lobb's iso-value: the test signal's own, kept as is


@dataclass(frozen=True)
class Statistics:
    """Value range (lo, hi) of `a`, its PERCENTILES (low, high), and the default iso-value
    with how it was chosen ('otsu', or 'signal' for the analytic test signal)."""

    value_range: tuple[float, float]
    low: float
    high: float
    iso: float
    iso_method: str = "otsu"

    @property
    def window(self) -> tuple[float, float]:
        """MIP's default (level, width): the robust span, at least a tiny width."""
        return (0.5 * (self.low + self.high),
                max(self.high - self.low, 1e-6 * max(1.0, abs(self.high))))

    def to_json(self) -> dict:
        out = asdict(self)
        out["value_range"] = list(self.value_range)
        out["percentiles"] = list(PERCENTILES)
        return out

    @classmethod
    def from_json(cls, spec: object) -> Statistics:
        """From `to_json`'s form; a ValueError naming the field that is wrong."""
        if not isinstance(spec, dict):
            raise ValueError(f"statistics {spec!r} (need an object)")
        try:
            lo, hi = (float(v) for v in spec["value_range"])
            low, high, iso = (float(spec[k]) for k in ("low", "high", "iso"))
            method = spec.get("iso_method", "otsu")
        except (KeyError, TypeError, ValueError):
            raise ValueError(f"statistics {spec!r} (need value_range [lo, hi], low, high and "
                             f"iso, numbers)") from None
        if not all(math.isfinite(v) for v in (lo, hi, low, high, iso)) or not (
                lo <= low <= high <= hi) or not isinstance(method, str):
            raise ValueError(f"statistics {spec!r} (need finite numbers with lo <= low <= "
                             f"high <= hi)")
        return cls((lo, hi), low, high, iso, method)


def strided(a: np.ndarray, max_samples: int = MAX_SAMPLES) -> np.ndarray:
    """A regular subsample of `a` with at most about `max_samples` samples (every axis
    strided alike), so the histogram of a large scan costs no more than a small one's."""
    step = max(1, math.ceil((math.prod(a.shape) / max_samples) ** (1 / 3)))
    return np.asarray(a[::step, ::step, ::step], dtype=np.float32)


def value_range(a: np.ndarray, slab_samples: int = MAX_SAMPLES) -> tuple[float, float]:
    """(min, max) of every sample of `a`, read a slab of leading-axis planes at a time, so a
    scan that is memory-mapped or read from zarr (out-of-core conversion) is never whole in
    memory."""
    planes = max(1, slab_samples // max(1, math.prod(a.shape[1:])))
    lo, hi = math.inf, -math.inf
    for k in range(0, a.shape[0], planes):
        slab = np.asarray(a[k:k + planes])
        lo, hi = min(lo, float(slab.min())), max(hi, float(slab.max()))
    return lo, hi


def compute(a: np.ndarray, known_iso: float | None = None) -> Statistics:
    """The statistics of samples `a` (any 3-D array; strided, `strided`); `known_iso` is a
    signal's own iso-value, kept instead of Otsu's."""
    from skimage.filters import threshold_otsu

    sub = strided(a)
    lo, hi = float(sub.min()), float(sub.max())
    if sub.size < math.prod(a.shape):   # the range of every sample, not just the subsample's
        lo, hi = value_range(a)
    low, high = (float(v) for v in np.percentile(sub, PERCENTILES))
    if known_iso is not None:
        return Statistics((lo, hi), low, high, float(known_iso), "signal")
    iso = float(threshold_otsu(sub.ravel())) if hi > lo else lo   # 1-D: no colour guess
    return Statistics((lo, hi), low, high, iso)

"""Sample precision on the device: float32 (default), unorm16 or half.

16-bit samples halve the bytes a fetch moves, which matters once a volume outgrows the CPU's
caches (a 512 x 512 x 48 CT's BCC copy is 100 MiB in float32). Both storages take all three
(cl/storage/buffer.h, image.h):
- "unorm16": u = round((value - offset) / scale) as uint16, with offset = the volume's
  minimum and scale = its range / 65535, so the error per sample is at most scale / 2; the
  kernel returns offset + scale * (interpolated u), which equals interpolating the values
  because interpolation weights sum to one. Buffers hold ushort, images CL_UNORM_INT16
  (read_imagef returns u / 65535, hence the image's scale * 65535).
- "half": IEEE binary16 (11 significant bits: relative error at most 2^-11 per sample; values
  beyond 65504 do not fit). Buffers are read with vload_half, images are CL_HALF_FLOAT.
Accuracy and speed: docs/performance.md, "16-bit samples".
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ..lattice.volume import Volume

PRECISIONS = ("float32", "unorm16", "half")
UNORM16_MAX = 65535
HALF_MAX = float(np.finfo(np.float16).max)


def check_precision(precision: str | None) -> str:
    """The precision name (None: 'float32'); ValueError naming the valid ones otherwise."""
    if precision is None:
        return "float32"
    if precision not in PRECISIONS:
        raise ValueError(f"unknown precision {precision!r}; expected one of {PRECISIONS}")
    return precision


def precision_defines(precision: str) -> tuple[str, ...]:
    """Build defines selecting the storage headers' sample type (none for float32)."""
    precision = check_precision(precision)
    return () if precision == "float32" else (f"BCL_PRECISION_{precision.upper()}",)


@dataclass(frozen=True)
class Encoded:
    """A volume's planes as the device stores them: dtype float32, uint16 or float16, and for
    unorm16 the map value = offset + scale * u."""

    planes: tuple[np.ndarray, ...]
    offset: float = 0.0
    scale: float = 1.0

    def quant(self, storage: str) -> np.ndarray | None:
        """The kernel's float2 (offset, scale) argument for unorm16 (images read u / 65535,
        so their scale is 65535 times larger); None where the build takes none."""
        if self.planes[0].dtype != np.uint16:
            return None
        scale = self.scale * (UNORM16_MAX if storage == "image" else 1.0)
        return np.array([self.offset, scale], dtype=np.float32)

    def values(self) -> tuple[np.ndarray, ...]:
        """The values the kernels read, as float32 (what a float32 volume would hold)."""
        if self.planes[0].dtype != np.uint16:
            return tuple(p.astype(np.float32) for p in self.planes)
        offset, scale = np.float32(self.offset), np.float32(self.scale)
        return tuple(offset + scale * p.astype(np.float32) for p in self.planes)


# volume -> {precision: (Encoded, stored Volume or None)}; weak, like the uploads
_encoded: weakref.WeakKeyDictionary[Volume, dict] = weakref.WeakKeyDictionary()


def encode(volume: Volume, precision: str) -> Encoded:
    """`volume`'s planes in `precision`; made once per volume and precision."""
    precision = check_precision(precision)
    cache = _encoded.setdefault(volume, {})
    if precision not in cache:
        cache[precision] = [_encode(volume, precision), None]
    return cache[precision][0]


def _encode(volume: Volume, precision: str) -> Encoded:
    if precision == "float32":
        return Encoded(volume.planes)
    lo, hi = volume.value_range
    if precision == "half":
        if max(abs(lo), abs(hi)) > HALF_MAX:
            raise ValueError(f"{volume!r} has values in [{lo:g}, {hi:g}], beyond half "
                             f"precision's +-{HALF_MAX:g}; use precision='unorm16'")
        return Encoded(tuple(p.astype(np.float16) for p in volume.planes))
    scale = (hi - lo) / UNORM16_MAX if hi > lo else 1.0
    return Encoded(tuple(_unorm16(p, lo, scale) for p in volume.planes), lo, scale)


def _unorm16(plane: np.ndarray, lo: float, scale: float, slab: int = 8) -> np.ndarray:
    """rint((plane - lo) / scale) as uint16, in float64 a few z-slices at a time: the float64
    temporaries of the whole plane would be four times the plane."""
    out = np.empty(plane.shape, np.uint16)
    for z in range(0, plane.shape[0], slab):
        part = plane[z:z + slab] - np.float64(lo)
        part /= scale
        out[z:z + slab] = np.clip(np.rint(part, out=part), 0, UNORM16_MAX, out=part)
    return out


def stored_volume(volume: Volume, precision: str) -> Volume:
    """A float32 volume holding the values the device reads in `precision` (`volume` itself
    for float32), for what the host derives from them (the skipping grid); made once."""
    precision = check_precision(precision)
    enc = encode(volume, precision)
    if precision == "float32":
        return volume
    entry = _encoded[volume][precision]
    if entry[1] is None:
        entry[1] = type(volume)(*enc.values(), spacing=volume.spacing, origin=volume.origin,
                                coefficients_for=volume.coefficients_for)
    return entry[1]

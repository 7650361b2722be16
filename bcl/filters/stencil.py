"""A filter at the lattice points: its sampled kernel, measured, and the operator it makes.

At a lattice point a filter's value is a fixed linear combination of nearby coefficients: the
kernel sampled at integer and half-integer offsets. The prefilters need exactly these
weights. They are measured, not written down per filter: `bcl.sample` of the filter on a
delta volume (one coefficient 1, the rest 0) at every lattice point around it, with the
buffer storage (float32 weights on every device). So any registered filter, present or
future, gets them from its own kernel, and no second copy of its formula can drift.

Indices are (z, y, x) over the planes of a volume, one per coset of its lattice (bcl.LATTICES:
BCC 0 = a, 1 = b; CC 0; FCC 0..3), offsets in index units of the source plane: the value at
point m of plane t takes `weight * c_s[m + offset]` from plane s, with clamp-to-edge indices
(the filters' border, bcl/filters/sampling.py). Index m of coset s is the point m + its
offset (a b index is the a index of the point half a cell below), so the integer offsets
between planes absorb the cosets' shifts.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np
import scipy.fft

from ..device import Device, resolve
from ..lattice.lattices import LATTICES
from ..lattice.volume import VOLUMES, Volume
from .registry import Filter
from .sampling import run_filter

Offset = tuple[int, int, int]
Taps = tuple[tuple[Offset, float], ...]

ZERO = 1e-7          # a measured weight below this (of a kernel summing to 1) is 0: float32 noise
SYMBOL_STEPS = 24    # frequencies per axis over [-pi, pi) when a stencil's gain is estimated
MAX_SIZE = 64        # delta volumes grow up to this edge while the response reaches their faces


@dataclass(frozen=True)
class Stencil:
    """The weights filter `spec` applies at lattice points: taps[t][s] = ((offset, weight), ...)
    from plane s to plane t."""

    spec: str
    taps: tuple[tuple[Taps, ...], ...]

    @property
    def planes(self) -> int:
        return len(self.taps)

    @property
    def reach(self) -> int:
        """The largest |offset| component: how far beyond a point its coefficients are read."""
        return max((abs(c) for row in self.taps for taps in row for o, _ in taps for c in o),
                   default=0)

    def is_identity(self) -> bool:
        """True when every lattice point takes its own coefficient alone, with weight 1: the
        filter interpolates already and its prefilter is the identity."""
        for t, row in enumerate(self.taps):
            for s, taps in enumerate(row):
                if t != s and taps:
                    return False
                if t == s and not (len(taps) == 1 and taps[0][0] == (0, 0, 0)
                                   and abs(taps[0][1] - 1.0) <= 10 * ZERO):
                    return False
        return True

    def apply(self, planes: Sequence[np.ndarray]) -> list[np.ndarray]:
        """The filter's values at every lattice point of coefficient planes (float64, each
        (nz, ny, nx)), clamp-to-edge at the border as the kernels do."""
        pad = self.reach
        shape = planes[0].shape
        edged = [np.pad(np.asarray(p, np.float64), pad, mode="edge") for p in planes]
        out = [np.zeros(shape) for _ in planes]
        for t, row in enumerate(self.taps):
            for s, taps in enumerate(row):
                for (dz, dy, dx), w in taps:
                    out[t] += w * edged[s][pad + dz : pad + dz + shape[0],
                                           pad + dy : pad + dy + shape[1],
                                           pad + dx : pad + dx + shape[2]]
        return out

    def symbol(self, period: Sequence[int]) -> np.ndarray:
        """(kz, ky, kx, planes, planes) complex128: the stencil's transfer matrix at the rfftn
        frequencies of a periodic lattice of `period` (nz, ny, nx) points per plane, such that
        rfftn(values_t) = sum_s symbol[..., t, s] * rfftn(c_s) for periodic coefficients."""
        period = tuple(int(n) for n in period)
        out = np.zeros((period[0], period[1], period[2] // 2 + 1, self.planes, self.planes),
                       dtype=np.complex128)
        for t, row in enumerate(self.taps):
            for s, taps in enumerate(row):
                kernel = np.zeros(period)
                for (dz, dy, dx), w in taps:
                    kernel[-dz % period[0], -dy % period[1], -dx % period[2]] += w
                out[..., t, s] = scipy.fft.rfftn(kernel)
        return out

    def worst_frequency(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(smallest singular value, frequency w (z, y, x) in radians per sub-lattice cell,
        the coefficient pattern over the planes that the stencil nearly annihilates there) of
        the transfer matrix over a grid of [-pi, pi)^3 that holds 0 and pi."""
        h = self.symbol((SYMBOL_STEPS,) * 3)
        _, sv, vh = np.linalg.svd(h)
        smallest = sv[..., -1]
        k = np.unravel_index(np.argmin(smallest), smallest.shape)
        w = 2 * np.pi * np.array(k, float) / SYMBOL_STEPS
        w = np.where(w > np.pi, w - 2 * np.pi, w)
        return float(smallest[k]), w, vh[k][-1].conj()

    def gain(self) -> float:
        """The largest amplification of the exact prefilter (1 / the smallest singular value
        of the transfer matrix over the frequency grid); inf where the stencil is singular."""
        smallest = self.worst_frequency()[0]
        return 1.0 / smallest if smallest > 0 else float("inf")


def _delta_volume(f: Filter, plane: int, size: int) -> Volume:
    planes = [np.zeros((size,) * 3) for _ in range(LATTICES[f.lattice].cosets)]
    planes[plane][(size // 2,) * 3] = 1.0
    return VOLUMES[f.lattice](*planes)


def _lattice_points(lattice: str, size: int) -> np.ndarray:
    """World (x, y, z) of every point of every coset of a size^3 volume of `lattice` (unit
    spacing, origin 0): coset s at the integers plus its offset."""
    k, j, i = np.meshgrid(*(np.arange(size),) * 3, indexing="ij")
    a = np.stack([i, j, k], axis=-1).reshape(-1, 3).astype(np.float32)
    return np.concatenate([a + np.float32(o) for o in LATTICES[lattice].offsets])


def _responses(f: Filter, device: Device, size: int) -> np.ndarray:
    """(source, target, z, y, x): filter f at every lattice point of a size^3 volume holding
    one coefficient 1, at the centre of plane `source`."""
    planes = LATTICES[f.lattice].cosets
    pts = _lattice_points(f.lattice, size)
    out = [run_filter(_delta_volume(f, s, size), pts, f, device, "buffer")[0]
           for s in range(planes)]
    return np.stack(out).reshape(planes, planes, size, size, size).astype(np.float64)


@cache
def _measure(f: Filter, device: Device) -> Stencil:
    size = 2 * (f.reach + 2) + 1
    while True:
        r = _responses(f, device, size)
        faces = np.ones((size,) * 3, bool)
        faces[1:-1, 1:-1, 1:-1] = False
        if np.abs(r[..., faces]).max() <= ZERO:
            break
        if size > MAX_SIZE:
            raise RuntimeError(f"filter {f.spec!r} still reads coefficients {size // 2} cells "
                               f"away: its weights at the lattice points were not measured")
        size = 2 * size + 1   # the kernel reaches the faces of the delta volume: look wider
    centre = size // 2
    taps = tuple(
        tuple(tuple((tuple(int(centre - c) for c in idx), float(r[s, t][tuple(idx)]))
                    for idx in np.argwhere(np.abs(r[s, t]) > ZERO))
              for s in range(len(r)))
        for t in range(len(r)))
    return Stencil(f.spec, taps)


def stencil(f: Filter, device: Device | None = None) -> Stencil:
    """The weights filter `f` applies at lattice points, measured through its own kernel on
    `device` (cached per filter and device)."""
    return _measure(f, resolve(device))

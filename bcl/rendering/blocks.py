"""Empty-space skipping's block grid: per block of a-cells, the (min, max) of every sample that
can enter a reconstructed value inside the block, so a ray may jump a block whose range
cannot matter to its mode (cl/rendering/raycast.cl, BCL_SKIP).

Block (bx, by, bz) holds the positions r (a-index units) with floor(r / cells) = (bx, by, bz).
A filter of reach R (Filter.reach) reads, at r, the samples of each coset with own index in
[floor(q) - R + 1, floor(q) + R] per axis, q = r - offset (the lattice's descriptor), clamped
to the volume: on an axis where the coset is not shifted (BCC's a, FCC's c0, c1's x, ...)
that is [floor(r) - R + 1, floor(r) + R], on one where it is shifted by a half
[floor(r) - R, floor(r) + R]; the block's range is over exactly those of all its positions
and every coset. A ray jumps only samples at least a margin inside their block
(cl/rendering/skip.h), so however their positions round, floor(r) is in the block. Every
filter but the FCC cosine-weighted ones is a convex combination of the samples it reads
(non-negative weights summing to one; tests/rendering/test_skipping.py checks each registered
one with these index ranges), so its value lies in the range, up to float32 rounding: the
range is widened by ROUNDING times the block's largest magnitude (so a block of zeros stays
exactly zero). A filter with negative weights declares how far beyond the range its value
can reach (Filter.overshoot, times the block's max - min), and its blocks are widened by that
first.

Where the mode's block test reads no ray state (iso, dvr), the ray caster reads, beside the
grid, a distance field made from it per settings (distance_field): each block's chessboard
distance in blocks to the nearest block that matters, so a ray jumps the whole cube of blocks
around it that cannot matter in one step of its vectorized march (cl/rendering/skip.h).

On a thick-slice scan (an axis at least THICK times as coarse as the finest, such as a CT's
5 mm slices beside 0.57 mm pixels) a block of `cells` a-cells per side would be that many
times longer along the coarse axis, so most blocks would hold some bone and none could be
jumped: there a block spans fewer cells, about as long in world units as along the finest
axis (block_cells_for; measured on a chest CT: docs/performance.md).
"""
from __future__ import annotations

import weakref

import numpy as np
from scipy.ndimage import distance_transform_cdt

from ..lattice.volume import Volume

BLOCK_CELLS = 4            # a-cells per block side, one ray per work-item (measured 2, 4, 8)
PACKET_BLOCK_CELLS = 4     # in packets of rays (measured 4, 6, 8, 16; performance.md)
ROUNDING = 2.0**-16        # relative allowance for float32 rounding of a filter's sum
DISTANCE_CAP = 255         # distance_field's largest value: a cube of 509 blocks a side

THICK = 2.0               # an axis this many times as coarse as the finest gets shorter blocks

# volume -> {(reach, cells): grid}; weak, as the uploads (volumes are read-only).
_grids: weakref.WeakKeyDictionary[Volume, dict] = weakref.WeakKeyDictionary()


def block_cells_for(spacing, cells: int) -> tuple[int, int, int]:
    """(cx, cy, cz): a-cells per block along x, y, z for blocks of `cells` along the finest
    axis: `cells` on every axis less than THICK times as coarse as the finest, and on the
    others round(cells * finest / spacing), at least 1 (a block about as long in world units)."""
    if isinstance(cells, bool) or not isinstance(cells, (int, np.integer)) or cells < 1:
        raise ValueError(f"cells must be a positive whole number, got {cells!r}")
    finest = min(spacing)
    return tuple(int(cells) if h < THICK * finest else max(1, round(cells * finest / h))
                 for h in spacing)  # type: ignore[return-value]


def block_grid(volume: Volume, reach: int, cells: int = BLOCK_CELLS,
               overshoot: float = 0.0) -> np.ndarray:
    """(nbz, nby, nbx, 2) float32 (min, max) per block of block_cells_for(spacing, cells)
    a-cells, for a filter that reads `reach` cells around floor(r) (Filter.reach) and may
    leave their range by `overshoot` times its width (Filter.overshoot);
    nb = ceil(n / cells along that axis), (z, y, x) order like the planes. Made once per
    volume, reach, block size and overshoot."""
    per_axis = block_cells_for(volume.spacing, cells)
    cache = _grids.setdefault(volume, {})
    grid = cache.get((reach, per_axis, overshoot))
    if grid is None:
        grid = cache[(reach, per_axis, overshoot)] = _block_ranges(
            volume.planes, coset_windows(volume, reach), per_axis[::-1], overshoot)
        grid.flags.writeable = False
    return grid


def coset_windows(volume: Volume, reach: int) -> tuple[tuple[tuple[int, int], ...], ...]:
    """Per coset, per axis (z, y, x, as the planes): the (below, above) floor(r) of the own
    indices a filter of `reach` reads, from the coset's offset (0 or a half per axis)."""
    return tuple(tuple((reach if o else reach - 1, reach) for o in offset[::-1])
                 for offset in volume.descriptor.offsets)


def _block_ranges(planes: tuple[np.ndarray, ...],
                  grow: tuple[tuple[tuple[int, int], ...], ...],
                  cells: tuple[int, int, int], overshoot: float = 0.0) -> np.ndarray:
    """Min and max over each block of every plane p grown by grow[p][axis] = (below, above)
    samples (clamped to the volume), widened by overshoot times max - min. Separable, axis by
    axis: a running min / max over the window (the edge sample repeated beyond the border),
    then one value per block of `cells` (z, y, x) a-cells."""
    lo = np.minimum.reduce([_per_block(p, np.minimum, g, cells) for p, g in zip(planes, grow)])
    hi = np.maximum.reduce([_per_block(p, np.maximum, g, cells) for p, g in zip(planes, grow)])
    if overshoot:
        spread = overshoot * (hi - lo)
        lo, hi = lo - spread, hi + spread
    margin = ROUNDING * np.maximum(np.abs(lo), np.abs(hi))
    return np.stack([lo - margin, hi + margin], axis=-1).astype(np.float32)


def _per_block(a: np.ndarray, op: np.ufunc, grow: tuple[tuple[int, int], ...],
               cells: tuple[int, int, int]) -> np.ndarray:
    """op over a[i - below : i + above + 1] along every axis, (below, above) = grow[axis]
    (edge repeated), then per block of cells[axis] samples along each axis:
    the same as op over each block's grown window clamped to the volume, reduced a block at
    a time so no temporary larger than one block's slab is made (the first axis, z, sees
    the whole plane)."""
    for axis, (below, above) in enumerate(grow):
        n, c = a.shape[axis], cells[axis]
        moved = np.moveaxis(a, axis, 0)
        out = np.empty((-(-n // c), *moved.shape[1:]), a.dtype)
        for k, s in enumerate(range(0, n, c)):
            op.reduce(moved[max(0, s - below):min(n, s + c + above)], axis=0, out=out[k])
        a = np.moveaxis(out, 0, axis)
    return a


def distance_field(matters: np.ndarray, cap: int = DISTANCE_CAP) -> np.ndarray:
    """Per block of `matters` (a boolean grid: the block can matter to the frame), signed
    Chebyshev (chessboard) distances in blocks, at most `cap` either way: for a block that
    cannot matter, the distance d > 0 to the nearest block that does (every block within
    d - 1 of it cannot matter: a ray jumps that cube); for one that matters, -e, e the
    distance to the nearest block that does not (every block within e - 1 of it matters: a
    ray marches that cube without looking at the grid). int32, the shape of `matters`
    (cl/rendering/skip.h)."""
    return (_distance_to(matters, ~matters, cap) -
            _distance_to(~matters, matters, cap)).astype(np.int32)


def _distance_to(targets: np.ndarray, others: np.ndarray, cap: int) -> np.ndarray:
    """Chessboard distance from each block of `others` to the nearest of `targets` (0 on the
    targets), at most `cap` (also where there is none)."""
    if not targets.any():
        return np.where(others, cap, 0)
    return np.minimum(distance_transform_cdt(others, metric="chessboard"), cap)

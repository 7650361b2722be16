"""A volume file opened for streaming: a volume whose samples stay in the file and are read
box by box as a bricked renderer needs them (bcl/rendering/bricks.py), so host memory holds
a few bricks, not the volume (docs/rendering.md, "Streaming from the file").

Opening checks the metadata and that every chunk file is present (as `load`), and reads the
samples once, a chunk at a time, for their range where the file records none; a chunk that
does not decode is an error naming the box (the brick, or the chunk) that read it.
The recorded checksums cover whole arrays, so a stream cannot match them: `bcl info --check`
does.
"""
from __future__ import annotations

import itertools
import os
from dataclasses import dataclass

import numpy as np

from ...lattice.levels import level_spacing
from ...lattice.signals import MarschnerLobb
from ...lattice.statistics import Statistics, compute
from ...lattice.volume import VOLUMES, Volume, owned
from .. import zarr_reads
from .attributes import damaged
from .metadata import check_level, open_file
from .read import check_chunks


@dataclass
class Reads:
    """What a streamed volume read from its file: how many boxes, their samples, and the
    most samples one box held (the host memory a read takes)."""

    boxes: int = 0
    samples: int = 0
    largest: int = 0


class FilePlane:
    """One sub-lattice of a file, read on demand: `plane[z0:z1, y0:y1, x0:x1]` reads the
    chunks that box covers into a fresh read-only float32 array."""

    ndim = 3
    dtype = np.dtype(np.float32)

    def __init__(self, path, array, reads: Reads) -> None:
        self.path, self.array, self.reads = path, array, reads
        self.shape = tuple(array.shape)
        self.size = int(np.prod(self.shape))

    def __getitem__(self, box) -> np.ndarray:
        try:
            samples = np.asarray(self.array[box], dtype=np.float32)
        except Exception as exc:  # noqa: BLE001 - a codec error, a short chunk, garbage
            zarr_reads.settle()
            where = ", ".join(f"{s.start}..{s.stop}" for s in box)
            raise damaged(self.path, f"a chunk of array {self.array.path!r} in the box "
                                     f"[z, y, x] = [{where}] does not decode "
                                     f"({type(exc).__name__}: "
                                     f"{' '.join(str(exc).split())[:120]})") from None
        out = np.empty(samples.shape, np.float32)
        out[...] = samples
        self.reads.boxes += 1
        self.reads.samples += out.size
        self.reads.largest = max(self.reads.largest, out.size)
        return owned(out)

    def __array__(self, dtype=None, copy=None):
        """The whole plane (a read of every chunk): what code that needs all samples gets."""
        whole = self[tuple(slice(0, n) for n in self.shape)]
        return whole if dtype is None else whole.astype(dtype)


def stream(path: str | os.PathLike, level: int = 0) -> Volume:
    """The volume of a file (at pyramid `level`) with its samples left in the file: a volume
    like `load`'s, whose `planes` are FilePlanes and whose `reads` count what was read. Its
    statistics are the file's (level 0's: a coarser level's differ a little) or, in a file
    without them, computed from `a` (one read of the whole sub-lattice)."""
    f = open_file(path)
    check_level(f, level)
    arrays = f.levels[level]
    for array in arrays.values():
        check_chunks(f.path, array)
    attrs, reads = f.attrs, Reads()
    cls = VOLUMES[f.lattice]
    vol = cls.__new__(cls)   # its samples are not in memory: _hold would read them
    vol._planes = tuple(FilePlane(f.path, arrays[name], reads) for name in f.arrays)
    vol.a = vol._planes[0]
    if f.lattice == "bcc":
        vol.b = vol._planes[1]
    sig = attrs.get("signal") if level == 0 else None
    vol._place(level_spacing(attrs["spacing"], level), attrs["origin"],
               MarschnerLobb(sig["fm"], sig["alpha"]) if sig else None,
               attrs.get("coefficients_for"))
    vol.reads = reads
    vol.source = attrs.get("source", {})
    vol.space = attrs.get("space")
    vol.modality = attrs.get("modality")
    if attrs.get("direction") is not None:
        vol.direction = tuple(tuple(float(x) for x in row) for row in attrs["direction"])
    stats = (Statistics.from_json(attrs["statistics"]) if "statistics" in attrs
             else compute(np.asarray(vol.a)))
    vol.statistics = stats
    # the range of every sub-lattice (the renderer's empty-image checks): `a`'s is not it
    vol.value_range = _value_range(vol, attrs, stats)
    return vol


def _value_range(vol: Volume, attrs: dict, stats: Statistics) -> tuple[float, float]:
    """(min, max) over every sub-lattice: the file's `value_range` where it records one,
    else one read of each plane, a chunk at a time."""
    if "value_range" in attrs:
        lo, hi = attrs["value_range"]
        return float(lo), float(hi)
    lo, hi = np.inf, -np.inf
    for plane in vol.planes:
        for box in itertools.product(*(
                [slice(i, i + c) for i in range(0, n, c)]
                for n, c in zip(plane.shape, plane.array.chunks))):
            chunk = plane[box]
            lo, hi = min(lo, float(chunk.min())), max(hi, float(chunk.max()))
    return lo, hi

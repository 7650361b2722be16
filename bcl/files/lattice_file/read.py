"""Reading a lattice volume file's samples: every chunk file present, every chunk decoded,
the CRC-32s matched, and the memory it needs there, each failure one ValueError naming the
file and what is wrong."""
from __future__ import annotations

import itertools
import math
import os
import re
import zlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ... import memory
from ...lattice.levels import level_shape, level_spacing
from ...lattice.signals import MarschnerLobb
from ...lattice.statistics import Statistics
from ...lattice.volume import VOLUMES, Volume, owned
from .. import zarr_reads
from .attributes import damaged
from .layout import CHUNK, level_key
from .metadata import LatticeFile, check_level, open_file
from .rereads import reread_if_replaced

CHUNK_KEY = re.compile(r"c([./]\d+)+|\d+([./]\d+)*")   # zarr v3 "c/k/j/i", v2 "k.j.i"


def _chunk_files(folder: Path) -> int:
    """How many chunk files (names a chunk key can have) lie under `folder`, following
    symbolic links to folders (each real folder once, so a loop of links ends)."""
    seen, count = set(), 0
    for root, dirs, files in os.walk(folder, followlinks=True):
        st = os.stat(root)
        if (st.st_dev, st.st_ino) in seen:
            dirs[:] = []
            continue
        seen.add((st.st_dev, st.st_ino))
        rel = Path(root).relative_to(folder)
        count += sum(1 for f in files if CHUNK_KEY.fullmatch((rel / f).as_posix())
                     and (Path(root) / f).is_file())
    return count


def check_chunks(p, arr) -> None:
    """Every chunk file of the array exists (bcl writes them all, `every_chunk`). The work is
    bounded by the files on disk, not by the chunk grid the metadata claims (a hostile shape
    can claim 10^15 chunks): the chunk files are counted first, and the grid is walked only
    as far as it takes to name three missing ones (all of it when it holds at most the
    files counted + 3 keys, so that the count of missing files is exact)."""
    stored, chunks, name = tuple(arr.shape), tuple(arr.chunks), arr.path
    folder = Path(p) / name
    present = _chunk_files(folder)
    total = math.prod(-(-n // c) for n, c in zip(stored, chunks))
    encode = arr.metadata.encode_chunk_key
    keys = itertools.product(*(range(-(-n // c)) for n, c in zip(stored, chunks)))
    walked = min(total, present + 3)
    missing = [key for key in (encode(ix) for ix in itertools.islice(keys, walked))
               if not (folder / key).is_file()]
    if missing:
        count = len(missing) if walked == total else total - present
        shown = ", ".join(f"{name}/{m}" for m in missing[:3]) + (", ..." if count > 3 else "")
        raise damaged(p, f"{count:,} of {total:,} chunk files of array {name!r} are missing "
                          f"({shown})")


def read_slabs(f: LatticeFile, name: str, level: int = 0) -> Iterator[tuple[int, np.ndarray]]:
    """(z, slab) of sub-lattice `name` (at pyramid `level`), one slab of chunks at a time,
    after checking that every chunk file exists; a chunk that does not decode, and at the
    end a checksum that differs from the recorded one, are errors naming the array."""
    arr = f.levels[check_level(f, level)][name]
    check_chunks(f.path, arr)
    step = arr.chunks[0]
    slab_bytes = 4 * step * math.prod(arr.shape[1:])
    if slab_bytes > memory.available_memory() // 2:
        raise damaged(f.path, f"array {arr.path!r} is chunked {list(arr.chunks)}: one slab of "
                               f"its chunks needs {slab_bytes / 2**30:.1f} GiB of memory (bcl "
                               f"writes chunks of at most {CHUNK}^3)")
    crc = 0
    for z in range(0, arr.shape[0], step):
        try:
            slab = np.asarray(arr[z:z + step], dtype=np.float32)
        except Exception as exc:  # noqa: BLE001 - a codec error, a short chunk, garbage
            zarr_reads.settle()   # the slab's other reads, before the one error line
            raise damaged(f.path, f"a chunk of array {arr.path!r} at z "
                                   f"{z}..{min(z + step, arr.shape[0])} does not decode "
                                   f"({type(exc).__name__}: "
                                   f"{' '.join(str(exc).split())[:120]})") from None
        crc = zlib.crc32(slab.astype("<f4", copy=False).data, crc)
        yield z, slab
    want = (f.attrs.get("checksums") or {}).get(level_key(name, level))
    if want is not None and f"{crc:08x}" != want:
        raise damaged(f.path, f"array {arr.path!r} has CRC-32 {crc:08x}, but {want} was "
                               f"recorded when it was written")



def load(path: str | os.PathLike, level: int = 0) -> Volume:
    """Read a volume file (either version) written by `save`, `bcl convert` or `bcl upgrade`
    into memory, after checking it (module docstring): a damaged file is one ValueError
    naming what is wrong. `level` k > 0 reads that level of the file's pyramid: a BCC volume
    at 2^k times the spacing, without the analytic signal (it holds a filtered one). A file
    replaced while it is read is read again (`reread_if_replaced`): the volume is the old
    file's or the new one's, never a mix."""
    return reread_if_replaced(path, lambda: _read_volume(path, level))


def _read_volume(path: str | os.PathLike, level: int) -> tuple[Volume, object]:
    """`load` once: (the volume, the generation of the file it read)."""
    f = open_file(path)
    check_level(f, level)
    attrs, lattice = f.attrs, f.lattice
    shape = level_shape(f.shape, level)
    need = len(f.arrays) * 4 * math.prod(shape)  # the samples, read into the volume's own arrays
    have = memory.available_memory()
    if need > have:
        raise ValueError(f"{path}: loading its {' x '.join(map(str, shape[::-1]))} "
                         f"{lattice.upper()} volume needs about {need / 2**30:.1f} GiB of memory, "
                         f"{have / 2**30:.1f} GiB is available; use a smaller volume (or bcl "
                         f"convert --out-of-core for conversions)")
    planes = []
    for name in f.arrays:
        out = np.empty(shape, dtype=np.float32)
        for z, slab in read_slabs(f, name, level):
            out[z:z + len(slab)] = slab
        planes.append(owned(out))
    sig = attrs.get("signal") if level == 0 else None
    kw = dict(spacing=level_spacing(attrs["spacing"], level), origin=attrs["origin"],
              signal=MarschnerLobb(sig["fm"], sig["alpha"]) if sig else None,
              coefficients_for=attrs.get("coefficients_for"))
    try:
        vol = VOLUMES[lattice](*planes, **kw)
    except (ValueError, TypeError) as exc:
        raise damaged(path, str(exc)) from None
    vol.source = attrs.get("source", {})
    vol.space = attrs.get("space")
    vol.modality = attrs.get("modality")
    if "statistics" in attrs and level == 0:   # a coarser level's differ a little: computed
        vol.statistics = Statistics.from_json(attrs["statistics"])
    if attrs.get("direction") is not None:
        vol.direction = tuple(tuple(float(x) for x in row) for row in attrs["direction"])
    return vol, attrs.get("generation")

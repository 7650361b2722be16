"""`bcl upgrade`: rewrite an older BCC file as the current version, in place and atomically.

The new file is written beside the old one and takes its name only once complete (and
checked: every chunk decoded, the recorded CRC-32s matched); until then the old file is
untouched, and on any error or Ctrl-C it stays as it was. Only a BCC file bcl wrote is
replaced (`check_replaceable`). Every key of the old `bcl` attribute is kept, unknown ones
too (a later bcl's, another tool's), only `version` changes; a file without checksums gains
the CRC-32s of the samples as read.
"""
from __future__ import annotations

import os
from pathlib import Path

from .atomic import atomic_directory, deferred_interrupt
from .lattice_file.layout import VERSION, level_key
from .lattice_file.metadata import open_file
from .lattice_file.output import check_replaceable
from .lattice_file.read import read_slabs
from .lattice_file.write import checksum, create_file, every_chunk


def upgrade(path: str | os.PathLike) -> bool:
    """Rewrite the BCC file at `path` as version VERSION; False if it already is one."""
    p = Path(path)
    if p.is_symlink():
        raise ValueError(f"{p} is a symbolic link; bcl upgrade rewrites only the real file "
                         f"({p.resolve()})")
    f = open_file(p)              # refuses anything that is not a readable bcl volume
    if f.version == VERSION:
        return False
    check_replaceable(p)          # nothing in the folder but bcl's own
    if not os.access(p.parent, os.W_OK):
        raise ValueError(f"cannot upgrade {p}: its folder {p.parent} is not writable (the new "
                         f"file is written beside it)")
    attrs = {**f.attrs, "version": VERSION}
    with atomic_directory(p, check_replaceable) as tmp:
        chunk = max(max(arr.chunks) for arr in f.arrays.values())
        group, levels = create_file(tmp, attrs, tuple(f.arrays), chunk)
        for k, level in enumerate(levels):   # every pyramid level (a version-1 file: one)
            for name, arr in level.items():
                arr = every_chunk(arr)
                for z, slab in read_slabs(f, name, k):   # raises on a bad chunk or checksum
                    with deferred_interrupt():
                        arr[z:z + len(slab)] = slab
        # the CRC-32s of the new file as written (one more read), equal to any recorded
        attrs["checksums"] = {level_key(name, k): checksum(arr, arr.chunks[0])
                              for k, level in enumerate(levels) for name, arr in level.items()}
        with deferred_interrupt():
            group.attrs["bcl"] = attrs
    return True

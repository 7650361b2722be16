"""Writing a lattice volume file: every chunk, the CRC-32 of each sub-lattice, a fresh
generation per write, and the folder renamed into place only once complete (atomic.py)."""
from __future__ import annotations

import os
import uuid
import zlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ...lattice.levels import level_shape
from ...lattice.volume import VOLUMES, Volume
from .. import ngff
from ..atomic import atomic_directory, deferred_interrupt
from .attributes import describe
from .layout import CHUNK, chunks_for, level_key, level_placements, sublattices
from .output import check_output, check_replaceable


def every_chunk(array):
    """The zarr array set to write every chunk, all-fill-value ones too (zarr skips those by
    default, and a missing chunk must mean a damaged file)."""
    return array.with_config({"write_empty_chunks": True})


def checksum(data, step: int = 64) -> str:
    """CRC-32 of `data`'s float32 little-endian C-order bytes, as 8 hex digits, read one
    z-slab at a time (data may be a memmap or a zarr array)."""
    crc = 0
    for z in range(0, data.shape[0], step):
        slab = np.ascontiguousarray(data[z:z + step], dtype="<f4")
        crc = zlib.crc32(slab.data, crc)
    return f"{crc:08x}"


def write_array(array, data) -> None:
    """Store `data` in a zarr array one z-slab of chunks at a time, each slab under
    deferred_interrupt: Ctrl-C stops between slabs, never with a write still in flight.
    Every chunk is written (`every_chunk`)."""
    array = every_chunk(array)
    step = array.chunks[0]
    for z in range(0, array.shape[0], step):
        with deferred_interrupt():
            array[z:z + step] = data[z:z + step]


def create_file(tmp: Path, attrs: dict, names: tuple[str, ...], chunk: int = CHUNK):
    """A new version-2 file at tmp: (the root group, per level {name: its empty float32
    array}), one NGFF image group per sub-lattice placed from attrs, level 0's arrays of
    attrs["shape"] (with attrs["levels"] > 1 also the coarser levels'), chunked in cubes of
    `chunk`. `attrs` gets a fresh random `generation`, which names this write of the file
    (`reread_if_replaced`): a caller that writes `attrs` again later keeps it."""
    import zarr
    from zarr.codecs import BloscCodec

    attrs["generation"] = uuid.uuid4().hex
    levels: list[dict[str, Any]] = [{} for _ in range(attrs.get("levels", 1))]
    with deferred_interrupt():
        group = zarr.open_group(str(tmp), mode="w-")
        group.attrs["bcl"] = attrs
        for name in names:
            meta = ngff.image_metadata(name, level_placements(name, attrs), attrs.get("unit"))
            image = group.create_group(name, attributes={"ome": meta})
            for k, level in enumerate(levels):
                shape = level_shape(attrs["shape"], k)
                level[name] = image.create_array(
                    str(k), shape=shape, dtype="float32", chunks=chunks_for(shape, chunk),
                    dimension_names=ngff.SPACE,
                    compressors=[BloscCodec(cname="zstd", clevel=5, shuffle="shuffle")])
    return group, levels


def check_volume(volume: object) -> Volume:
    """`volume` if it is one a file stores: a volume of any lattice (bcl.LATTICES)."""
    if not isinstance(volume, tuple(VOLUMES.values())):
        raise TypeError(f"volume must be a bcl.BCCVolume, bcl.CCVolume or bcl.FCCVolume, not "
                        f"{type(volume).__name__}")
    return volume


def save_levels(volumes: Sequence[Volume], path: str | os.PathLike, source: dict | None = None,
                force: bool = False, unit: str | None = None,
                boundary: str = "mirror") -> Path:
    """Write a BCC file (a zarr group folder, conventionally *.bcc.zarr), version 2: the
    full-resolution `volumes[0]`, then the coarser levels of its pyramid, already made with
    `boundary` (by bcl.conversion.pyramid, which `bcl.save` calls; `bcl.load(path, level=k)`
    reads level k); `unit` names the length unit of its spacing (module docstring,
    `describe`)."""
    volume, levels = volumes[0], len(volumes)
    check_volume(volume)
    out = check_output(path, force)
    names = sublattices(volume.lattice)
    attrs = describe(volume.lattice, volume.shape, volume.spacing, volume.origin, source,
                     volume.signal, volume.coefficients_for, unit, volume.space,
                     volume.direction, volume.statistics, volume.modality)
    if levels > 1:
        attrs["levels"] = levels
        attrs["pyramid"] = {"method": "bcc-fourier-halving", "boundary": boundary}
    attrs["checksums"] = {level_key(name, k): checksum(plane) for k, v in enumerate(volumes)
                          for name, plane in zip(names, v.planes)}
    with atomic_directory(out, check_replaceable if force else None) as tmp:
        _, arrays = create_file(tmp, attrs, names)
        for level, v in zip(arrays, volumes):
            for name, plane in zip(names, v.planes):
                write_array(level[name], plane)
    return out

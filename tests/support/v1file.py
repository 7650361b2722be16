"""A version-1 BCC file written with zarr alone, as bcl 0.1 wrote it (docs/conversion.md):
arrays `a` and `b` at the root, the `bcl` attribute without NGFF metadata. The tests of
loading and upgrading old files use it, independent of bcl's writer."""
import zlib
from pathlib import Path

import numpy as np
import zarr
from zarr.codecs import BloscCodec


def crc(x: np.ndarray) -> str:
    return f"{zlib.crc32(np.ascontiguousarray(x, dtype='<f4').data):08x}"


def write_v1(path: Path, planes: dict, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0),
             checksums: bool = True, chunk: int = 64, **extra) -> Path:
    """`planes` {"a": array, "b": array} (or only "a" for a CC volume); `extra` adds or
    replaces keys of the bcl attribute."""
    shape = [int(n) for n in planes["a"].shape]
    attrs = {"format": "bcl-volume", "version": 1, "lattice": "bcc" if "b" in planes else "cc",
             "shape": shape, "spacing": [float(h) for h in spacing],
             "origin": [float(o) for o in origin], "dtype": "float32",
             "convention": "a[k, j, i] at origin + spacing * (i, j, k); b[k, j, i] at "
                           "origin + spacing * (i + 1/2, j + 1/2, k + 1/2)",
             "source": {"note": "written by tests/support/v1file.py"}, "signal": None,
             "content": "samples", "coefficients_for": None}
    if checksums:
        attrs["checksums"] = {name: crc(x) for name, x in planes.items()}
    attrs.update(extra)
    group = zarr.open_group(str(path), mode="w-")
    group.attrs["bcl"] = attrs
    for name, x in planes.items():
        arr = group.create_array(name, shape=tuple(shape), dtype="float32",
                                 chunks=tuple(min(chunk, n) for n in shape),
                                 compressors=[BloscCodec(cname="zstd", clevel=5,
                                                         shuffle="shuffle")],
                                 config={"write_empty_chunks": True})
        arr[:] = np.asarray(x, dtype=np.float32)
    return Path(path)

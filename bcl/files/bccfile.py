"""The BCC file: a zarr (v3) group, self-describing, chunked, readable without bcl.

Layout of `volume.bcc.zarr/`:
- array `a` (and `b` for a BCC volume), float32, shape (nz, ny, nx), chunks of at most 64^3,
  compressed losslessly with Blosc (zstd, byte shuffle);
- group attribute `bcl`: {"format": "bcl-volume", "version": 1, "lattice": "bcc" | "cc",
  "shape": [nz, ny, nx], "spacing": [hx, hy, hz], "origin": [x, y, z], "dtype": "float32",
  "convention": ..., "source": {...}, "signal": {...} or null}, and where the scan's
  orientation is known "space": "LPS" | "RAS" | "unknown" and "direction": [[...], [...],
  [...]] (the original direction matrix, rows; already applied to the arrays).
`a[k, j, i]` is the sample at `origin + spacing * (i, j, k)`, `b[k, j, i]` at
`origin + spacing * (i + 1/2, j + 1/2, k + 1/2)`. Any zarr v3 reader opens it:
`zarr.open_group(path)["b"][:]`, `group.attrs["bcl"]`.

Integrity (docs/reliability.md): bcl writes every chunk, including chunks that are all 0
(zarr skips those by default), so a missing chunk file means a damaged file, never zeros;
`save` also records each array's CRC-32 (of its float32 little-endian C-order bytes) in
`bcl["checksums"]`. `load` checks the attribute against the arrays (lattice, shape, dtype,
chunking), that every chunk file exists, that every chunk decodes, and the checksums where
recorded, and names what is wrong in one ValueError.
"""
from __future__ import annotations

import json
import math
import os
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from ..lattice.signals import MarschnerLobb
from ..lattice.volume import BCCVolume, CCVolume, Volume, owned
from .atomic import atomic_directory, deferred_interrupt
from .orientation import SPACES, as_rows

FORMAT = "bcl-volume"
VERSION = 1
CHUNK = 64
CONVENTION = ("a[k, j, i] at origin + spacing * (i, j, k); "
              "b[k, j, i] at origin + spacing * (i + 1/2, j + 1/2, k + 1/2)")


def chunks_for(shape, chunk: int = CHUNK) -> tuple[int, ...]:
    return tuple(min(chunk, n) for n in shape)


def describe(lattice: str, shape, spacing, origin, source: dict | None = None,
             signal: Any = None, coefficients_for: str | None = None,
             space: str | None = None, direction: Any = None) -> dict:
    """The `bcl` attribute of a volume file. `content` says whether the arrays hold samples
    or the coefficients of one filter (`coefficients_for`, a spec such as 'cwb-cubic:lam=0.25'),
    which every reader must honour. `space` and `direction` (the scan's orientation, already
    applied to the arrays) are written only when known."""
    sig = None
    if isinstance(signal, MarschnerLobb):
        sig = {"name": "marschner_lobb", "fm": signal.fm, "alpha": signal.alpha}
    return {"format": FORMAT, "version": VERSION, "lattice": lattice,
            "shape": [int(n) for n in shape], "spacing": [float(h) for h in spacing],
            "origin": [float(o) for o in origin], "dtype": "float32",
            "convention": CONVENTION, "source": source or {}, "signal": sig,
            "content": "coefficients" if coefficients_for else "samples",
            "coefficients_for": coefficients_for,
            **({"space": space} if space is not None else {}),
            **({"direction": as_rows(direction)} if direction is not None else {})}


def check_output(path: str | os.PathLike, force: bool = False,
                 inputs: tuple[str | os.PathLike, ...] = ()) -> Path:
    """The output path, after refusing: a symbolic link; the input itself or a folder that
    holds an input; an existing path unless `force`, and even with `force` anything but a
    BCC file bcl wrote (`check_replaceable`); a folder that does not exist or cannot be
    written."""
    out = Path(path)
    if out.is_symlink():
        raise ValueError(f"output {out} is a symbolic link; bcl does not write through links, "
                         f"give the real path ({out.resolve()})")
    target = out.resolve()
    for inp in inputs:
        real = Path(inp).resolve()
        if real == target:
            raise ValueError(f"output {out} is the input; choose another output path")
        if target in real.parents:
            raise ValueError(f"output {out} holds the input {inp}; choose another output path")
    if os.path.lexists(out):
        if not force:
            raise ValueError(f"output {out} exists; pass force=True (--force) to replace it")
        check_replaceable(out)
    parent = target.parent
    if not parent.is_dir():
        raise ValueError(f"cannot write {out}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"cannot write {out}: folder {parent} is not writable")
    return out


def check_replaceable(path: Path) -> None:
    """Raise unless `path` is a BCC file bcl wrote (or an empty folder), the one thing `force`
    may replace: a real folder holding nothing but zarr.json and the arrays a (and b), whose
    zarr.json carries bcl's attribute. Anything else (a file, a device, a link, a folder of
    other things) is refused, so --force can never delete data bcl did not write."""
    what = f"--force replaces only a BCC file that bcl wrote, and {path}"
    if path.is_symlink():
        raise ValueError(f"{what} is a symbolic link; remove it or choose another output")
    if not path.is_dir():
        kind = "a file" if path.is_file() else "not a folder (a device, pipe or socket)"
        raise ValueError(f"{what} is {kind}; remove it yourself or choose another output")
    entries = sorted(p.name for p in path.iterdir())
    if not entries:
        return   # an empty folder: replacing it loses nothing
    extra = [e for e in entries if e not in ("zarr.json", "a", "b")]
    if extra:
        shown = ", ".join(extra[:5]) + (", ..." if len(extra) > 5 else "")
        raise ValueError(f"{what} holds other things too ({shown}); remove them yourself or "
                         f"choose another output")
    arrays = [path / e for e in entries if e in ("a", "b")]
    if any(p.is_symlink() or not p.is_dir() for p in arrays):
        raise ValueError(f"{what} has an array that is not a plain folder; not replacing it")
    try:
        meta = json.loads((path / "zarr.json").read_text())
        ours = meta["attributes"]["bcl"]["format"] == FORMAT
    except (OSError, ValueError, KeyError, TypeError):
        ours = False
    if not ours:
        raise ValueError(f"{what} is not one (no bcl attribute in its zarr.json); remove it "
                         f"yourself or choose another output")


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


def create_group(tmp: Path, attrs: dict, names: tuple[str, ...], chunk: int = CHUNK):
    """A new zarr group at tmp with empty float32 arrays `names` of attrs["shape"], chunked
    in cubes of `chunk`."""
    import zarr
    from zarr.codecs import BloscCodec

    with deferred_interrupt():
        group = zarr.open_group(str(tmp), mode="w-")
        group.attrs["bcl"] = attrs
        shape = tuple(attrs["shape"])
        for name in names:
            group.create_array(name, shape=shape, dtype="float32",
                               chunks=chunks_for(shape, chunk),
                               compressors=[BloscCodec(cname="zstd", clevel=5,
                                                       shuffle="shuffle")])
    return group


def save(volume: Volume, path: str | os.PathLike, source: dict | None = None,
         force: bool = False) -> Path:
    """Write `volume` to a BCC file (a zarr group folder, conventionally *.bcc.zarr)."""
    if not isinstance(volume, (BCCVolume, CCVolume)):
        raise TypeError(
            f"volume must be a bcl.BCCVolume or bcl.CCVolume, not {type(volume).__name__}"
        )
    out = check_output(path, force)
    names = ("a", "b") if isinstance(volume, BCCVolume) else ("a",)
    attrs = describe(volume.lattice, volume.shape, volume.spacing, volume.origin, source,
                     volume.signal, volume.coefficients_for, volume.space, volume.direction)
    attrs["checksums"] = {name: checksum(plane) for name, plane in zip(names, volume.planes)}
    with atomic_directory(out, check_replaceable if force else None) as tmp:
        group = create_group(tmp, attrs, names)
        for name, plane in zip(names, volume.planes):
            write_array(group[name], plane)
    return out


def read_attrs(path: str | os.PathLike):
    """(zarr group, bcl attributes) of a volume file, or a clear error."""
    import zarr

    p = Path(path)
    if not p.exists():
        raise ValueError(f"no such volume file: {p}")
    try:
        group = zarr.open_group(str(p), mode="r")
        attrs = dict(group.attrs["bcl"])
    except Exception as exc:  # noqa: BLE001 - zarr raises many kinds; all mean "not ours"
        raise ValueError(
            f"{p} is not a bcl volume file (a zarr group with a 'bcl' attribute): {exc}"
        ) from None
    if attrs.get("format") != FORMAT:
        raise ValueError(f"{p} is not a bcl volume file (format {attrs.get('format')!r})")
    version = attrs.get("version")
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise ValueError(f"{p}: the bcl attribute's version must be a whole number such as "
                         f"{VERSION}, got {version!r}; the file is damaged")
    if version > VERSION:
        raise ValueError(f"{p} has version {version}; this bcl reads up to {VERSION}")
    return group, attrs


def _damaged(p, what: str) -> ValueError:
    return ValueError(f"{p} is damaged: {what}; convert or save it again from its source")


def check_attrs(p, attrs: dict) -> tuple[str, tuple[int, int, int]]:
    """(lattice, shape) of a volume file's bcl attribute, after checking every field `load`
    uses: lattice, shape, spacing, origin, signal, content."""
    for key in ("lattice", "shape", "spacing", "origin"):
        if key not in attrs:
            raise _damaged(p, f"its bcl attribute has no {key!r}")
    lattice = attrs["lattice"]
    if lattice not in ("bcc", "cc"):
        raise _damaged(p, f"lattice {lattice!r} in its bcl attribute (bcl reads 'bcc' and 'cc')")
    shape = attrs["shape"]
    if (not isinstance(shape, list) or len(shape) != 3
            or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in shape)):
        raise _damaged(p, f"shape {shape!r} in its bcl attribute (need three positive whole "
                          f"numbers [nz, ny, nx])")
    for key in ("spacing", "origin"):
        v = attrs[key]
        if (not isinstance(v, list) or len(v) != 3 or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                for x in v)):
            raise _damaged(p, f"{key} {v!r} in its bcl attribute (need three finite numbers "
                              f"[x, y, z])")
    sig = attrs.get("signal")
    if sig is not None:
        ok = (isinstance(sig, dict) and sig.get("name") == "marschner_lobb" and all(
            isinstance(sig.get(k), (int, float)) and not isinstance(sig.get(k), bool)
            and math.isfinite(sig.get(k)) for k in ("fm", "alpha")))
        if not ok:
            raise _damaged(p, f"signal {sig!r} in its bcl attribute (need null or "
                              f"{{'name': 'marschner_lobb', 'fm': number, 'alpha': number}})")
    if "space" in attrs and attrs["space"] not in SPACES:
        raise _damaged(p, f"space {attrs['space']!r} in its bcl attribute (need one of "
                          f"{', '.join(SPACES)})")
    d = attrs.get("direction")
    if d is not None and (not isinstance(d, list) or len(d) != 3 or not all(
            isinstance(row, list) and len(row) == 3 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                for x in row) for row in d)):
        raise _damaged(p, f"direction {d!r} in its bcl attribute (need three rows of three "
                          f"finite numbers)")
    return lattice, tuple(shape)  # type: ignore[return-value]


def _array(p, group, name: str, shape):
    """Array `name` of the group after checking it matches the attribute."""
    try:
        arr = group[name]
        chunks = tuple(arr.chunks)
        stored = tuple(arr.shape)
        dtype = str(arr.dtype)
    except Exception as exc:  # noqa: BLE001 - zarr raises many kinds for a broken array
        raise _damaged(p, f"array {name!r} is missing or unreadable "
                          f"({' '.join(str(exc).split()) or type(exc).__name__})") from None
    if stored != tuple(shape):
        raise _damaged(p, f"array {name!r} has shape {list(stored)} but the bcl attribute says "
                          f"{list(shape)}")
    if dtype != "float32":
        raise _damaged(p, f"array {name!r} holds {dtype}, not float32")
    if len(chunks) != 3 or min(chunks) < 1:
        raise _damaged(p, f"array {name!r} has chunk shape {list(chunks)}")
    return arr


def _check_chunks(p, arr, name: str) -> None:
    """Every chunk file of the array exists (bcl writes them all, `every_chunk`)."""
    stored, chunks = tuple(arr.shape), tuple(arr.chunks)
    grid = [range(-(-n // c)) for n, c in zip(stored, chunks)]
    encode = arr.metadata.encode_chunk_key
    missing = [key for k in grid[0] for j in grid[1] for i in grid[2]
               if not (Path(p) / name / (key := encode((k, j, i)))).is_file()]
    if missing:
        total = math.prod(len(g) for g in grid)
        shown = ", ".join(f"{name}/{m}" for m in missing[:3]) + (", ..." if len(missing) > 3
                                                                else "")
        raise _damaged(p, f"{len(missing)} of {total} chunk files of array {name!r} are missing "
                          f"({shown})")


def _read(p, arr, name: str, want: str | None) -> np.ndarray:
    """The whole array, read one slab of chunks at a time; a chunk that does not decode and a
    checksum that differs are errors naming the array."""
    out = np.empty(arr.shape, dtype=np.float32)
    step = arr.chunks[0]
    crc = 0
    for z in range(0, arr.shape[0], step):
        try:
            out[z:z + step] = arr[z:z + step]
        except Exception as exc:  # noqa: BLE001 - a codec error, a short chunk, garbage
            raise _damaged(p, f"a chunk of array {name!r} at z {z}..{min(z + step, arr.shape[0])}"
                              f" does not decode ({type(exc).__name__}: "
                              f"{' '.join(str(exc).split())[:120]})") from None
        crc = zlib.crc32(out[z:z + step].astype("<f4", copy=False).data, crc)
    if want is not None and f"{crc:08x}" != want:
        raise _damaged(p, f"array {name!r} has CRC-32 {crc:08x}, but {want} was recorded when "
                          f"it was written")
    return owned(out)


def load(path: str | os.PathLike) -> Volume:
    """Read a volume file written by `save` or `bcl convert` into memory, after checking it
    (module docstring): a damaged file is one ValueError naming what is wrong."""
    from ..conversion.pipeline import available_memory

    group, attrs = read_attrs(path)
    lattice, shape = check_attrs(path, attrs)
    sig = attrs.get("signal")
    signal = MarschnerLobb(sig["fm"], sig["alpha"]) if sig else None
    content = attrs.get("content", "samples")
    coefficients_for = attrs.get("coefficients_for")
    if content not in ("samples", "coefficients") or (content == "coefficients") != bool(
            coefficients_for):
        raise ValueError(f"{path}: inconsistent content {content!r} / coefficients_for "
                         f"{coefficients_for!r} in its bcl attribute; the file is damaged")
    names = ("a", "b") if lattice == "bcc" else ("a",)
    arrays = [_array(path, group, name, shape) for name in names]
    need = len(names) * 4 * math.prod(shape)   # the samples, read into the volume's own arrays
    have = available_memory()
    if need > have:
        raise ValueError(f"{path}: loading its {' x '.join(map(str, shape[::-1]))} "
                         f"{lattice.upper()} volume needs about {need / 2**30:.1f} GiB of memory, "
                         f"{have / 2**30:.1f} GiB is available; use a smaller volume (or bcl "
                         f"convert --out-of-core for conversions)")
    for name, arr in zip(names, arrays):
        _check_chunks(path, arr, name)
    sums = attrs.get("checksums") or {}
    if not isinstance(sums, dict):
        raise _damaged(path, f"checksums {sums!r} in its bcl attribute")
    planes = [_read(path, arr, name, sums.get(name)) for name, arr in zip(names, arrays)]
    kw = dict(spacing=attrs["spacing"], origin=attrs["origin"], signal=signal,
              coefficients_for=coefficients_for)
    try:
        vol = BCCVolume(*planes, **kw) if lattice == "bcc" else CCVolume(*planes, **kw)
    except (ValueError, TypeError) as exc:
        raise _damaged(path, str(exc)) from None
    vol.source = attrs.get("source", {})
    vol.space = attrs.get("space")
    if attrs.get("direction") is not None:
        vol.direction = tuple(tuple(float(x) for x in row) for row in attrs["direction"])
    return vol

"""The BCC file: a zarr (v3) group, self-describing, chunked, readable without bcl.

Layout of `volume.bcc.zarr/` (version 2; docs/conversion.md has both versions):
- group attribute `bcl`: {"format": "bcl-volume", "version": 2, "lattice": "bcc" | "cc",
  "shape": [nz, ny, nx], "spacing": [hx, hy, hz], "origin": [x, y, z], "unit": ... or null,
  "dtype": "float32", "convention": ..., "source": {...}, "signal": {...} or null,
  "content", "coefficients_for", "checksums", "generation" (random, new at every write),
  "statistics" (value range, percentiles and default iso of `a`, bcl.lattice.statistics;
  optional, computed on load where absent), "modality" ("ct", "mr", "other"; optional),
  where the scan's orientation is known "space":
  "LPS" | "RAS" | "unknown" and "direction": [[...], [...], [...]] (the original direction
  matrix, rows; already applied to the arrays), and whatever keys later bcl versions add};
- groups `a` (and `b` for a BCC volume), each an OME-NGFF 0.5 image (`ngff.py`) whose
  dataset `0` is a float32 array (nz, ny, nx), chunks of at most 64^3, Blosc zstd; with
  `"levels": n` > 1 in the attribute (a pyramid, bcl/conversion/pyramid.py), datasets `1` ..
  `n - 1` hold the coarser levels, level k again a BCC lattice: spacing * 2^k, the same
  origin, shape halved (rounded down) k times; `b` of level k half its spacing on.
Version 1 (still read) had the arrays themselves at `a` and `b`, without NGFF metadata.
`a[k, j, i]` is the sample at `origin + spacing * (i, j, k)`, `b[k, j, i]` at
`origin + spacing * (i + 1/2, j + 1/2, k + 1/2)`; the NGFF translation of `b` says the same.

Integrity (docs/reliability.md): bcl writes every chunk, including chunks that are all 0
(zarr skips those by default), so a missing chunk file means a damaged file, never zeros;
`save` also records each sub-lattice's CRC-32 (of its float32 little-endian C-order bytes) in
`bcl["checksums"]`, keyed "a" and "b" in both versions (a coarser level k: "a/k", "b/k").
`open_file` checks the attribute against the arrays (lattice, shape, dtype, chunking, each
level's) and, in version 2, against each NGFF image's scale and translation per level;
`load` also checks that every chunk file exists, that every chunk decodes, and the
checksums where recorded, and names what is wrong in one ValueError; a file replaced while
`load` reads it (a new folder renamed onto its name) is read again (`reread_if_replaced`).
"""
from __future__ import annotations

import itertools
import math
import os
import re
import time
import uuid
import zlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import memory
from ..lattice.levels import level_shape, level_spacing, max_levels
from ..lattice.signals import MarschnerLobb
from ..lattice.statistics import Statistics
from ..lattice.volume import MODALITIES, BCCVolume, CCVolume, Volume, owned
from . import ngff, zarr_reads
from .atomic import atomic_directory, deferred_interrupt, identity
from .jsonfile import check_zarr_metadata, read_json
from .orientation import SPACES, as_rows

FORMAT = "bcl-volume"
VERSION = 2          # the version `save` writes; `load` reads 1 and 2
CHUNK = 64
CONVENTION = ("a[k, j, i] at origin + spacing * (i, j, k); "
              "b[k, j, i] at origin + spacing * (i + 1/2, j + 1/2, k + 1/2)")


def chunks_for(shape, chunk: int = CHUNK) -> tuple[int, ...]:
    return tuple(min(chunk, n) for n in shape)


def array_path(version: int, name: str, level: int = 0) -> str:
    """Where sub-lattice `name` is stored: `a` in version 1, the NGFF level `a/0` in 2 (a
    coarser level k of a pyramid: `a/k`)."""
    return name if version == 1 else f"{name}/{level}"


def level_key(name: str, level: int) -> str:
    """The checksum key of sub-lattice `name` at `level`: "a", "b" for the full resolution
    (as in files without a pyramid), "a/1", "b/1", ... for the coarser levels."""
    return name if level == 0 else f"{name}/{level}"


def sublattice_origin(name: str, spacing: Sequence[float], origin: Sequence[float]
                      ) -> tuple[float, ...]:
    """World (x, y, z) of sample [0, 0, 0] of sub-lattice `name`: `b` sits half a cell on."""
    half = 0.5 if name == "b" else 0.0
    return tuple(float(o) + half * float(h) for o, h in zip(origin, spacing))


def describe(lattice: str, shape, spacing, origin, source: dict | None = None,
             signal: Any = None, coefficients_for: str | None = None,
             unit: str | None = None, space: str | None = None,
             direction: Any = None, statistics: Statistics | None = None,
             modality: str | None = None) -> dict:
    """The `bcl` attribute of a volume file. `content` says whether the arrays hold samples
    or the coefficients of one filter (`coefficients_for`, a spec such as 'cwb-cubic:lam=0.25'),
    which every reader must honour. `unit` is the length unit of spacing and origin (a
    UDUNITS-2 name such as "millimeter", as NGFF axes use), or None where unknown. `space`
    and `direction` (the scan's orientation, already applied to the arrays) are written only
    when known, as are `statistics` (of `a`) and `modality`."""
    sig = None
    if isinstance(signal, MarschnerLobb):
        sig = {"name": "marschner_lobb", "fm": signal.fm, "alpha": signal.alpha}
    return {"format": FORMAT, "version": VERSION, "lattice": lattice,
            "shape": [int(n) for n in shape], "spacing": [float(h) for h in spacing],
            "origin": [float(o) for o in origin], "unit": ngff.check_unit(unit),
            "dtype": "float32",
            "convention": CONVENTION, "source": source or {}, "signal": sig,
            "content": "coefficients" if coefficients_for else "samples",
            "coefficients_for": coefficients_for,
            **({"space": space} if space is not None else {}),
            **({"direction": as_rows(direction)} if direction is not None else {}),
            **({"statistics": statistics.to_json()} if statistics is not None else {}),
            **({"modality": check_modality(modality)} if modality is not None else {})}


def check_modality(modality: str) -> str:
    """`modality` if it is one of MODALITIES, else a clear error."""
    if modality not in MODALITIES:
        raise ValueError(f"modality {modality!r} is not one of {', '.join(MODALITIES)}")
    return modality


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
        meta = read_json(path / "zarr.json", "its metadata") if os.path.lexists(
            path / "zarr.json") else {}
    except ValueError as exc:
        raise ValueError(f"{what} is not one: {exc}; remove it yourself or choose another "
                         f"output") from None
    try:
        ours = meta["attributes"]["bcl"]["format"] == FORMAT
    except (KeyError, TypeError):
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


def level_placements(name: str, attrs: dict) -> list[tuple[tuple[float, ...], tuple[float, ...]]]:
    """(spacing, origin) of sub-lattice `name` at each level the attribute records."""
    out = []
    for k in range(attrs.get("levels", 1)):
        h = level_spacing(attrs["spacing"], k)
        out.append((h, sublattice_origin(name, h, attrs["origin"])))
    return out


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
    """`volume` if it is one a BCC file stores (a BCCVolume or a CCVolume)."""
    if not isinstance(volume, (BCCVolume, CCVolume)):
        raise TypeError(
            f"volume must be a bcl.BCCVolume or bcl.CCVolume, not {type(volume).__name__}"
        )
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
    names = ("a", "b") if isinstance(volume, BCCVolume) else ("a",)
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


def is_bcl_file(path: str | os.PathLike) -> bool:
    """Whether `path` is a zarr group carrying bcl's attribute (a volume file bcl wrote,
    damaged or not), as opposed to a scan that still needs converting."""
    meta = Path(path) / "zarr.json"
    try:
        return meta.is_file() and "bcl" in read_json(meta, "metadata").get("attributes", {})
    except (ValueError, AttributeError):
        return False


def read_attrs(path: str | os.PathLike):
    """(zarr group, bcl attributes) of a volume file, or a clear error."""
    import zarr

    p = Path(path)
    if not p.exists():
        raise ValueError(f"no such volume file: {p}")
    if not (p / "zarr.json").is_file() and not (p / ".zgroup").is_file():
        raise ValueError(f"{p} is not a bcl volume file (a zarr folder whose metadata holds a "
                         f"'bcl' attribute); if it is a scan, convert it first: bcl convert "
                         f"{p} OUT.bcc.zarr (bcl view shows scans directly)")
    try:        # before zarr reads any of it: a pipe or a deep nesting would hang or crash it
        check_zarr_metadata(p)
    except ValueError as exc:
        raise _damaged(p, str(exc)) from None
    try:
        group = zarr.open_group(str(p), mode="r")
        attrs = dict(group.attrs["bcl"])
    except Exception as exc:  # noqa: BLE001 - zarr raises many kinds; all mean "not ours"
        why = "no 'bcl' attribute" if isinstance(exc, KeyError) else " ".join(str(exc).split())
        raise ValueError(
            f"{p} is not a bcl volume file (a zarr group with a 'bcl' attribute): {why}"
        ) from None
    if attrs.get("format") != FORMAT:
        raise ValueError(f"{p} is not a bcl volume file (format {attrs.get('format')!r})")
    version = attrs.get("version")
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise ValueError(f"{p}: the bcl attribute's version must be a whole number such as "
                         f"{VERSION}, got {version!r}; the file is damaged")
    if version > VERSION:
        raise ValueError(f"{p} has version {version}; this bcl reads up to {VERSION}: "
                         f"update bcl to read it")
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
    try:        # the volume's own checks of spacing and origin (ranges), before any use
        CCVolume(np.zeros((1, 1, 1), np.float32), spacing=attrs["spacing"],
                 origin=attrs["origin"])
    except ValueError as exc:
        raise _damaged(p, str(exc)) from None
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
    content, coefficients_for = attrs.get("content", "samples"), attrs.get("coefficients_for")
    if content not in ("samples", "coefficients") or (content == "coefficients") != bool(
            coefficients_for):
        raise _damaged(p, f"inconsistent content {content!r} / coefficients_for "
                          f"{coefficients_for!r} in its bcl attribute")
    if not isinstance(attrs.get("source", {}), dict):
        raise _damaged(p, f"source {attrs.get('source')!r} in its bcl attribute (need an "
                          f"object of provenance fields)")
    if "modality" in attrs and attrs["modality"] not in MODALITIES:
        raise _damaged(p, f"modality {attrs['modality']!r} in its bcl attribute (need one of "
                          f"{', '.join(MODALITIES)})")
    if "statistics" in attrs:
        try:
            Statistics.from_json(attrs["statistics"])
        except ValueError as exc:
            raise _damaged(p, f"{exc} in its bcl attribute") from None
    unit = attrs.get("unit")
    if unit is not None and (not isinstance(unit, str) or not unit):
        raise _damaged(p, f"unit {unit!r} in its bcl attribute (need null or a unit name such "
                          f"as 'millimeter')")
    levels = attrs.get("levels", 1)
    if (isinstance(levels, bool) or not isinstance(levels, int) or levels < 1
            or levels > max_levels(shape)
            or (levels > 1 and (lattice != "bcc" or attrs.get("version") == 1))):
        raise _damaged(p, f"levels {levels!r} in its bcl attribute (need a whole number >= 1 "
                          f"whose coarsest level keeps a sample per axis, and > 1 only in a "
                          f"version-2 BCC file)")
    return lattice, tuple(shape)  # type: ignore[return-value]


def _array(p, group, name: str, shape):
    """Array `name` (a path in the group) after checking it matches the attribute."""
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


def _same(got: Any, want: Any) -> bool:
    """Equal, numbers to 1e-9 relative (a tool that rewrites the metadata may round)."""
    if isinstance(want, tuple) and want and isinstance(want[0], float):
        return len(got) == len(want) and all(
            math.isclose(g, w, rel_tol=1e-9, abs_tol=1e-300) for g, w in zip(got, want))
    return got == want


def _check_image(p, group, name: str, attrs: dict) -> None:
    """A version-2 sub-lattice's NGFF metadata places every level where the bcl attribute
    says."""
    try:
        found = ngff.placements(dict(group[name].attrs), f"{p}/{name}")
    except ValueError as exc:
        raise _damaged(p, f"the OME-NGFF metadata of {name!r} is not bcl's ({exc})") from None
    except Exception as exc:  # noqa: BLE001 - zarr raises many kinds for a broken group
        raise _damaged(p, f"group {name!r} is unreadable ({type(exc).__name__})") from None
    wanted = level_placements(name, attrs)
    if len(found) != len(wanted):
        raise _damaged(p, f"sub-lattice {name!r} lists {len(found)} OME-NGFF datasets, but the "
                          f"bcl attribute gives {len(wanted)} level(s)")
    what = ("dataset path", "scale (x, y, z)", "translation (x, y, z)", "unit", "extra axes")
    for k, (where, (spacing, origin)) in enumerate(zip(found, wanted)):
        want = (str(k), spacing, origin, attrs.get("unit"), ())
        got = (where.path, where.spacing, where.origin, where.unit, where.extra_axes)
        diff = "; ".join(f"{w} {g!r}, but the bcl attribute gives {v!r}"
                         for w, g, v in zip(what, got, want) if not _same(g, v))
        if diff:
            level = "" if k == 0 else f" (level {k})"
            raise _damaged(p, f"sub-lattice {name!r} disagrees with the root attributes: its "
                              f"OME-NGFF{level} {diff}")


@dataclass
class BCCFile:
    """A volume file opened and checked without reading its samples: the bcl attribute, the
    lattice, the shape (nz, ny, nx) and each sub-lattice's zarr array, in order a, b; and
    per pyramid level (levels[0] is `arrays`) the same."""

    path: Path
    attrs: dict
    lattice: str
    shape: tuple[int, int, int]
    arrays: dict[str, Any]
    levels: list[dict[str, Any]]

    @property
    def version(self) -> int:
        return self.attrs["version"]


def open_file(path: str | os.PathLike) -> BCCFile:
    """Open a volume file of either version and check its metadata (module docstring); the
    samples stay on disk (zarr arrays), for `load` or a lazy viewer to read."""
    group, attrs = read_attrs(path)
    lattice, shape = check_attrs(path, attrs)
    names = ("a", "b") if lattice == "bcc" else ("a",)
    levels = [{name: _array(path, group, array_path(attrs["version"], name, k),
                            level_shape(shape, k)) for name in names}
              for k in range(attrs.get("levels", 1))]
    if attrs["version"] >= 2:
        for name in names:
            _check_image(path, group, name, attrs)
    sums = attrs.get("checksums") or {}
    if not isinstance(sums, dict):
        raise _damaged(path, f"checksums {sums!r} in its bcl attribute")
    return BCCFile(Path(path), attrs, lattice, shape, levels[0], levels)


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
        raise _damaged(p, f"{count:,} of {total:,} chunk files of array {name!r} are missing "
                          f"({shown})")


def check_level(f: BCCFile, level: object) -> int:
    """`level` if the file has it (a whole number in 0 .. levels - 1), else a clear error."""
    if isinstance(level, bool) or not isinstance(level, int) or not 0 <= level < len(f.levels):
        hint = " (bcl convert --levels N makes a pyramid)" if len(f.levels) == 1 else ""
        raise ValueError(f"{f.path} has {len(f.levels)} level(s), 0 to {len(f.levels) - 1}; "
                         f"level {level!r} is not one of them{hint}")
    return level


def read_slabs(f: BCCFile, name: str, level: int = 0) -> Iterator[tuple[int, np.ndarray]]:
    """(z, slab) of sub-lattice `name` (at pyramid `level`), one slab of chunks at a time,
    after checking that every chunk file exists; a chunk that does not decode, and at the
    end a checksum that differs from the recorded one, are errors naming the array."""
    arr = f.levels[check_level(f, level)][name]
    check_chunks(f.path, arr)
    step = arr.chunks[0]
    slab_bytes = 4 * step * math.prod(arr.shape[1:])
    if slab_bytes > memory.available_memory() // 2:
        raise _damaged(f.path, f"array {arr.path!r} is chunked {list(arr.chunks)}: one slab of "
                               f"its chunks needs {slab_bytes / 2**30:.1f} GiB of memory (bcl "
                               f"writes chunks of at most {CHUNK}^3)")
    crc = 0
    for z in range(0, arr.shape[0], step):
        try:
            slab = np.asarray(arr[z:z + step], dtype=np.float32)
        except Exception as exc:  # noqa: BLE001 - a codec error, a short chunk, garbage
            zarr_reads.settle()   # the slab's other reads, before the one error line
            raise _damaged(f.path, f"a chunk of array {arr.path!r} at z "
                                   f"{z}..{min(z + step, arr.shape[0])} does not decode "
                                   f"({type(exc).__name__}: "
                                   f"{' '.join(str(exc).split())[:120]})") from None
        crc = zlib.crc32(slab.astype("<f4", copy=False).data, crc)
        yield z, slab
    want = (f.attrs.get("checksums") or {}).get(level_key(name, level))
    if want is not None and f"{crc:08x}" != want:
        raise _damaged(f.path, f"array {arr.path!r} has CRC-32 {crc:08x}, but {want} was "
                               f"recorded when it was written")


REREADS = 20   # reads of a file that is replaced while being read, before giving up
MISSING_REREADS = 10   # of them, reads of a name that holds no folder (mid-swap: ~0.3 s)


def _folder_identity(path: str | os.PathLike) -> tuple[int, ...] | None:
    try:
        return identity(os.stat(path))
    except OSError:
        return None          # nothing holds the name: a writer is between its two renames


def _generation_now(path: str | os.PathLike) -> object:
    """The generation recorded in the root zarr.json at `path` now (None in files from an
    older bcl); "unreadable" where it cannot be read (the same each time, so a damaged file
    is not read again and again: a folder missing mid-swap shows in its identity)."""
    try:
        meta = read_json(Path(path) / "zarr.json", "the metadata of")
        return meta["attributes"]["bcl"].get("generation")
    except (OSError, ValueError, LookupError, TypeError, AttributeError):
        return "unreadable"


def reread_if_replaced(path: str | os.PathLike, read: Callable[[], tuple[Any, object]]) -> Any:
    """The result of `read()` (which returns it with the generation of the file it opened),
    read again when the file at `path` was replaced meanwhile: a writer (`--force`,
    `upgrade`) swaps a complete new folder onto the name, so one that opened the old
    file's metadata would read the new file's chunks by path. A replacement shows as a
    different folder at `path` (device, inode, change time) or a different generation in
    its zarr.json than at the start; the read may then also have failed on a chunk folder the
    swap took away (an OSError). An error from a read during which nothing was replaced
    stands: a damaged file stays damaged."""
    for attempt in range(1, REREADS + 1):
        # the folder and the generation its zarr.json names: a folder's inode number can be
        # reused at once by the next writer's folder, the random generation cannot
        before = (_folder_identity(path), _generation_now(path))
        try:
            result, generation = read()
        except (ValueError, OSError):
            after = (_folder_identity(path), _generation_now(path))
            # no folder at the name: maybe a writer between its two renames (microseconds),
            # so look again a few times; a file that is really missing is said soon after
            mid_swap = None in (before[0], after[0]) and attempt <= MISSING_REREADS
            if attempt == REREADS or (after == before and not mid_swap):
                raise
        else:
            if ((_folder_identity(path), _generation_now(path)) == before
                    and generation == before[1]):
                return result
        time.sleep(min(0.1, 0.005 * attempt))      # let the writer finish its swap
    raise ValueError(f"{path} was replaced {REREADS} times while it was being read; read it "
                     f"again once its writer has finished")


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
        vol = BCCVolume(*planes, **kw) if lattice == "bcc" else CCVolume(*planes, **kw)
    except (ValueError, TypeError) as exc:
        raise _damaged(path, str(exc)) from None
    vol.source = attrs.get("source", {})
    vol.space = attrs.get("space")
    vol.modality = attrs.get("modality")
    if "statistics" in attrs and level == 0:   # a coarser level's differ a little: computed
        vol.statistics = Statistics.from_json(attrs["statistics"])
    if attrs.get("direction") is not None:
        vol.direction = tuple(tuple(float(x) for x in row) for row in attrs["direction"])
    return vol, attrs.get("generation")

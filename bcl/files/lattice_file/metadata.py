"""A lattice volume file opened and checked without reading its samples: the `bcl`
attribute (attributes.py), each sub-lattice's arrays against it (shape, dtype, chunking,
per level) and, in version 2, each NGFF image's placement per level."""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...lattice.levels import level_shape
from .. import ngff
from ..jsonfile import check_zarr_metadata, read_json
from .attributes import check_attrs, damaged
from .layout import FORMAT, VERSION, array_path, level_placements, stored_names, sublattices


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
        raise damaged(p, str(exc)) from None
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




def check_array(p, group, name: str, shape):
    """Array `name` (a path in the group) after checking it matches the attribute."""
    try:
        arr = group[name]
        chunks = tuple(arr.chunks)
        stored = tuple(arr.shape)
        dtype = str(arr.dtype)
    except Exception as exc:  # noqa: BLE001 - zarr raises many kinds for a broken array
        raise damaged(p, f"array {name!r} is missing or unreadable "
                          f"({' '.join(str(exc).split()) or type(exc).__name__})") from None
    if stored != tuple(shape):
        raise damaged(p, f"array {name!r} has shape {list(stored)} but the bcl attribute says "
                          f"{list(shape)}")
    if dtype != "float32":
        raise damaged(p, f"array {name!r} holds {dtype}, not float32")
    if len(chunks) != 3 or min(chunks) < 1:
        raise damaged(p, f"array {name!r} has chunk shape {list(chunks)}")
    return arr


def _same(got: Any, want: Any) -> bool:
    """Equal, numbers to 1e-9 relative (a tool that rewrites the metadata may round)."""
    if isinstance(want, tuple) and want and isinstance(want[0], float):
        return len(got) == len(want) and all(
            math.isclose(g, w, rel_tol=1e-9, abs_tol=1e-300) for g, w in zip(got, want))
    return got == want


def check_image(p, group, name: str, attrs: dict) -> None:
    """A version-2 sub-lattice's NGFF metadata places every level where the bcl attribute
    says."""
    try:
        found = ngff.placements(dict(group[name].attrs), f"{p}/{name}")
    except ValueError as exc:
        raise damaged(p, f"the OME-NGFF metadata of {name!r} is not bcl's ({exc})") from None
    except Exception as exc:  # noqa: BLE001 - zarr raises many kinds for a broken group
        raise damaged(p, f"group {name!r} is unreadable ({type(exc).__name__})") from None
    wanted = level_placements(name, attrs)
    if len(found) != len(wanted):
        raise damaged(p, f"sub-lattice {name!r} lists {len(found)} OME-NGFF datasets, but the "
                          f"bcl attribute gives {len(wanted)} level(s)")
    what = ("dataset path", "scale (x, y, z)", "translation (x, y, z)", "unit", "extra axes")
    for k, (where, (spacing, origin)) in enumerate(zip(found, wanted)):
        want = (str(k), spacing, origin, attrs.get("unit"), ())
        got = (where.path, where.spacing, where.origin, where.unit, where.extra_axes)
        diff = "; ".join(f"{w} {g!r}, but the bcl attribute gives {v!r}"
                         for w, g, v in zip(what, got, want) if not _same(g, v))
        if diff:
            level = "" if k == 0 else f" (level {k})"
            raise damaged(p, f"sub-lattice {name!r} disagrees with the root attributes: its "
                              f"OME-NGFF{level} {diff}")


def check_cosets(p, lattice: str, version: int) -> None:
    """Every coset folder `lattice` stores is there; else an error naming the lattice's
    cosets and the ones the file holds (a BCC file whose attribute says FCC, a lost coset)."""
    names = sublattices(lattice)
    held = [n for n in stored_names() if (Path(p) / n).is_dir()]
    missing = [n for n in names if n not in held]
    if missing:
        raise damaged(p, f"array {array_path(version, missing[0])!r} is missing: lattice "
                         f"{lattice!r} in its bcl attribute stores the cosets "
                         f"{', '.join(names)}, the file holds {', '.join(held) or 'none'}")


@dataclass
class LatticeFile:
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


def open_file(path: str | os.PathLike) -> LatticeFile:
    """Open a volume file of either version and check its metadata (module docstring); the
    samples stay on disk (zarr arrays), for `load` or a lazy viewer to read."""
    group, attrs = read_attrs(path)
    lattice, shape = check_attrs(path, attrs)
    names = sublattices(lattice)
    check_cosets(path, lattice, attrs["version"])
    levels = [{name: check_array(path, group, array_path(attrs["version"], name, k),
                            level_shape(shape, k)) for name in names}
              for k in range(attrs.get("levels", 1))]
    if attrs["version"] >= 2:
        for name in names:
            check_image(path, group, name, attrs)
    sums = attrs.get("checksums") or {}
    if not isinstance(sums, dict):
        raise damaged(path, f"checksums {sums!r} in its bcl attribute")
    return LatticeFile(Path(path), attrs, lattice, shape, levels[0], levels)


def check_level(f: LatticeFile, level: object) -> int:
    """`level` if the file has it (a whole number in 0 .. levels - 1), else a clear error."""
    if isinstance(level, bool) or not isinstance(level, int) or not 0 <= level < len(f.levels):
        hint = " (bcl convert --levels N makes a pyramid)" if len(f.levels) == 1 else ""
        raise ValueError(f"{f.path} has {len(f.levels)} level(s), 0 to {len(f.levels) - 1}; "
                         f"level {level!r} is not one of them{hint}")
    return level

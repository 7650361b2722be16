"""Which path a lattice volume file may be written to: never through a link, onto an input
or into a folder that cannot take it, and with `force` over nothing but a file bcl wrote."""
from __future__ import annotations

import os
from pathlib import Path

from ..jsonfile import read_json
from .layout import FORMAT, stored_names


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
    """Raise unless `path` is a lattice file bcl wrote (BCC, CC or FCC; or an empty folder),
    the one thing `force` may replace: a real folder holding nothing but zarr.json and its
    cosets' arrays (a and b, or c0 to c3), whose zarr.json carries bcl's attribute. Anything
    else (a file, a device, a link, a folder of other things) is refused, so --force can
    never delete data bcl did not write."""
    what = f"--force replaces only a lattice file that bcl wrote, and {path}"
    if path.is_symlink():
        raise ValueError(f"{what} is a symbolic link; remove it or choose another output")
    if not path.is_dir():
        kind = "a file" if path.is_file() else "not a folder (a device, pipe or socket)"
        raise ValueError(f"{what} is {kind}; remove it yourself or choose another output")
    entries = sorted(p.name for p in path.iterdir())
    if not entries:
        return   # an empty folder: replacing it loses nothing
    arrays = stored_names()
    extra = [e for e in entries if e != "zarr.json" and e not in arrays]
    if extra:
        shown = ", ".join(extra[:5]) + (", ..." if len(extra) > 5 else "")
        raise ValueError(f"{what} holds other things too ({shown}); remove them yourself or "
                         f"choose another output")
    stored = [path / e for e in entries if e in arrays]
    if any(p.is_symlink() or not p.is_dir() for p in stored):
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

"""Reading the small JSON files bcl is handed (a transfer function, a camera file, the
`zarr.json` of a volume): each is refused in one ValueError naming the file unless it is a
regular file within a size and a nesting bound. Opened without blocking and checked before
any byte is read, so a FIFO cannot hang a reader, a huge file cannot fill memory and a deep
nesting cannot exhaust Python's recursion (json raised RecursionError on 100k `[`).
"""
from __future__ import annotations

import json
import math
import os
import re
import stat
from pathlib import Path
from typing import Any

import numpy as np

MAX_BYTES = 16 * 2**20     # far above any transfer function, camera or zarr.json bcl writes
MAX_DEPTH = 64             # bcl's own files nest 6 deep
METADATA = ("zarr.json", ".zgroup", ".zarray", ".zattrs")   # zarr v3 and v2
_STRING = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"')


def finite_number(x: Any) -> bool:
    """Whether JSON value x is a finite number (not a bool): an integer beyond float's range
    is not (json reads any integer; math.isfinite raises OverflowError on one)."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return False
    try:
        return math.isfinite(x)
    except OverflowError:
        return False


def _kind(mode: int) -> str:
    return ("a folder" if stat.S_ISDIR(mode) else "a pipe (FIFO)" if stat.S_ISFIFO(mode)
            else "a socket" if stat.S_ISSOCK(mode) else "a device")


def read_bytes(path: str | os.PathLike, what: str, max_bytes: int = MAX_BYTES) -> bytes:
    """The bytes of regular file `path` (links followed), at most `max_bytes`; `what` names
    the file in the error ("transfer function", "camera file", ...)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise ValueError(f"cannot read {what} {path}: {exc.strerror}") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise ValueError(f"{what} {path} is {_kind(mode)}, not a regular file")
        with os.fdopen(fd, "rb", closefd=False) as f:
            data = f.read(max_bytes + 1)
    finally:
        os.close(fd)
    _check_size(data, f"{what} {path}", max_bytes)
    return data


def _check_size(data: bytes, name: str, max_bytes: int) -> None:
    if len(data) > max_bytes:
        size = (f"{max_bytes // 2**20} MiB" if max_bytes >= 2**20 else f"{max_bytes // 2**10} KiB")
        raise ValueError(f"{name} is larger than {size}, the most bcl reads as JSON; is it "
                         f"the right file?")


def nesting(data: bytes) -> int:
    """How deep arrays and objects nest in JSON text `data` (brackets inside strings do not
    count); a cheap scan that needs no parse."""
    code = np.frombuffer(_STRING.sub(b'""', data), np.uint8)
    step = (np.isin(code, (ord("["), ord("{"))).astype(np.int64)
            - np.isin(code, (ord("]"), ord("}"))))
    return int(np.cumsum(step).max()) if len(step) else 0


def read_json(path: str | os.PathLike, what: str, max_bytes: int = MAX_BYTES,
              **loads: Any) -> Any:
    """JSON file `path` parsed (keywords go to json.loads), after `read_bytes` and a check
    that it is UTF-8 nesting at most MAX_DEPTH deep; ValueError naming the file otherwise."""
    return parse_json(read_bytes(path, what, max_bytes), f"{what} {path}", max_bytes, **loads)


def parse_json(data: bytes, name: str, max_bytes: int = MAX_BYTES, **loads: Any) -> Any:
    """JSON text already in memory (`data`, e.g. a file a client sent) parsed under the bounds
    of `read_json`: at most `max_bytes`, UTF-8, nesting at most MAX_DEPTH deep; ValueError
    starting with `name` ("transfer function x.json") otherwise."""
    _check_size(data, name, max_bytes)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{name} is not JSON text (not UTF-8 at byte {exc.start}; a "
                         f"binary file?)") from None
    depth = nesting(data)
    if depth > MAX_DEPTH:
        raise ValueError(f"{name} nests {depth} levels deep; bcl reads JSON up to "
                         f"{MAX_DEPTH} levels")
    try:
        return json.loads(text, **loads)
    except ValueError as exc:   # JSONDecodeError, or a parse hook's refusal
        raise ValueError(f"{name} is not JSON: {exc}") from None


def check_zarr_metadata(root: str | os.PathLike, what: str = "volume metadata") -> None:
    """Read every zarr metadata file of the group at `root` with `read_json`, the groups'
    children too, before zarr opens any of them (zarr would block on a FIFO and recurse
    without bound on deep nesting). Chunk folders are not entered: only a group's children
    are, and an array's zarr.json names it an array."""
    folders = [Path(root)]
    while folders:
        folder = folders.pop()
        group = folder == Path(root)
        for name in METADATA:
            if os.path.lexists(folder / name):
                meta = read_json(folder / name, what)
                if name == ".zgroup" or (name == "zarr.json" and isinstance(meta, dict)
                                         and meta.get("node_type") == "group"):
                    group = True
        if group and folder.is_dir():
            folders += [Path(e.path) for e in os.scandir(folder)
                        if e.is_dir() and e.name != "c"]

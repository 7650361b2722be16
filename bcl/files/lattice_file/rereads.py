"""A file replaced while it is read: a writer (`--force`, `upgrade`) swaps a complete new
folder onto the name, so a reader that opened the old file's metadata could read the new
file's chunks by path; such a read is done again, never returned mixed."""
from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..atomic import identity
from ..jsonfile import read_json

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

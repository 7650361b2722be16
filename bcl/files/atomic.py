"""Atomic writes: a file or folder appears under its name whole, or not at all, and an old
one is replaced only once the new one is complete. Ctrl-C at any moment leaves no partial
output: interrupts are held back while bytes are being handed to a writer (so no write is
still in flight when the partial output is removed) and while names are being swapped.
A run killed outright (SIGKILL, power loss) can leave a hidden `.NAME.partial-PID-XXXXXXXX`
beside the output; the next write of the same output removes it once process PID is gone.
Names bcl picks itself are first reserved (`reserve`: an exclusive create, no link
followed) and then filled the same way, so they never replace anything already there.
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import threading
import uuid
from collections import deque
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

# how a finished temporary file takes its name: (temporary, name) -> None
Place = Callable[[Path, Path], None]


@contextmanager
def deferred_interrupt() -> Iterator[None]:
    """Hold Ctrl-C (SIGINT) until the block ends, then raise KeyboardInterrupt. Only the main
    thread receives signals; elsewhere this does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        raise KeyboardInterrupt


def _leftover(path: Path, kind: str, suffix: str = "") -> Path:
    """A hidden name beside `path` for a write in progress ('partial') or an old copy being
    replaced ('old'), tagged with this process id; `suffix` keeps a file's extension."""
    stem = path.name[: -len(suffix)] if suffix else path.name
    return path.with_name(f".{stem}.{kind}-{os.getpid()}-{uuid.uuid4().hex[:8]}{suffix}")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def sweep_stale(path: Path, folders: bool = False) -> list[Path]:
    """Clean up after a writer of `path` that was killed outright (see `_leftover`; only
    leftovers whose process is gone): a partial write is removed; an old copy is removed if
    `path` exists (the swap was done) and put back as `path` if not (killed between the two
    renames). Only leftovers of the kind this writer makes are touched: regular files for a
    file's writer, real folders for a folder's (`folders`), so a folder that merely carries
    such a name beside an image is never removed. Returns the leftovers handled."""
    removed: list[Path] = []
    if not path.parent.is_dir():
        return removed
    pattern = re.compile(rf"\.{re.escape(path.stem)}(?:{re.escape(path.suffix)})?"
                         rf"\.(?:partial|old)-(\d+)-[0-9a-f]{{8}}(?:{re.escape(path.suffix)})?")
    for left in path.parent.iterdir():
        m = pattern.fullmatch(left.name)
        kind = (left.is_dir() if folders else left.is_file()) and not left.is_symlink()
        if m and kind and int(m.group(1)) != os.getpid() and not _alive(int(m.group(1))):
            if ".old-" in left.name and not os.path.lexists(path):
                os.replace(left, path)
            else:
                _remove(left)
            removed.append(left)
    return removed


def _remove(p: Path) -> None:
    if p.is_dir() and not p.is_symlink():
        shutil.rmtree(p, ignore_errors=True)
    elif p.exists() or p.is_symlink():
        p.unlink(missing_ok=True)


def _fsync(path: Path) -> None:
    """Flush a written file to the disk before it is renamed into place."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class Placed:
    """The outputs this process has put in place since `clear` (the CLI clears it at each
    command), so that a Ctrl-C deferred until a rename finished can say what was written
    whole (cli/main.py). Only the last few names are kept, with the count: a long-lived
    process (a viewer writing snapshots all day) must not grow a list without end."""

    KEEP = 3

    def __init__(self) -> None:
        self.count = 0
        self.last: deque[Path] = deque(maxlen=self.KEEP)

    def add(self, path: Path) -> None:
        self.count += 1
        self.last.append(path)

    def clear(self) -> None:
        self.count = 0
        self.last.clear()


placed = Placed()


@contextmanager
def atomic_file(path: str | os.PathLike,
                place: Place = os.replace) -> Iterator[Path]:
    """Yield a temporary name beside `path` with the same suffix (writers that pick the
    format from the extension still work); on success `place(tmp, path)` gives it the name
    (by default replacing `path`; `Reservation.place` fills a reserved name only), on any
    error or interrupt it is removed and `path` is untouched."""
    path = Path(path)
    sweep_stale(path)
    tmp = _leftover(path, "partial", path.suffix)
    try:
        yield tmp
        _fsync(tmp)
        with deferred_interrupt():
            place(tmp, path)
            placed.add(path)
    finally:
        with deferred_interrupt():
            _remove(tmp)


def write_text(path: str | os.PathLike, text: str,
               place: Place = os.replace) -> Path:
    """Write `text` to `path` atomically (`place` as in `atomic_file`)."""
    with atomic_file(path, place) as tmp:
        tmp.write_text(text)
    return Path(path)


def identity(st: os.stat_result) -> tuple[int, ...]:
    """What tells one file or folder from another at a name: device and inode, and (as a
    freed inode can be given to the next file made) its size and change time."""
    return st.st_dev, st.st_ino, st.st_size, st.st_ctime_ns


@dataclass
class Reservation:
    """A name taken for a new file by creating it empty and exclusively (`reserve`): it
    stays ours while the name holds the very file we made (`identity`), so another
    program's file is never filled, replaced or removed in its place."""

    path: Path
    ident: tuple[int, ...]

    def ours(self) -> bool:
        try:
            return identity(os.lstat(self.path)) == self.ident
        except FileNotFoundError:
            return False

    def place(self, tmp: Path, path: Path) -> None:
        """`atomic_file`'s last step for a reserved name: the finished `tmp` replaces the
        placeholder, and only while the placeholder is still the one we created."""
        if path != self.path or not self.ours():
            raise ValueError(f"{path} was replaced by another program while bcl was writing "
                             f"it; leaving it as it is")
        os.replace(tmp, path)
        self.ident = identity(os.lstat(path))

    def release(self) -> None:
        """Remove what this reservation put at the name (the placeholder or the file that
        filled it), nothing else."""
        with deferred_interrupt():
            if self.ours():
                self.path.unlink()


def reserve(path: str | os.PathLike) -> Reservation | None:
    """Take `path` for a new file by creating it empty with O_CREAT | O_EXCL (no link is
    followed: a name that exists in any form, a dangling symbolic link included, is not
    free), or None when the name is taken. Atomic, so two processes never get one name."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
    except FileExistsError:
        return None
    try:
        st = os.fstat(fd)
    finally:
        os.close(fd)
    return Reservation(Path(path), identity(st))


@contextmanager
def atomic_directory(path: Path, replaceable: Callable[[Path], None] | None = None
                     ) -> Iterator[Path]:
    """Yield a temporary folder beside `path`; on success it takes the name `path`, on any
    error or interrupt it is removed and `path` is untouched. An existing `path` is replaced
    only if `replaceable` is given and accepts it (it raises to refuse); it is checked again
    at the moment of replacing, and the old folder is removed only after the new one holds
    the name."""
    sweep_stale(path, folders=True)
    tmp = _leftover(path, "partial")
    try:
        yield tmp
        with deferred_interrupt():
            if os.path.lexists(path):
                if replaceable is None:
                    raise ValueError(f"output {path} appeared while writing; not replacing it")
                replaceable(path)
                old = _leftover(path, "old")
                os.replace(path, old)
                os.replace(tmp, path)
                _remove(old)
            else:
                os.replace(tmp, path)
            placed.add(path)
    finally:
        with deferred_interrupt():
            _remove(tmp)

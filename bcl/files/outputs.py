"""Outputs of one command that name one file: the second write would replace the first,
which bcl had already reported as written, so such outputs are refused before any work."""
from __future__ import annotations

import os
from collections.abc import Mapping


def same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    """Whether two paths name one file: equal once symbolic links are resolved (a link to
    a file not yet written included), or, where both exist, one inode (a hard link)."""
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def check_distinct(outputs: Mapping[str, str | os.PathLike | None]) -> None:
    """Refuse two of `outputs` ({option: path}; None where not given) that name one file,
    with a ValueError naming both options."""
    given = [(option, path) for option, path in outputs.items() if path]
    for i, (first, a) in enumerate(given):
        for second, b in given[i + 1:]:
            if same_file(a, b):
                raise ValueError(f"{first} {a} and {second} {b} name the same file, so one "
                                 f"would replace the other; give each output its own name")

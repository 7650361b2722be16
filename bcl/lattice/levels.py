"""The geometry of a BCC pyramid's levels: each level halves every axis (rounding down) and
doubles the spacing. Shared by the file format (which stores the levels) and the conversion
(which makes them)."""
from __future__ import annotations

from collections.abc import Sequence


def level_shape(shape: Sequence[int], level: int) -> tuple[int, ...]:
    """The shape of pyramid level `level`: every axis halved, rounded down, `level` times."""
    out = tuple(int(n) for n in shape)
    for _ in range(level):
        out = tuple(n // 2 for n in out)
    return out


def max_levels(shape: Sequence[int]) -> int:
    """How many levels (the full resolution included) a volume of `shape` allows: halving
    (rounding down) goes on while every axis keeps at least 1 sample."""
    return int(min(shape)).bit_length()


def level_spacing(spacing: Sequence[float], level: int) -> tuple[float, ...]:
    """The spacing of pyramid level `level`: each level doubles it."""
    return tuple(float(h) * 2 ** level for h in spacing)


def check_levels(levels: object, shape: tuple[int, ...] | None = None) -> int:
    """`levels` if it is a whole number >= 1 (and, given `shape`, one it allows)."""
    if isinstance(levels, bool) or not isinstance(levels, int) or levels < 1:
        raise ValueError(f"levels must be a whole number >= 1 (1: no pyramid), got {levels!r}")
    if shape is not None and levels > max_levels(shape):
        raise ValueError(f"a {' x '.join(map(str, shape[::-1]))} volume allows at most "
                         f"{max_levels(shape)} levels (each halves every axis); ask for fewer")
    return levels

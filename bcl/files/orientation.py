"""Scanner orientation applied exactly: a scan whose index axes run along the world axes (in
any order, either sign) is reordered into bcl's convention, data [z, y, x] with positive
spacing along world x, y, z; an oblique scan is refused, since bcl does not resample.

A scan's geometry, as the formats give it: `direction`, a 3x3 matrix whose column c is the
unit world direction of index axis c (c = 0 the fastest, the file's "x"), `spacing` the step
along each index axis and `origin` the world position of the first sample, so that sample
`data[k, j, i]` sits at `origin + direction @ (spacing * (i, j, k))`.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

TOLERANCE = 1e-4     # off-axis component of a unit direction still taken as axis-aligned
SPACES = ("LPS", "RAS", "unknown")


class Oriented(NamedTuple):
    """Data [z, y, x] along the world axes, with positive spacing (x, y, z) and the origin
    at its first sample."""

    data: Any
    spacing: tuple[float, float, float]
    origin: tuple[float, float, float]


def split_steps(steps: Any, what: str) -> tuple[np.ndarray, tuple[float, float, float]]:
    """(unit directions, spacing) of a 3x3 matrix whose columns are the world steps of the
    index axes (NRRD's space directions transposed, NIfTI's affine[:3, :3])."""
    m = np.asarray(steps, dtype=np.float64)
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise ValueError(f"{what}: the axis directions must be a finite 3x3 matrix, got "
                         f"{_show(m)}")
    spacing = np.linalg.norm(m, axis=0)
    if np.any(spacing == 0):
        raise ValueError(f"{what}: an axis direction is zero ({_show(m)}); the file is damaged")
    return m / spacing, tuple(float(h) for h in spacing)  # type: ignore[return-value]


def axis_map(direction: Any, what: str) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(world axis, sign) of each index axis of an axis-aligned direction matrix, or a
    ValueError naming the matrix when it is oblique (or not a rotation of the axes)."""
    d = np.asarray(direction, dtype=np.float64)
    norms = np.linalg.norm(d, axis=0) if d.shape == (3, 3) else np.zeros(1)
    if not np.all(np.isfinite(d)) or np.any(norms == 0):
        raise ValueError(f"{what}: direction matrix {_show(d)} is not three finite non-zero "
                         f"axis directions; the file is damaged")
    d = d / norms
    world = tuple(int(np.argmax(np.abs(d[:, c]))) for c in range(3))
    off = np.abs(d).copy()
    off[world, range(3)] = 0
    if off.max() > TOLERANCE or len(set(world)) != 3:
        raise ValueError(f"{what}: direction matrix {_show(d)} (columns: the index axes' world "
                         f"directions) is oblique; bcl does not resample oblique volumes: "
                         f"resample it onto an axis-aligned grid first")
    return world, tuple(int(np.sign(d[w, c])) for c, w in enumerate(world))


def orient(data: Any, spacing: Sequence[float], origin: Sequence[float], direction: Any,
           what: str) -> Oriented:
    """Reorder `data` [k, j, i] (module docstring) so that its axes run along +x, +y, +z:
    flips and a transpose, views where numpy allows (a memmap stays a memmap view). The
    small off-axis components `axis_map` tolerates are dropped."""
    world, sign = axis_map(direction, what)
    shape = data.shape[::-1]                     # sizes of index axes 0, 1, 2
    start = np.asarray(origin, dtype=np.float64).copy()
    flips = []
    for c in range(3):
        if sign[c] < 0:
            start[world[c]] -= spacing[c] * (shape[c] - 1)   # the last sample comes first
            flips.append(2 - c)                  # index axis c is array axis 2 - c
    if flips:
        data = np.flip(data, axis=tuple(flips))
    index = {w: c for c, w in enumerate(world)}  # index axis along each world axis
    order = tuple(2 - index[w] for w in (2, 1, 0))
    if order != (0, 1, 2):
        data = np.transpose(data, order)
    new_spacing = tuple(float(spacing[index[w]]) for w in range(3))
    return Oriented(data, new_spacing, tuple(float(v) for v in start))  # type: ignore[arg-type]


def as_rows(direction: Any) -> list[list[float]]:
    """The direction matrix as nested lists, rows (the BCC file's `direction`)."""
    return [[float(v) for v in row] for row in np.asarray(direction, dtype=np.float64)]


def _show(m: np.ndarray) -> str:
    return "[" + ", ".join("[" + ", ".join(f"{v:.6g}" for v in row) + "]"
                           for row in np.atleast_2d(m)) + "]"

"""The pyramid level a frame needs: the coarsest whose voxel still covers at most a pixel
where the volume comes nearest the eye (as Neuroglancer picks a scale from the screen-space
size of a voxel); docs/rendering.md, "Levels"."""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..lattice.levels import level_spacing
from .camera import Camera


def voxel_pixels(camera: Camera, height: int, bounds, spacing: float) -> float:
    """Pixels that a length `spacing` across the view covers at the point of the box
    `bounds` nearest the eye (inf with the eye inside the box)."""
    eye = np.asarray(camera.eye, dtype=np.float64)
    lo, hi = (np.array(b, dtype=np.float64) for b in zip(*bounds))
    distance = float(np.linalg.norm(eye - np.clip(eye, lo, hi)))
    if distance == 0.0:
        return math.inf
    return spacing * height / (2.0 * distance * math.tan(math.radians(camera.fov) / 2))


def level_for(camera: Camera, size: Sequence[int], bounds, spacing: Sequence[float],
              levels: int) -> int:
    """The coarsest of `levels` levels (level k: 2^k times `spacing`, the finest level's)
    whose smallest voxel covers at most one pixel of an image of `size` (width, height)
    where the box comes nearest the eye; 0 where even the finest covers more."""
    pixels = voxel_pixels(camera, int(size[1]), bounds, min(spacing))
    level = 0
    while level + 1 < levels and pixels * 2 ** (level + 1) <= 1.0:
        level += 1
    return level


@dataclass(frozen=True)
class Pyramid:
    """What picking a level of a volume file needs, from its metadata alone: level 0's box
    (`bounds`, as Volume.bounds) and spacing, and how many levels the file has."""

    bounds: tuple[tuple[float, float], ...]
    spacing: tuple[float, ...]
    levels: int

    @classmethod
    def of_file(cls, f) -> Pyramid:
        """The pyramid of an opened file (bcl.files.lattice_file.metadata.open_file)."""
        spacing = level_spacing(f.attrs["spacing"], 0)
        bounds = tuple((float(o), float(o) + h * (n - 1))
                       for o, h, n in zip(f.attrs["origin"], spacing, f.shape[::-1]))
        return cls(bounds, spacing, len(f.levels))

    def level_for(self, camera: Camera, size: Sequence[int]) -> int:
        """The level a frame of `camera` at `size` draws (level_for)."""
        return level_for(camera, size, self.bounds, self.spacing, self.levels)

    def pixels(self, camera: Camera, size: Sequence[int]) -> float:
        """Pixels level 0's smallest voxel covers where the box comes nearest the eye."""
        return voxel_pixels(camera, int(size[1]), self.bounds, min(self.spacing))

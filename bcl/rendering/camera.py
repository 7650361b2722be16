"""The pinhole camera and its pixel convention (tests and users rely on it).

forward f = normalize(target - eye), right r = normalize(f x up), true up u = r x f; pixel
(row, col) of a W x H image, row 0 at the top, looks along normalize(f + x r + y u) with
x = (2 (col + 0.5) / W - 1) tan(fov/2) W/H and y = (1 - 2 (row + 0.5) / H) tan(fov/2),
fov the vertical field of view in degrees.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..lattice.volume import F32_MAX


def _vec3(v, name: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite (x, y, z) triple, got {v!r}")
    if name != "up" and np.max(np.abs(a)) > F32_MAX / 4:   # the renderer packs it in float32
        shown = ", ".join(f"{x:g}" for x in a)
        raise ValueError(f"{name} ({shown}) lies beyond float32 range (each coordinate within "
                         f"+-{F32_MAX / 4:.3g}); move it nearer the volume")
    return a


@dataclass(frozen=True)
class Camera:
    eye: Sequence[float]
    target: Sequence[float]
    up: Sequence[float] = (0.0, 0.0, 1.0)
    fov: float = 30.0

    def __post_init__(self) -> None:
        eye, target, up = (_vec3(getattr(self, n), n) for n in ("eye", "target", "up"))
        if not 0.0 < float(self.fov) < 180.0:
            raise ValueError(
                f"fov is the vertical field of view in degrees, in (0, 180); got {self.fov}"
            )
        f = target - eye
        if np.linalg.norm(f) == 0:
            raise ValueError("eye and target coincide; the camera has no view direction")
        if np.linalg.norm(np.cross(f, up)) <= 1e-9 * np.linalg.norm(f) * max(
            np.linalg.norm(up), 1e-300
        ):
            raise ValueError(
                f"up {tuple(float(x) for x in up)} is zero or parallel to the view direction "
                f"{tuple(float(x) for x in f)}; "
                f"pick another up vector"
            )

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(forward, right, true up), orthonormal."""
        eye, target, up = (
            np.asarray(v, dtype=np.float64) for v in (self.eye, self.target, self.up)
        )
        f = target - eye
        f /= np.linalg.norm(f)
        r = np.cross(f, up)
        r /= np.linalg.norm(r)
        return f, r, np.cross(r, f)

    @classmethod
    def orbit(
        cls,
        center: Sequence[float],
        azimuth: float = 30.0,
        elevation: float = 20.0,
        distance: float = 4.0,
        fov: float = 30.0,
    ) -> Camera:
        """A camera on a sphere around `center`, z up: azimuth in degrees from +x towards +y,
        elevation in degrees above the x-y plane (within (-90, 90))."""
        if not -90.0 < elevation < 90.0:
            raise ValueError(f"elevation must be within (-90, 90) degrees, got {elevation}")
        if not distance > 0:
            raise ValueError(f"distance must be positive, got {distance}")
        az, el = np.radians(azimuth), np.radians(elevation)
        c = _vec3(center, "center")
        eye = c + distance * np.array(
            [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]
        )
        return cls(tuple(eye), tuple(c), (0.0, 0.0, 1.0), fov)

    @classmethod
    def framing(
        cls,
        bounds,
        azimuth: float = 30.0,
        elevation: float = 20.0,
        fov: float = 30.0,
        margin: float = 1.1,
    ) -> Camera:
        """An orbit camera at the box's centre, far enough that the whole box is in view."""
        if not 0.0 < float(fov) < 180.0:
            raise ValueError(
                f"fov is the vertical field of view in degrees, in (0, 180); got {fov}"
            )
        b = np.asarray(bounds, dtype=np.float64)
        center = b.mean(axis=1)
        radius = 0.5 * np.linalg.norm(b[:, 1] - b[:, 0])
        distance = margin * radius / np.sin(np.radians(fov) / 2)
        return cls.orbit(tuple(center), azimuth, elevation, distance, fov)

"""The viewer's camera: an orbit around a target, moved by pixel drags, the wheel and pans.

The math lives here, not in the page's JavaScript, so that a known drag gives a known camera
in every client (browser, Jupyter) and is tested without a browser. Angles are degrees.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..rendering.camera import Camera

DEGREES_PER_PIXEL = 0.5   # drag right by 1 px: azimuth - 0.5; drag down by 1 px: elevation + 0.5
MAX_ELEVATION = 89.0      # Camera.orbit needs (-90, 90); the pole would make up parallel to view
ZOOM_PER_WHEEL_UNIT = 0.001  # wheel deltaY of 100 (one notch): distance x exp(0.1)
ZOOM_LIMITS = (0.05, 20.0)   # distance stays within these multiples of the framing distance


@dataclass(frozen=True)
class Orbit:
    """Where the camera is: on a sphere of radius `distance` around `target`, z up."""

    target: tuple[float, float, float]
    azimuth: float
    elevation: float
    distance: float
    fov: float = 30.0
    home: float = 1.0   # the framing distance, which the zoom limits are relative to

    @classmethod
    def framing(cls, bounds, azimuth: float = 30.0, elevation: float = 20.0,
                fov: float = 30.0) -> Orbit:
        """The orbit of `Camera.framing(bounds, ...)`: the whole box in view."""
        cam = Camera.framing(bounds, azimuth, elevation, fov)
        distance = float(np.linalg.norm(np.subtract(cam.eye, cam.target)))
        target = tuple(float(v) for v in cam.target)
        return cls(target, azimuth, elevation, distance, fov, distance)  # type: ignore[arg-type]

    @classmethod
    def facing(cls, camera: Camera, up, home: float) -> Orbit:
        """The orbit closest to `camera` (a named view, `Camera.named`) whose image up is
        `up`: the same target, distance and direction, except that a view along z (superior,
        inferior) stays MAX_ELEVATION degrees off the pole, tilted so that `up` shows up."""
        offset = np.subtract(camera.eye, camera.target)
        distance = float(np.linalg.norm(offset))
        t = offset / distance
        el = math.degrees(math.asin(max(-1.0, min(1.0, t[2]))))
        if abs(el) > MAX_ELEVATION:   # z-up's image up near the pole is -sign(z) x the eye's side
            t = -np.sign(t[2]) * np.asarray(up, dtype=np.float64)
            el = math.copysign(MAX_ELEVATION, el)
        az = math.degrees(math.atan2(t[1], t[0]))
        target = tuple(float(v) for v in camera.target)
        return cls(target, az, el, distance, camera.fov, home)  # type: ignore[arg-type]

    def camera(self) -> Camera:
        return Camera.orbit(self.target, self.azimuth, self.elevation, self.distance, self.fov)

    def drag(self, dx: float, dy: float) -> Orbit:
        """Turn by a drag of (dx, dy) pixels (right, down): the object follows the pointer."""
        el = self.elevation + DEGREES_PER_PIXEL * dy
        az = (self.azimuth - DEGREES_PER_PIXEL * dx + 180.0) % 360.0 - 180.0
        return replace(self, azimuth=az, elevation=min(max(el, -MAX_ELEVATION), MAX_ELEVATION))

    def zoom(self, wheel: float) -> Orbit:
        """Move in (wheel < 0) or out (wheel > 0), as a browser's wheel deltaY."""
        lo, hi = (self.home * z for z in ZOOM_LIMITS)
        d = self.distance * math.exp(ZOOM_PER_WHEEL_UNIT * wheel)
        return replace(self, distance=min(max(d, lo), hi))

    def pan(self, dx: float, dy: float, height: int) -> Orbit:
        """Slide the target so that a point at the target's depth follows the pointer, for a
        drag of (dx, dy) pixels in an image `height` pixels high."""
        _, right, up = self.camera().basis()
        per_pixel = 2.0 * self.distance * math.tan(math.radians(self.fov) / 2) / height
        t = np.asarray(self.target) + per_pixel * (-dx * right + dy * up)
        return replace(self, target=tuple(float(v) for v in t))  # type: ignore[arg-type]

    def to_json(self) -> dict:
        return {"target": list(self.target), "azimuth": self.azimuth,
                "elevation": self.elevation, "distance": self.distance, "fov": self.fov}

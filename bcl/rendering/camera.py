"""The pinhole camera and its pixel convention (tests and users rely on it).

forward f = normalize(target - eye), right r = normalize(f x up), true up u = r x f; pixel
(row, col) of a W x H image, row 0 at the top, looks along normalize(f + x r + y u) with
x = (2 (col + 0.5) / W - 1) tan(fov/2) W/H and y = (1 - 2 (row + 0.5) / H) tan(fov/2),
fov the vertical field of view in degrees.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..lattice.volume import F32_MAX

FILL = 0.85   # the share of the frame a framed box's projection reaches
MIN_ZOOM, MAX_ZOOM = 1e-3, 1e4   # zooms that keep the field of view inside (0, 180) degrees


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

    def lens(self, fov: float | None = None, zoom: float = 1.0) -> Camera:
        """The same eye and target through another lens: `fov` replaces the field of view,
        then `zoom` narrows it (tan(fov/2) / zoom), so the image of the scene scales by the
        ratio of the tangents (a zoom, not a move of the eye)."""
        if not (np.isfinite(zoom) and MIN_ZOOM <= zoom <= MAX_ZOOM):
            # beyond these the field of view rounds to 180 or to 0 degrees
            raise ValueError(f"zoom must be a factor in [{MIN_ZOOM:g}, {MAX_ZOOM:g}] (2: twice "
                             f"as large), got {zoom:g}")
        half = np.radians(self.fov if fov is None else fov) / 2
        if not 0.0 < half < np.pi / 2:
            raise ValueError(
                f"fov is the vertical field of view in degrees, in (0, 180); got {fov}"
            )
        narrowed = 2 * np.degrees(np.arctan(np.tan(half) / zoom))
        return replace(self, fov=float(narrowed))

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
        if not distance > 0:
            raise ValueError(f"distance must be positive, got {distance}")
        c = _vec3(center, "center")
        eye = c + distance * orbit_direction(azimuth, elevation)
        return cls(tuple(eye), tuple(c), (0.0, 0.0, 1.0), fov)

    @classmethod
    def fit(
        cls,
        bounds,
        towards: Sequence[float],
        up: Sequence[float] = (0.0, 0.0, 1.0),
        fov: float = 30.0,
        fill: float = FILL,
        aspect: float = 1.0,
        distance: float | None = None,
    ) -> Camera:
        """A camera looking at the box's centre from direction `towards` (centre to eye), at
        the distance where the box's 8 projected corners reach `fill` of the frame's half
        width or half height, whichever they reach first (`aspect` = width / height), or at
        `distance` when given. Exact for the perspective of the pixel convention: a corner's
        offset over its depth, max |q.r| / ((q.f + D) tan(fov/2) aspect) and the same with
        q.u, falls with the eye's distance D, so D solves it for the widest corner."""
        if not 0.0 < float(fov) < 180.0:
            raise ValueError(
                f"fov is the vertical field of view in degrees, in (0, 180); got {fov}"
            )
        if not 0.0 < fill <= 1.0 or not aspect > 0:
            raise ValueError(f"fill must be in (0, 1] and aspect positive, got {fill}, {aspect}")
        b = np.asarray(bounds, dtype=np.float64)
        center = b.mean(axis=1)
        back = _vec3(towards, "towards")
        back = back / np.linalg.norm(back)
        probe = cls(tuple(center + back), tuple(center), tuple(up), fov)   # checks up
        f, r, u = probe.basis()
        if distance is None:
            corners = np.array(np.meshgrid(*b, indexing="ij")).reshape(3, -1).T - center
            t = np.tan(np.radians(fov) / 2)
            need = np.maximum(np.abs(corners @ r) / (fill * t * aspect),
                              np.abs(corners @ u) / (fill * t)) - corners @ f
            distance = float(need.max())
        if not distance > 0:
            raise ValueError(f"distance must be positive, got {distance}")
        return cls(tuple(center + distance * back), tuple(center), tuple(up), fov)

    @classmethod
    def framing(
        cls,
        bounds,
        azimuth: float = 30.0,
        elevation: float = 20.0,
        fov: float = 30.0,
        fill: float = FILL,
        aspect: float = 1.0,
    ) -> Camera:
        """An orbit camera at the box's centre (`orbit`'s angles), at the distance where the
        box's projected bounds fill `fill` of the frame (`fit`)."""
        return cls.fit(bounds, orbit_direction(azimuth, elevation), fov=fov, fill=fill,
                       aspect=aspect)

    @classmethod
    def named(
        cls,
        volume,
        view: str,
        zoom: float = 1.0,
        fov: float = 30.0,
        aspect: float = 1.0,
    ) -> Camera:
        """The camera of `bcl render --view VIEW --zoom ZOOM` on `volume`: from the patient's
        side `view` (anterior, left, superior, ...: bcl.rendering.views, from the volume's
        recorded LPS/RAS space), framed at `FILL`, then magnified `zoom` times."""
        from .views import view_direction

        towards, up = view_direction(view, volume.space)
        return cls.fit(volume.bounds, towards, up, fov=fov, aspect=aspect).lens(zoom=zoom)


def orbit_direction(azimuth: float, elevation: float) -> np.ndarray:
    """The unit vector from an orbit's centre to its eye: azimuth in degrees from +x towards
    +y, elevation in degrees above the x-y plane (within (-90, 90): z stays up)."""
    if not -90.0 < elevation < 90.0:
        raise ValueError(f"elevation must be within (-90, 90) degrees, got {elevation}")
    az, el = np.radians(azimuth), np.radians(elevation)
    return np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])

"""Surface shading parameters of the ray caster."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Shading:
    """Blinn-Phong with a head light."""

    ambient: float = 0.15
    diffuse: float = 0.75
    specular: float = 0.35
    shininess: float = 40.0
    color: tuple[float, float, float] = (0.92, 0.78, 0.55)

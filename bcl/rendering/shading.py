"""Surface shading parameters of the ray caster."""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Shading:
    """Blinn-Phong with a head light."""

    ambient: float = 0.15
    diffuse: float = 0.75
    specular: float = 0.35
    shininess: float = 40.0
    color: tuple[float, float, float] = (0.92, 0.78, 0.55)

    def __post_init__(self) -> None:
        for name in ("ambient", "diffuse", "specular", "shininess"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v >= 0):
                raise ValueError(f"Shading {name} must be a finite number >= 0, got {v!r}")
        try:
            ok = len(self.color) == 3 and all(math.isfinite(float(c)) for c in self.color)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"Shading color must be three finite numbers (r, g, b), got "
                             f"{self.color!r}")

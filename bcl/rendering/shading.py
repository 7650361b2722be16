"""Surface shading parameters of the ray caster."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..lattice.volume import F32_MAX  # the kernels read these numbers as float32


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
                    math.isfinite(v) and 0 <= v <= F32_MAX):
                raise ValueError(f"Shading {name} must be a finite number from 0 to "
                                 f"{F32_MAX:.4g} (float32), got {v!r}")
        try:
            ok = len(self.color) == 3 and all(math.isfinite(float(c)) and
                                              abs(float(c)) <= F32_MAX for c in self.color)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"Shading color must be three finite float32 numbers (r, g, b), "
                             f"got {self.color!r}")

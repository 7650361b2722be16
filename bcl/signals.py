"""Analytic test signals, evaluated in float64 with numpy."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def marschner_lobb(x, y, z, fm: float = 6.0, alpha: float = 0.25) -> np.ndarray:
    """The Marschner-Lobb signal on [-1, 1]^3 (Marschner & Lobb 1994); iso-value 0.5."""
    x, y, z = (np.asarray(v, dtype=np.float64) for v in (x, y, z))
    r = np.sqrt(x * x + y * y)
    rho_r = np.cos(2.0 * np.pi * fm * np.cos(np.pi * r / 2.0))
    return (1.0 - np.sin(np.pi * z / 2.0) + alpha * (1.0 + rho_r)) / (2.0 * (1.0 + alpha))


@dataclass(frozen=True)
class MarschnerLobb:
    """The Marschner-Lobb signal as a callable that remembers its parameters (so a kernel can
    evaluate it analytically later)."""

    fm: float = 6.0
    alpha: float = 0.25

    def __call__(self, x, y, z) -> np.ndarray:
        return marschner_lobb(x, y, z, self.fm, self.alpha)

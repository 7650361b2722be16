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


def marschner_lobb_gradient(x, y, z, fm: float = 6.0, alpha: float = 0.25) -> np.ndarray:
    """(N, 3) analytic gradient (d/dx, d/dy, d/dz) of `marschner_lobb`: the truth against
    which reconstructed gradients (shading normals) are measured."""
    x, y, z = (np.asarray(v, dtype=np.float64) for v in (x, y, z))
    r = np.sqrt(x * x + y * y)
    k = 1.0 / (2.0 * (1.0 + alpha))
    # d rho / d r = 2 pi fm sin(2 pi fm cos(pi r / 2)) sin(pi r / 2) pi / 2, times (x, y) / r;
    # sin(pi r / 2) / r tends to pi / 2 at r = 0.
    safe = np.where(r > 1e-12, r, 1.0)
    sinc = np.where(r > 1e-12, np.sin(np.pi * r / 2.0) / safe, np.pi / 2.0)
    radial = alpha * np.pi**2 * fm * np.sin(2.0 * np.pi * fm * np.cos(np.pi * r / 2.0)) * sinc
    dz = -(np.pi / 2.0) * np.cos(np.pi * z / 2.0)
    return k * np.stack([radial * x, radial * y, dz], axis=-1)


@dataclass(frozen=True)
class MarschnerLobb:
    """The Marschner-Lobb signal as a callable that remembers its parameters (so a kernel can
    evaluate it analytically later)."""

    fm: float = 6.0
    alpha: float = 0.25

    def __call__(self, x, y, z) -> np.ndarray:
        return marschner_lobb(x, y, z, self.fm, self.alpha)

    def gradient(self, x, y, z) -> np.ndarray:
        return marschner_lobb_gradient(x, y, z, self.fm, self.alpha)

"""Frames as raw 8-bit straight-alpha RGBA bytes: what canvas ImageData holds, so the page
draws them without an image codec on either side (a PNG encoder cost more per frame than
rendering a small volume; this conversion is the only per-frame work left)."""
from __future__ import annotations

import numpy as np


def rgba8(rgba: np.ndarray) -> bytes:
    """An (H, W, 4) premultiplied float RGBA frame as H*W*4 bytes, row by row from the top:
    straight colour (divided by alpha where alpha is positive, else 0; without it a
    translucent dvr pixel would be darkened twice on the page) and alpha, each clamped to
    [0, 1] and rounded to the nearest of 256 levels (halves up)."""
    if rgba.ndim != 3 or rgba.shape[2] != 4:
        raise ValueError(f"expected an (H, W, 4) image, got shape {rgba.shape}")
    rgba = np.asarray(rgba, np.float32)
    alpha = rgba[..., 3:]
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(alpha > 0, np.float32(255.0) / alpha, np.float32(0.0))
    levels = rgba * scale
    levels[..., 3:] = alpha * np.float32(255.0)
    levels += np.float32(0.5)
    np.clip(levels, 0.0, 255.0, out=levels)
    return levels.astype(np.uint8).tobytes()

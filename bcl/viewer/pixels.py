"""Frames as the bytes sent to a client, in one of two encodings (measured by
tools/bench_viewer_encode.py, docs/viewer.md): raw 8-bit straight-alpha RGBA, what canvas
ImageData holds, so that the page draws it without an image codec on either side (for
loopback clients, where 1 MiB a 512^2 frame costs nothing to carry); and JPEG through
simplejpeg (libjpeg-turbo: the fastest maintained encoder measured, 30-60x fewer bytes) for
clients across a network, composited over black since JPEG has no alpha."""
from __future__ import annotations

import importlib.util
from collections.abc import Callable

import numpy as np

JPEG_QUALITY = 85


def _check(rgba: np.ndarray) -> np.ndarray:
    if rgba.ndim != 3 or rgba.shape[2] != 4:
        raise ValueError(f"expected an (H, W, 4) image, got shape {rgba.shape}")
    return np.asarray(rgba, np.float32)


def rgba8(rgba: np.ndarray) -> bytes:
    """An (H, W, 4) premultiplied float RGBA frame as H*W*4 bytes, row by row from the top:
    straight colour (divided by alpha where alpha is positive, else 0; without it a
    translucent dvr pixel would be darkened twice on the page) and alpha, each clamped to
    [0, 1] and rounded to the nearest of 256 levels (halves up)."""
    rgba = _check(rgba)
    alpha = rgba[..., 3:]
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(alpha > 0, np.float32(255.0) / alpha, np.float32(0.0))
    levels = rgba * scale
    levels[..., 3:] = alpha * np.float32(255.0)
    levels += np.float32(0.5)
    np.clip(levels, 0.0, 255.0, out=levels)
    return levels.astype(np.uint8).tobytes()


def jpeg(rgba: np.ndarray, quality: int = JPEG_QUALITY) -> bytes:
    """An (H, W, 4) premultiplied float RGBA frame as a JPEG of its colour over black (the
    premultiplied colour itself), each channel clamped to [0, 1] and rounded to 8 bits
    first; 4:2:0 chroma, libjpeg-turbo's usual for photographs."""
    import simplejpeg  # the viewer extra's: only a client across a network needs it

    levels = _check(rgba)[..., :3] * np.float32(255.0) + np.float32(0.5)
    np.clip(levels, 0.0, 255.0, out=levels)
    return simplejpeg.encode_jpeg(np.ascontiguousarray(levels.astype(np.uint8)), quality,
                                  colorspace="RGB", colorsubsampling="420")


ENCODINGS: dict[str, Callable[[np.ndarray], bytes]] = {"rgba8": rgba8, "jpeg": jpeg}


def jpeg_available() -> bool:
    """Whether simplejpeg (the viewer extra's) is installed."""
    return importlib.util.find_spec("simplejpeg") is not None


def check_encoding(name: str) -> str:
    """`name` if it is a frame encoding this installation can send, else ValueError naming
    the valid ones (or the package jpeg needs)."""
    if name not in ENCODINGS:
        raise ValueError(f"frames must be one of {', '.join(ENCODINGS)} (raw RGBA8 for a "
                         f"client on this machine, JPEG across a network), got {name!r}")
    if name == "jpeg" and not jpeg_available():
        raise ValueError("frames=jpeg needs simplejpeg: pip install 'bcl[viewer]' (or "
                         "simplejpeg), or use frames=rgba8")
    return name

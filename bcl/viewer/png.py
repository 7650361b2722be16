"""A PNG encoder for frames in memory (numpy + zlib): frames go to the browser as bytes,
never through the disk, and OpenImageIO's Python binding writes files only."""
from __future__ import annotations

import struct
import zlib

import numpy as np


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def to_uint8(rgba: np.ndarray) -> np.ndarray:
    """Float pixels in [0, 1] (clamped) to 8 bits, rounded to nearest."""
    return np.rint(np.clip(rgba, 0.0, 1.0) * 255.0).astype(np.uint8)


def straight(rgba: np.ndarray) -> np.ndarray:
    """The renderer's premultiplied RGBA with straight colour, as PNG (and a browser decoding
    it) expects: colour divided by alpha where alpha is positive, as OpenImageIO writes PNGs.
    Without it a translucent dvr pixel would be darkened twice on the page."""
    alpha = rgba[..., 3:]
    rgb = np.divide(rgba[..., :3], alpha, out=np.zeros_like(rgba[..., :3]), where=alpha > 0)
    return np.concatenate([rgb, alpha], axis=-1)


def encode_png(rgba: np.ndarray, level: int = 6) -> bytes:
    """An (H, W, 4) premultiplied float RGBA frame as PNG bytes (8-bit straight colour, no
    filtering; zlib `level`)."""
    if rgba.ndim != 3 or rgba.shape[2] != 4:
        raise ValueError(f"expected an (H, W, 4) image, got shape {rgba.shape}")
    px = to_uint8(straight(rgba))
    h, w, _ = px.shape
    rows = np.concatenate([np.zeros((h, 1), np.uint8), px.reshape(h, w * 4)], axis=1)
    return b"".join([
        b"\x89PNG\r\n\x1a\n",
        _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)),
        _chunk(b"IDAT", zlib.compress(rows.tobytes(), level)),
        _chunk(b"IEND", b""),
    ])

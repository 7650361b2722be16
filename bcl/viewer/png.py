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


def encode_png(rgba: np.ndarray, level: int = 6) -> bytes:
    """An (H, W, 4) float RGBA image as PNG bytes (8-bit, no filtering; zlib `level`)."""
    px = to_uint8(rgba)
    if px.ndim != 3 or px.shape[2] != 4:
        raise ValueError(f"expected an (H, W, 4) image, got shape {rgba.shape}")
    h, w, _ = px.shape
    rows = np.concatenate([np.zeros((h, 1), np.uint8), px.reshape(h, w * 4)], axis=1)
    return b"".join([
        b"\x89PNG\r\n\x1a\n",
        _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)),
        _chunk(b"IDAT", zlib.compress(rows.tobytes(), level)),
        _chunk(b"IEND", b""),
    ])

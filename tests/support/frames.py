"""The viewer's frame pixels (raw 8-bit straight-alpha RGBA) as arrays, and the reference
they must equal, computed here independently of bcl.viewer.pixels."""
import numpy as np


def rgba8_pixels(data: bytes, header: dict) -> np.ndarray:
    """A frame's bytes as (height, width, 4) uint8, checking the length the header implies."""
    w, h = header["width"], header["height"]
    assert header["encoding"] == "rgba8" and len(data) == w * h * 4, (len(data), w, h)
    return np.frombuffer(bytes(data), np.uint8).reshape(h, w, 4)


def straight_rgba8(premultiplied: np.ndarray) -> np.ndarray:
    """bcl.render's premultiplied float frame as straight-alpha 8-bit (what ImageData holds)."""
    out = np.zeros(premultiplied.shape, np.uint8)
    for y, x in np.ndindex(premultiplied.shape[:2]):
        r, g, b, a = (float(c) for c in premultiplied[y, x])
        colour = [c / a if a > 0 else 0.0 for c in (r, g, b)]
        out[y, x] = [int(np.floor(min(max(c, 0.0), 1.0) * 255 + 0.5)) for c in (*colour, a)]
    return out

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


def jpeg_pixels(data: bytes, header: dict) -> np.ndarray:
    """A JPEG frame's bytes decoded by Pillow (not the encoder's package) as (h, w, 3)."""
    import io

    from PIL import Image

    assert header["encoding"] == "jpeg", header["encoding"]
    image = Image.open(io.BytesIO(bytes(data)))
    assert image.format == "JPEG" and image.size == (header["width"], header["height"])
    return np.asarray(image.convert("RGB"))


def over_black8(premultiplied: np.ndarray) -> np.ndarray:
    """bcl.render's premultiplied float frame as 8-bit colour over black (what a JPEG holds)."""
    return np.floor(np.clip(premultiplied[..., :3].astype(np.float64), 0, 1) * 255 + 0.5)


def psnr8(got: np.ndarray, want: np.ndarray) -> float:
    """PSNR in dB of two 8-bit images (inf where equal)."""
    mse = np.mean((got.astype(np.float64) - want.astype(np.float64)) ** 2)
    return float("inf") if mse == 0 else float(10 * np.log10(255.0**2 / mse))

"""Write rendered frames and depth maps through OpenImageIO, atomically."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .atomic import atomic_file

FLOAT_FORMATS = {".exr", ".tif", ".tiff", ".hdr", ".pfm"}


def _output_for(path: Path):
    import OpenImageIO as oiio

    out = oiio.ImageOutput.create(str(path))
    if out is None:
        oiio.geterror()  # clear it: the message below says what is wrong
        raise ValueError(
            f"OpenImageIO cannot write {path.suffix or 'files without an extension'!r} "
            f"({path}); use .png, .exr, .tif or .jpg"
        )
    return out


def check_writable(path: str | os.PathLike) -> Path:
    """Fail before any work if `path` has no OpenImageIO writer or its folder is missing."""
    path = Path(path)
    if not path.parent.is_dir():
        raise ValueError(f"cannot write {path}: folder {path.parent} does not exist")
    _output_for(path).close()
    return path


def write_image(path: str | os.PathLike, pixels: np.ndarray) -> Path:
    """Write an (H, W) or (H, W, C) float image: 8-bit for formats like PNG (values clamped to
    [0, 1]), 32-bit float for EXR/TIFF. Written to a temporary name, then renamed, so an
    existing file is replaced whole or not at all."""
    import OpenImageIO as oiio

    path = check_writable(path)
    px = np.ascontiguousarray(pixels, dtype=np.float32)
    if px.ndim == 2:
        px = px[..., None]
    height, width, channels = px.shape
    is_float = path.suffix.lower() in FLOAT_FORMATS
    spec = oiio.ImageSpec(width, height, channels, "float" if is_float else "uint8")
    if channels == 4:
        spec.alpha_channel = 3
    with atomic_file(path) as tmp:
        out = _output_for(tmp)
        if not out.open(str(tmp), spec):
            raise ValueError(f"cannot write {path}: {out.geterror() or 'open failed'}")
        data = px if is_float else np.clip(px, 0.0, 1.0)
        ok = out.write_image(data)
        out.close()
        if not ok:
            raise ValueError(f"cannot write {path}: {out.geterror() or 'write failed'}")
    return path


def read_image(path: str | os.PathLike) -> np.ndarray:
    """(H, W, C) float32 pixels of an image file (for tests and tools)."""
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise ValueError(f"cannot read {path}: {oiio.geterror()}")
    try:
        return np.asarray(inp.read_image(oiio.FLOAT), dtype=np.float32)
    finally:
        inp.close()


def labelled_sheet(frames: list[tuple[str, np.ndarray]], label_height: int = 28) -> np.ndarray:
    """Frames side by side on a dark background, each with its name above it (like the
    paper's Figure 3)."""
    import OpenImageIO as oiio

    height, width = frames[0][1].shape[:2]
    sheet = np.zeros((height + label_height, width * len(frames), 4), dtype=np.float32)
    sheet[..., :3] = 0.08
    sheet[..., 3] = 1.0
    for i, (_, img) in enumerate(frames):
        alpha = img[..., 3:4]
        sheet[label_height:, i * width : (i + 1) * width, :3] = img[..., :3] + (1 - alpha) * 0.08
    buf = oiio.ImageBuf(oiio.ImageSpec(sheet.shape[1], sheet.shape[0], 4, "float"))
    buf.set_pixels(oiio.ROI(), sheet)
    for i, (name, _) in enumerate(frames):
        oiio.ImageBufAlgo.render_text(
            buf, i * width + 8, label_height - 8, name, max(12, label_height - 10), "", (1, 1, 1, 1)
        )
    return np.asarray(buf.get_pixels(oiio.FLOAT), dtype=np.float32).reshape(sheet.shape)

"""Write rendered frames and depth maps through OpenImageIO, atomically."""
from __future__ import annotations

import math
import os
import subprocess
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .atomic import Place, atomic_file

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


# Codecs whose library ends the process on a write error (libjpeg's default error_exit, as
# used by OpenImageIO's JPEG writer): they run in a forked child, so a full disk costs the
# child, not bcl, and is reported as an error.
ISOLATED_FORMATS = {".jpg", ".jpeg"}


def write_image(frame: np.ndarray, path: str | os.PathLike,
                background: Sequence[float] | None = None, *, place: Place = os.replace) -> Path:
    """Write a frame (H, W), (H, W, 3) or (H, W, 4) float image to `path`: 8-bit for formats
    like PNG (values clamped to [0, 1]), 32-bit float for EXR/TIFF.

    Four channels are premultiplied RGBA, as `bcl.render` and `Renderer.frame` make them. In
    the file, alpha is **straight** in PNG (OpenImageIO divides the colour by alpha, as PNG
    defines) and **premultiplied** (associated) in EXR and TIFF, as those formats record it.
    `background` (an RGB triple in [0, 1]) composites the frame over that colour
    (`rgb + (1 - alpha) * background`) and drops alpha: an opaque RGB file.

    Atomic (a temporary name, checked, then renamed), so an existing file is replaced whole
    or not at all. The result is checked (the writer's own status, then a full read-back of
    the written file) before it takes the name; any failure, a full disk included, is a
    ValueError and leaves nothing behind. `place` gives the finished file its name
    (`atomic_file`; the snapshot writer fills a name it reserved)."""
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"write_image(frame, path): path must be a file name, got "
                        f"{type(path).__name__}")
    px = np.ascontiguousarray(frame, dtype=np.float32)
    if px.ndim == 2:
        px = px[..., None]
    if px.ndim != 3 or px.shape[2] not in (1, 3, 4) or 0 in px.shape:
        raise ValueError(f"a frame is (H, W), (H, W, 3) or (H, W, 4) pixels, got shape "
                         f"{np.shape(frame)}")
    if background is not None:
        px = over_background(px, background)
    path = check_writable(path)
    is_float = path.suffix.lower() in FLOAT_FORMATS
    with atomic_file(path, place) as tmp:
        if path.suffix.lower() in ISOLATED_FORMATS:
            _encode_in_child(tmp, px, is_float, path)
        else:
            _encode(tmp, px, is_float, path)
        _check_written(tmp, px.shape, path)
    return path


def over_background(px: np.ndarray, background: Sequence[float]) -> np.ndarray:
    """Premultiplied RGBA pixels composited over an RGB colour: opaque RGB."""
    colour = np.asarray(background, dtype=np.float64)
    if colour.shape != (3,) or not np.all((colour >= 0) & (colour <= 1)):
        raise ValueError(f"background must be an RGB triple in [0, 1], got {background!r}")
    if px.shape[2] != 4:
        raise ValueError(f"background composites an RGBA frame; this one has {px.shape[2]} "
                         f"channels")
    alpha = px[..., 3:4]
    return np.ascontiguousarray(px[..., :3] + (1 - alpha) * colour.astype(np.float32))


def _encode(tmp: Path, px: np.ndarray, is_float: bool, path: Path) -> None:
    """Write the pixels to `tmp` through OpenImageIO; ValueError on any reported failure."""
    import OpenImageIO as oiio

    height, width, channels = px.shape
    spec = oiio.ImageSpec(width, height, channels, "float" if is_float else "uint8")
    if channels == 4:
        spec.alpha_channel = 3
    out = _output_for(tmp)
    if not out.open(str(tmp), spec):
        raise ValueError(f"cannot write {path}: {out.geterror() or 'open failed'}")
    ok = out.write_image(px if is_float else np.clip(px, 0.0, 1.0))
    closed = out.close()
    if not (ok and closed):
        raise ValueError(f"cannot write {path}: {out.geterror() or 'write failed'} "
                         f"(is the disk full?)")


def _encode_in_child(tmp: Path, px: np.ndarray, is_float: bool, path: Path) -> None:
    """`_encode` in a fresh Python process (this module run as a script), the pixels through
    its stdin: a codec that ends its process on a write error ends only that one. A fresh
    process, not a fork: forking a process with driver threads can deadlock."""
    height, width, channels = px.shape
    cmd = [sys.executable, "-m", "bcl.files.images", str(tmp), str(path), "float" if is_float
           else "uint8", str(height), str(width), str(channels)]
    done = subprocess.run(cmd, input=px.tobytes(), capture_output=True)
    if done.returncode != 0:
        said = " ".join(done.stderr.decode(errors="replace").split())[-400:]
        reason = said or f"the writer ended with status {done.returncode}"
        raise ValueError(reason if reason.startswith("cannot write") else
                         f"cannot write {path}: {reason}")


@contextmanager
def _quiet_stderr() -> Iterator[None]:
    """Send what native libraries print on file descriptor 2 to nowhere, for a moment."""
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


def _check_written(tmp: Path, shape: tuple[int, ...], path: Path) -> None:
    """Read the written file back whole: a truncated or damaged file fails here, before it
    takes the name."""
    try:
        with _quiet_stderr():   # libpng prints its own complaint; ours is the one line
            back = read_image(tmp)
    except ValueError as exc:
        said = " ".join(str(exc).replace(f"cannot read {tmp}: ", "").split())
        raise ValueError(f"cannot write {path}: the written file does not read back "
                         f"({said[:160]}); is the disk full?") from None
    if back.shape[:2] != shape[:2]:   # (height, width); a format may drop alpha (JPEG)
        raise ValueError(f"cannot write {path}: the written file reads back as "
                         f"{back.shape[1]} x {back.shape[0]}, not {shape[1]} x {shape[0]}; "
                         f"is the disk full?")


def read_image(path: str | os.PathLike) -> np.ndarray:
    """(H, W, C) float32 pixels of an image file (for tests and tools)."""
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise ValueError(f"cannot read {path}: {oiio.geterror()}")
    try:
        pixels = inp.read_image(oiio.FLOAT)
        if pixels is None:
            raise ValueError(f"cannot read {path}: {inp.geterror() or 'damaged or truncated'}")
        return np.asarray(pixels, dtype=np.float32)
    finally:
        inp.close()


def labelled_sheet(frames: list[tuple[str, np.ndarray]], label_height: int = 28,
                   columns: int | None = None) -> np.ndarray:
    """Frames in a grid of `columns` (default: one row) on a dark background, each with its
    name above it (like the paper's Figure 3); every tile keeps its frame's full size."""
    import OpenImageIO as oiio

    height, width = frames[0][1].shape[:2]
    columns = len(frames) if columns is None else max(1, min(columns, len(frames)))
    rows = -(-len(frames) // columns)
    cell = height + label_height
    sheet = np.zeros((rows * cell, width * columns, 4), dtype=np.float32)
    sheet[..., :3] = 0.08
    sheet[..., 3] = 1.0
    corners = [((i // columns) * cell, (i % columns) * width) for i in range(len(frames))]
    for (top, left), (_, img) in zip(corners, frames):
        alpha = img[..., 3:4]
        sheet[top + label_height : top + cell, left : left + width, :3] = (
            img[..., :3] + (1 - alpha) * 0.08)
    buf = oiio.ImageBuf(oiio.ImageSpec(sheet.shape[1], sheet.shape[0], 4, "float"))
    buf.set_pixels(oiio.ROI(), sheet)
    for (top, left), (name, _) in zip(corners, frames):
        # a glyph is about 0.55 of the font size wide: shrink long names to fit their frame
        size = int(min(label_height - 10, (width - 12) / (0.55 * max(len(name), 1))))
        oiio.ImageBufAlgo.render_text(buf, left + 6, top + label_height - 8, name, max(8, size),
                                      "", (1, 1, 1, 1))
    return np.asarray(buf.get_pixels(oiio.FLOAT), dtype=np.float32).reshape(sheet.shape)


def square_columns(count: int) -> int:
    """Columns of an about-square grid of `count` tiles (10 -> 4 x 3, 11 -> 4 x 3)."""
    return max(1, math.ceil(math.sqrt(count)))


if __name__ == "__main__":   # the child of _encode_in_child: TMP PATH KIND H W C, pixels on stdin
    _tmp, _path, _kind, *_shape = sys.argv[1:]
    _px = np.frombuffer(sys.stdin.buffer.read(), dtype=np.float32).reshape([int(v) for v in _shape])
    try:
        _encode(Path(_tmp), _px, _kind == "float", Path(_path))
    except ValueError as _exc:
        sys.exit(str(_exc))

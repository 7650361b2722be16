"""The viewer's frame encodings measured on this machine: per encoder, the time from the
renderer's float RGBA frame to the bytes sent, and their size, for real frames (the stent,
or --scan FILE, in iso and dvr, at 512^2 and at a 170^2 preview). The raw 8-bit RGBA the
page draws through ImageData (loopback), against JPEG and PNG through maintained encoders
(simplejpeg, imagecodecs, Pillow, OpenImageIO; OpenImageIO's Python API writes only to
files, so it writes to a tmpfs file and reads it back): what chooses the encoding for
remote clients. Each encoder takes the same 8-bit frame, after the one conversion every
encoding shares (`pixels.rgba8`, timed apart); and the viewer's own JPEG path
(`pixels.jpeg`, from the float frame, conversion included). Writes JSON and a table
(docs/results/bench_viewer_encode.json).

    PYTHONPATH=. .venv/bin/python tools/bench_viewer_encode.py [--scan FILE]
"""
from __future__ import annotations

import argparse
import io
import os
import sys
import tempfile
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchlib import RESULTS, environment, interleaved_rates, write_results  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
STENT = ROOT / "data" / "stent.bcc.zarr"
QUALITY = 85   # JPEG quality (simplejpeg's and Pillow's default class of setting)
REPEATS = 15


def encoders() -> dict[str, Callable[[np.ndarray], bytes]]:
    """name -> encode((H, W, 4) uint8 straight RGBA) -> bytes, for those installed. JPEG
    takes the colour composited over black (it has no alpha)."""
    out: dict[str, Callable[[np.ndarray], bytes]] = {"rgba8 (raw)": lambda a: a.tobytes()}

    def over_black(a: np.ndarray) -> np.ndarray:
        return (a[..., :3].astype(np.uint16) * a[..., 3:] // 255).astype(np.uint8)
    try:
        import simplejpeg
        out["simplejpeg jpeg"] = lambda a: simplejpeg.encode_jpeg(
            over_black(a), QUALITY, colorspace="RGB", colorsubsampling="420")
    except ImportError:
        pass
    try:
        import imagecodecs
        out["imagecodecs jpeg"] = lambda a: imagecodecs.jpeg8_encode(over_black(a), QUALITY)
        out["imagecodecs png (level 1)"] = lambda a: imagecodecs.png_encode(a, level=1)
        out["imagecodecs webp (lossy, alpha)"] = lambda a: imagecodecs.webp_encode(a, QUALITY)
    except ImportError:
        pass
    try:
        from PIL import Image

        def pillow(a: np.ndarray, fmt: str, **kw) -> bytes:
            buf = io.BytesIO()
            Image.fromarray(a).save(buf, fmt, **kw)
            return buf.getvalue()
        out["pillow jpeg"] = lambda a: pillow(over_black(a), "JPEG", quality=QUALITY)
        out["pillow png (level 1)"] = lambda a: pillow(a, "PNG", compress_level=1)
    except ImportError:
        pass
    import OpenImageIO as oiio

    folder = "/dev/shm" if os.path.isdir("/dev/shm") else None

    def oiio_write(a: np.ndarray, suffix: str) -> bytes:
        with tempfile.NamedTemporaryFile(suffix=suffix, dir=folder) as f:
            out = oiio.ImageOutput.create(f.name)
            spec = oiio.ImageSpec(a.shape[1], a.shape[0], a.shape[2], "uint8")
            if suffix == ".jpg":
                spec.attribute("Compression", f"jpeg:{QUALITY}")
            out.open(f.name, spec)
            out.write_image(a)
            out.close()
            return Path(f.name).read_bytes()
    out["openimageio jpeg (tmpfs file)"] = lambda a: oiio_write(over_black(a), ".jpg")
    out["openimageio png (tmpfs file)"] = lambda a: oiio_write(a, ".png")
    return out


def frames(path: Path) -> dict[str, np.ndarray]:
    """Real frames of the volume: iso and dvr, full 512^2 and a 170^2 preview."""
    import bcl
    from bcl.viewer.core import Viewer

    viewer = Viewer(bcl.load(path), label=path.name)
    state = viewer.default_state()
    out = {}
    for mode in ("iso", "dvr"):
        for side in (512, 170):
            out[f"{mode} {side}^2"] = viewer.frame(replace(state, mode=mode), (side, side))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scan", help="a BCC file (default: the shipped stent)")
    ap.add_argument("--out", default=str(RESULTS / "bench_viewer_encode.json"))
    args = ap.parse_args()
    from bcl.viewer.pixels import jpeg, rgba8

    path = Path(args.scan or STENT)
    load = [os.getloadavg()]
    rows = []
    codecs = encoders()
    for name, rgba in frames(path).items():
        h, w = rgba.shape[:2]
        raw = np.frombuffer(rgba8(rgba), np.uint8).reshape(h, w, 4)
        runs = {"to 8 bits (rgba8)": lambda rgba=rgba: rgba8(rgba),
                "viewer's jpeg (pixels.jpeg, from float)": lambda rgba=rgba: jpeg(rgba),
                **{k: (lambda e=e, raw=raw: e(raw)) for k, e in codecs.items()}}
        rates = interleaved_rates(runs, REPEATS)
        for codec, (per_s, _) in rates.items():
            size = len(runs[codec]())
            rows.append({"frame": name, "encoder": codec, "ms": 1e3 / per_s, "bytes": size})
    load.append(os.getloadavg())
    import bcl

    result = {"volume": path.name, "quality": QUALITY, "repeats": REPEATS, "rows": rows,
              "load_average": load, "environment": environment(bcl.default_device())}
    table = ["| frame | encoder | ms (median) | KiB |", "|---|---|---|---|",
             *(f"| {r['frame']} | {r['encoder']} | {r['ms']:.2f} | {r['bytes'] / 1024:.0f} |"
               for r in rows)]
    markdown = (f"{path.name}; the encoders take the 8-bit frame (its conversion timed as "
                f"'to 8 bits'); JPEG quality {QUALITY}; load average {load[0][0]:.1f} -> "
                f"{load[1][0]:.1f} on {os.cpu_count()} cores\n\n" + "\n".join(table) + "\n")
    write_results(args.out, result, markdown)
    print(markdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())

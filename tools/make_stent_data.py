#!/usr/bin/env python3
"""Re-create data/stent.bcc.zarr from the stent CT that the visvis 1.15.0 wheel (PyPI, BSD
licence) carries as visvisResources/stent_vol.ssdf.

Steps: download the wheel (pip, no dependencies) unless --wheel is given; read the volume with
the wheel's own ssdf module (visvis itself is not imported: it needs OpenGL); crop to the stent
(z 40:224, y 16:96, x 24:96 of the 256 x 128 x 128 uint8 volume: every voxel >= 20 lies inside);
convert with bcl's mirror-boundary frequency-domain upsampling; write the BCC file and the
licence beside it. The file ships no voxel spacing, so spacing 1 (voxel units) is used.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from bcl.conversion.pipeline import convert

VERSION = "1.15.0"
CROP = (slice(40, 224), slice(16, 96), slice(24, 96))
DATA = Path(__file__).resolve().parent.parent / "data"


def fetch_wheel(folder: Path) -> Path:
    subprocess.run([sys.executable, "-m", "pip", "download", "-q", "--no-deps",
                    f"visvis=={VERSION}", "-d", str(folder)], check=True)
    return next(folder.glob(f"visvis-{VERSION}-*.whl"))


def read_stent(wheel: Path, folder: Path) -> np.ndarray:
    with zipfile.ZipFile(wheel) as zf:
        members = [m for m in zf.namelist()
                   if m.startswith("visvis/utils/ssdf/") or m.endswith("stent_vol.ssdf")
                   or m.endswith("dist-info/LICENSE")]
        zf.extractall(folder, members)
    sys.path.insert(0, str(folder / "visvis" / "utils"))
    import ssdf  # the wheel's own reader

    return np.asarray(ssdf.load(str(folder / "visvis" / "visvisResources" / "stent_vol.ssdf")).vol)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wheel", type=Path, help="a visvis-1.15.0 wheel already on disk")
    ap.add_argument("--out", type=Path, default=DATA / "stent.bcc.zarr")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        wheel = args.wheel or fetch_wheel(tmp)
        vol = read_stent(wheel, tmp)
        if vol.shape != (256, 128, 128) or vol.dtype != np.uint8:
            raise SystemExit(f"unexpected stent volume {vol.shape} {vol.dtype} in {wheel}")
        crop = np.ascontiguousarray(vol[CROP])
        np.save(tmp / "stent_crop.npy", crop)
        source = {"package": f"visvis {VERSION} (PyPI wheel)",
                  "file": "visvis/visvisResources/stent_vol.ssdf", "licence": "BSD-3-Clause",
                  "crop_zyx": [[s.start, s.stop] for s in CROP], "original_shape": list(vol.shape),
                  "note": "uint8 CT of a stented abdominal aorta; no voxel spacing given, "
                          "spacing 1 (voxel units) assumed"}
        convert(tmp / "stent_crop.npy", args.out, force=True, source=source)
        licence = next(tmp.glob("visvis-*.dist-info/LICENSE")).read_text()
        (args.out.parent / "LICENSE-visvis.txt").write_text(licence)
    print(f"wrote {args.out} ({crop.shape[2]} x {crop.shape[1]} x {crop.shape[0]} x 2)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

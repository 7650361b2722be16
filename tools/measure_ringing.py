"""Overshoot and accuracy of each interpolation of the CC-to-BCC upsampling along a thick-slice
axis (docs/conversion.md, "Thick slices"), written to docs/results/ringing.json.

Overshoot: a CT-like phantom in HU on 0.5 x 0.5 x 5 mm (air, a soft-tissue body, bone rods
that start and end between slices), how far b leaves a's range, in % of that range. Accuracy:
cos(omega z) along the 5 mm axis at fractions of its Nyquist frequency, RMS error of b against
the analytic cosine at b's positions (inner cells: the faces' cells follow the mirror).
`--scan FILE` adds a real scan's a and b ranges (any input `bcl convert` reads).

    python tools/measure_ringing.py [--scan lung1_image.nrrd] [--out docs/results/ringing.json]
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import bcl
from bcl.files.readers import read_scan

KINDS = ("fourier", "cubic", "linear")
THICK = (0.5, 0.5, 5.0)
NYQUIST_FRACTIONS = (0.1, 0.25, 0.5, 0.75)


def ct_phantom(nz: int = 16, n: int = 64) -> np.ndarray:
    """Air, a soft-tissue cylinder along z, two bone rods spanning 5 and 7 slices."""
    z, y, x = np.mgrid[:nz, :n, :n].astype(np.float64)
    r = np.hypot(x - n / 2, y - n / 2)
    out = np.where(r < 0.4 * n, 40.0, -1000.0)
    rod = np.hypot(x - 0.4 * n, y - 0.5 * n) < 0.08 * n
    out[rod & (z >= 4) & (z < 9)] = 1500.0
    rod = np.hypot(x - 0.6 * n, y - 0.5 * n) < 0.08 * n
    out[rod & (z >= 3) & (z < 10)] = 1200.0
    return out.astype(np.float32)


def ranges(a: np.ndarray, b: np.ndarray) -> dict:
    lo, hi = float(a.min()), float(a.max())
    blo, bhi = float(b.min()), float(b.max())
    over = max(lo - blo, bhi - hi, 0.0)
    return {"a": [lo, hi], "b": [blo, bhi], "overshoot_percent": 100 * over / (hi - lo)}


def cosine_rms(kind: str, fraction: float, nz: int = 48) -> float:
    omega = fraction * np.pi
    z = np.arange(nz, dtype=np.float64)
    samples = np.cos(omega * z + 0.4)[:, None, None] * np.ones((nz, 2, 2))
    vol = bcl.upsample_cc_to_bcc(samples, spacing=THICK, interpolation=kind)
    err = vol.b[4:-4, 0, 0] - np.cos(omega * (z[4:-4] + 0.5) + 0.4)
    return float(np.sqrt(np.mean(err**2)))


def measure(scan: str | None) -> dict:
    phantom = ct_phantom()
    rows = {}
    for kind in KINDS:
        vol = bcl.upsample_cc_to_bcc(phantom, spacing=THICK, interpolation=kind)
        rows[kind] = {"phantom": ranges(vol.a, vol.b),
                      "cosine_rms": {str(f): cosine_rms(kind, f) for f in NYQUIST_FRACTIONS}}
        if scan:
            s = read_scan(scan)
            vol = bcl.upsample_cc_to_bcc(np.asarray(s.data, np.float32), spacing=s.spacing,
                                         interpolation=kind)
            rows[kind]["scan"] = ranges(vol.a, vol.b)
    return {"spacing_xyz": THICK, "scan": Path(scan).name if scan else None,
            "nyquist_fractions": NYQUIST_FRACTIONS, "methods": rows}


def table(data: dict) -> str:
    head = ["method", "phantom b range (a: {:.0f}..{:.0f})".format(
        *data["methods"]["fourier"]["phantom"]["a"]), "overshoot %"]
    head += [f"cos RMS at {f} Nyquist" for f in data["nyquist_fractions"]]
    if data["scan"]:
        head += [f"{data['scan']} b range", "overshoot %"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for kind, row in data["methods"].items():
        cells = [kind, "{:.0f}..{:.0f}".format(*row["phantom"]["b"]),
                 f"{row['phantom']['overshoot_percent']:.1f}"]
        cells += [f"{row['cosine_rms'][str(f)]:.2g}" for f in data["nyquist_fractions"]]
        if "scan" in row:
            cells += ["{:.0f}..{:.0f}".format(*row["scan"]["b"]),
                      f"{row['scan']['overshoot_percent']:.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scan", help="a real thick-slice scan to add")
    parser.add_argument("--out", default="docs/results/ringing.json")
    args = parser.parse_args()
    data = measure(args.scan)
    Path(args.out).write_text(json.dumps(data, indent=1) + "\n")
    print(table(data))


if __name__ == "__main__":
    main()

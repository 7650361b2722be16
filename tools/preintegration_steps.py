#!/usr/bin/env python3
"""How much step pre-integration saves: the RMS difference of dvr frames of the analytic
Marschner-Lobb signal at steps s, s/2, s/4, s/8 (s = half the spacing of 64^3 x 2), point
sampled and pre-integrated, against the converged frame (point samples at s/32), for a
smooth transfer function and a narrow opaque band. Writes JSON (default
docs/results/preintegration.json) and a markdown table beside it.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

import bcl
from benchlib import RESULTS, environment, write_results

TFS = {
    "smooth (viridis, opacity 0 / 0.05 / 0.3 at 0.3 / 0.5 / 0.7)":
        ("viridis", [(0.3, 0.0), (0.5, 0.05), (0.7, 0.3)], None),
    "narrow band (opacity 0.6 at 0.47, 0 outside 0.45-0.49)":
        ("viridis", [(0.40, 0), (0.45, 0.0), (0.47, 0.6), (0.49, 0), (0.6, 0)], (0.0, 1.0)),
}
DIVISORS = (1, 2, 4, 8)


def markdown(result: dict) -> str:
    lines = [f"Device: {result['device']}; ML {result['n']}^3 x 2, analytic signal, "
             f"{result['size'][0]}x{result['size'][1]}, s = {result['step']:.5f} (half the "
             f"spacing); RMS of the RGBA against point samples at s/32.", "",
             "| transfer function | step | point sampled | pre-integrated |",
             "|---|---|---|---|"]
    for row in result["rows"]:
        for k, point, pre in zip(DIVISORS, row["point"], row["preintegrated"]):
            lines.append(f"| {row['tf']} | s/{k} | {point:.4f} | {pre:.4f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=64)
    ap.add_argument("--size", default="256x192")
    ap.add_argument("--out", default=str(RESULTS / "preintegration.json"))
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.size.split("x"))
    device = bcl.default_device()
    ml = bcl.datasets.marschner_lobb(args.n)
    camera = bcl.Camera.orbit((0, 0, 0), azimuth=35, elevation=25, distance=6.0, fov=30)
    step = 0.5 * min(ml.spacing)
    renderer = bcl.Renderer(ml, "analytic", mode="dvr", device=device, early_termination=False)
    rows = []
    for label, (name, points, value_range) in TFS.items():
        tf = bcl.TransferFunction.from_colormap(name, points, value_range, reference_step=step)
        fine = renderer.frame(camera, size, step=step / 32, tf=tf)
        row = dict(tf=label, point=[], preintegrated=[])
        for k in DIVISORS:
            for key, pre in (("point", False), ("preintegrated", True)):
                img = renderer.frame(camera, size, step=step / k, tf=tf, preintegrated=pre)
                row[key].append(float(np.sqrt(((img - fine) ** 2).mean())))
            print(f"{label[:24]:<26} s/{k}  point {row['point'][-1]:.4f}  "
                  f"pre-integrated {row['preintegrated'][-1]:.4f}", flush=True)
        rows.append(row)
    result = dict(benchmark="preintegration_steps", **environment(device), n=args.n,
                  size=list(size), step=step, divisors=list(DIVISORS), rows=rows)
    print(markdown(result))
    write_results(args.out, result, markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())

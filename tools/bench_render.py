#!/usr/bin/env python3
"""Benchmark the ray caster: frames per second per filter, storage and dataset at the paper's
settings (512 x 512, equidistant steps of half a voxel, first hit, early termination,
Blinn-Phong, central differences, no hit refinement), the median over --frames frames after
a warm-up frame; the ratios between filters beside those of the paper's Table 2.
Writes JSON (default docs/results/bench_render.json) and a markdown table beside it.
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
from pathlib import Path

import numpy as np
import pyopencl as cl

import bcl
from bcl.atomic import write_text
from bcl.paper import PAPER_FILTERS, TABLE2_FPS as PAPER_FPS
from bcl.report import load_datasets
from bcl.timing import frames_per_second


def markdown(result: dict) -> str:
    lines = [f"Device: {result['device']} (driver {result['driver_version']}); "
             f"{result['size'][0]}x{result['size'][1]}, median of {result['frames']} frames after "
             f"a warm-up, wall time of bcl.render (kernel, read-back).", "",
             "| dataset | storage | " + " | ".join(PAPER_FILTERS) + " | ratios to box-nearest | paper's ratios (ML) |",
             "|---|---|" + "---|" * len(PAPER_FILTERS) + "---|---|"]
    paper = PAPER_FPS["ML"]
    paper_ratios = " / ".join(f"{paper[f] / paper['box-nearest']:.2f}" for f in PAPER_FILTERS)
    for row in result["rows"]:
        f = row["fps"]
        ratios = " / ".join(f"{f[n] / f['box-nearest']:.2f}" for n in PAPER_FILTERS)
        lines.append(f"| {row['dataset']} | {row['storage']} | "
                     + " | ".join(f"{f[n]:.2f}" for n in PAPER_FILTERS) + f" | {ratios} | {paper_ratios} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--datasets", default="ml", help="comma-separated: ml, stent, or PATH[:ISO] of BCC files (as bcl report)")
    ap.add_argument("--size", default="512x512")
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--storages", default="image,buffer")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent.parent / "docs/results/bench_render.json"))
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.size.split("x"))
    device = bcl.default_device()
    d = device.cl_device
    print(f"device: {device.name} (driver {d.driver_version})")
    rows = []
    for ds in load_datasets(args.datasets):
        camera = bcl.Camera.framing(ds.volume.bounds, ds.azimuth, ds.elevation)
        for storage in args.storages.split(","):
            row = dict(dataset=ds.label, shape=list(ds.volume.shape), iso=ds.iso, storage=storage, fps={})
            for name in PAPER_FILTERS:
                row["fps"][name] = frames_per_second(ds.volume, name, args.frames, iso=ds.iso, size=size,
                                                     camera=camera, refine=False, storage=storage,
                                                     device=device)
                print(f"{ds.label:<12}{storage:<8}{name:<16}{row['fps'][name]:8.2f} fps", flush=True)
            row["ratio_to_box_nearest"] = {n: row["fps"][n] / row["fps"]["box-nearest"] for n in PAPER_FILTERS}
            rows.append(row)
    result = dict(benchmark="bench_render", device=device.name, driver_version=d.driver_version,
                  device_version=d.version.strip(), host=platform.platform(),
                  pyopencl=cl.VERSION_TEXT, numpy=np.__version__, size=list(size),
                  frames=args.frames, settings="step = half the smallest spacing, no refinement, "
                  "early termination, central differences, Blinn-Phong head light",
                  paper_fps=PAPER_FPS, rows=rows)
    out = Path(args.out)
    write_text(out, json.dumps(result, indent=1))
    write_text(out.with_suffix(".md"), markdown(result))
    print(markdown(result))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

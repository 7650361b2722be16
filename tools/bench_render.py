#!/usr/bin/env python3
"""Benchmark the ray caster: frames per second per filter, storage and dataset at the paper's
settings (512 x 512, equidistant steps of half a voxel, first hit, early termination,
Blinn-Phong, central differences, no hit refinement), the median over --frames frames after
a warm-up frame; the ratios between filters beside those of the paper's Table 2.
Writes JSON (default docs/results/bench_render.json) and a markdown table beside it.
"""
from __future__ import annotations

import argparse
import sys

import bcl
from bcl.filters.registry import PAPER_FILTERS
from bcl.report.measure import load_datasets
from bcl.report.paper import TABLE2_FPS as PAPER_FPS
from bcl.report.timing import frames_per_second
from benchlib import RESULTS, environment, write_results


def markdown(result: dict) -> str:
    lines = [
        f"Device: {result['device']} (driver {result['driver_version']}); "
        f"{result['size'][0]}x{result['size'][1]}, median of {result['frames']} frames after "
        f"a warm-up, wall time of Renderer.frame (kernel, read-back; built and uploaded once).",
        "",
        "| dataset | storage | "
        + " | ".join(PAPER_FILTERS)
        + " | ratios to box-nearest | paper's ratios (ML) |",
        "|---|---|" + "---|" * len(PAPER_FILTERS) + "---|---|",
    ]
    paper = PAPER_FPS["ML"]
    paper_ratios = " / ".join(f"{paper[f] / paper['box-nearest']:.2f}" for f in PAPER_FILTERS)
    for row in result["rows"]:
        f = row["fps"]
        ratios = " / ".join(f"{f[n] / f['box-nearest']:.2f}" for n in PAPER_FILTERS)
        lines.append(
            f"| {row['dataset']} | {row['storage']} | "
            + " | ".join(f"{f[n]:.2f}" for n in PAPER_FILTERS)
            + f" | {ratios} | {paper_ratios} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--datasets",
        default="ml",
        help="comma-separated: ml, stent, or PATH[:ISO] of BCC files (as bcl report)",
    )
    ap.add_argument("--size", default="512x512")
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--storages", default="image,buffer")
    ap.add_argument("--out", default=str(RESULTS / "bench_render.json"))
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.size.split("x"))
    device = bcl.default_device()
    d = device.cl_device
    print(f"device: {device.name} (driver {d.driver_version})")
    rows = []
    for ds in load_datasets(args.datasets):
        camera = bcl.Camera.framing(ds.volume.bounds, ds.azimuth, ds.elevation)
        for storage in args.storages.split(","):
            row = dict(
                dataset=ds.label, shape=list(ds.volume.shape), iso=ds.iso, storage=storage, fps={}
            )
            for name in PAPER_FILTERS:
                renderer = bcl.Renderer(ds.volume, name, device=device, storage=storage)
                row["fps"][name] = frames_per_second(
                    renderer, args.frames, iso=ds.iso, size=size, camera=camera, refine=False
                )
                print(
                    f"{ds.label:<12}{storage:<8}{name:<16}{row['fps'][name]:8.2f} fps", flush=True
                )
            row["ratio_to_box_nearest"] = {
                n: row["fps"][n] / row["fps"]["box-nearest"] for n in PAPER_FILTERS
            }
            rows.append(row)
    result = dict(
        benchmark="bench_render",
        **environment(device),
        size=list(size),
        frames=args.frames,
        settings="step = half the smallest spacing, no refinement, "
        "early termination, central differences, Blinn-Phong head light",
        paper_fps=PAPER_FPS,
        rows=rows,
    )
    print(markdown(result))
    write_results(args.out, result, markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())

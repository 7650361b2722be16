#!/usr/bin/env python3
"""Benchmark the ray caster: frames per second per filter, storage and dataset at the paper's
settings (512 x 512, equidistant steps of half a voxel, first hit, early termination,
Blinn-Phong, central differences, no hit refinement); the ratios between filters beside
those of the paper's Table 2.

Two figures per cell, and what each times: frame fps, 1 / the wall time of
Renderer.frame (packing the camera, the kernel, reading the image and depth back: what a
viewer sees; the program is built and the volume uploaded once, in the Renderer), and kernel
fps, 1 / the bcl_render kernel's own time from OpenCL profiling events (a queue with
profiling enabled, used only here). The frames of all filters and storages of a dataset are
interleaved (each round renders one frame with each), medians over --frames rounds after a
warm-up frame. Writes JSON (default docs/results/bench_render.json) and a markdown table.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import pyopencl as cl

import bcl
from bcl.filters.registry import PAPER_FILTERS
from bcl.report.measure import load_datasets
from bcl.report.paper import TABLE2_FPS as PAPER_FPS
from benchlib import RESULTS, environment, write_results


def markdown(result: dict) -> str:
    lines = [
        f"Device: {result['device']} (driver {result['driver_version']}); "
        f"{result['size'][0]}x{result['size'][1]}, {result['frames']} interleaved rounds after "
        f"a warm-up, medians; load average {result['load_average_before']:.2f} before, "
        f"{result['load_average_after']:.2f} after. Each cell: frame fps (wall time of "
        f"Renderer.frame: kernel and read-back) / kernel fps (profiling events).",
        "",
        "| dataset | storage | "
        + " | ".join(PAPER_FILTERS)
        + " | ratios to box-nearest (frame) | paper's ratios (ML) |",
        "|---|---|" + "---|" * len(PAPER_FILTERS) + "---|---|",
    ]
    paper = PAPER_FPS["ML"]
    paper_ratios = " / ".join(f"{paper[f] / paper['box-nearest']:.2f}" for f in PAPER_FILTERS)
    for row in result["rows"]:
        f, k = row["fps"], row["kernel_fps"]
        ratios = " / ".join(f"{f[n] / f['box-nearest']:.2f}" for n in PAPER_FILTERS)
        lines.append(
            f"| {row['dataset']} | {row['storage']} | "
            + " | ".join(f"{f[n]:.2f} / {k[n]:.2f}" for n in PAPER_FILTERS)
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
    queue = cl.CommandQueue(device.context,
                            properties=cl.command_queue_properties.PROFILING_ENABLE)
    load_before = os.getloadavg()
    print(f"device: {device.name} (driver {d.driver_version}); load average {load_before[0]:.2f}")
    rows = []
    for ds in load_datasets(args.datasets):
        camera = bcl.Camera.framing(ds.volume.bounds, ds.azimuth, ds.elevation)
        frame = dict(iso=ds.iso, size=size, camera=camera, refine=False)
        renderers = {}
        for storage in args.storages.split(","):
            for name in PAPER_FILTERS:
                r = renderers[storage, name] = bcl.Renderer(ds.volume, name, device=device,
                                                            storage=storage)
                r.queue = queue
                r.frame(**frame)                       # warm-up
        wall = {key: [] for key in renderers}
        kern = {key: [] for key in renderers}
        for _ in range(args.frames):
            for key, r in renderers.items():
                t0 = time.perf_counter()
                r.frame(**frame)
                wall[key].append(time.perf_counter() - t0)
                ev = r.last_event
                kern[key].append((ev.profile.end - ev.profile.start) * 1e-9)
        for storage in args.storages.split(","):
            row = dict(dataset=ds.label, shape=list(ds.volume.shape), iso=ds.iso,
                       storage=storage, fps={}, kernel_fps={}, fps_spread={})
            for name in PAPER_FILTERS:
                w = wall[storage, name]
                row["fps"][name] = 1.0 / statistics.median(w)
                row["kernel_fps"][name] = 1.0 / statistics.median(kern[storage, name])
                row["fps_spread"][name] = [1.0 / max(w), 1.0 / min(w)]
                print(f"{ds.label:<12}{storage:<8}{name:<16}{row['fps'][name]:8.2f} fps frame"
                      f"{row['kernel_fps'][name]:8.2f} fps kernel", flush=True)
            row["ratio_to_box_nearest"] = {
                n: row["fps"][n] / row["fps"]["box-nearest"] for n in PAPER_FILTERS
            }
            rows.append(row)
    result = dict(
        benchmark="bench_render",
        **environment(device),
        size=list(size),
        frames=args.frames,
        load_average_before=load_before[0],
        load_average_after=os.getloadavg()[0],
        settings="step = half the smallest spacing, no refinement, "
        "early termination, central differences, Blinn-Phong head light",
        timing="fps: 1 / median wall time of Renderer.frame (kernel and read-back); "
        "kernel_fps: 1 / median kernel time from OpenCL profiling events",
        paper_fps=PAPER_FPS,
        rows=rows,
    )
    print(markdown(result))
    write_results(args.out, result, markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())

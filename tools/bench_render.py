#!/usr/bin/env python3
"""Benchmark the ray caster: frames per second of Renderer.frame at 512 x 512 (steps of half
the smallest spacing, no hit refinement, early termination, central differences, Blinn-Phong)
in two tables, both from one run per dataset with interleaved repeats (every configuration of
a dataset timed in turn, so a shared machine's noise falls on all alike; read ratios within
one run):
- the paper's: mode iso, the paper's filters, per storage, empty-space skipping off (the
  paper marches every step), with the ratios to box-nearest beside the paper's Table 2;
- the modes': iso, dvr and mip per filter and storage, skipping off and on, and the ratio.
Writes JSON (default docs/results/bench_render.json) and the markdown tables beside it.
"""
from __future__ import annotations

import argparse
import sys

import bcl
from bcl.filters.registry import PAPER_FILTERS
from bcl.report.measure import load_datasets
from bcl.report.paper import TABLE2_FPS as PAPER_FPS
from benchlib import RESULTS, environment, interleaved_rates, write_results

MODES = ("iso", "dvr", "mip")


def mode_settings(ds, mode: str) -> dict:
    """Each mode's settings for a dataset, from its iso-value: iso at it; dvr through bone,
    opacity 0 at 0.8 iso, 0.3 at 1.2 iso, 0.9 at 3 iso (stent: 8, 12, 30); mip through the
    data range as window."""
    if mode == "iso":
        return dict(iso=ds.iso)
    if mode == "dvr":
        points = [(0.8 * ds.iso, 0.0), (1.2 * ds.iso, 0.3), (3.0 * ds.iso, 0.9)]
        return dict(tf=bcl.TransferFunction.from_colormap("bone", points))
    lo, hi = ds.volume.value_range
    return dict(window=((lo + hi) / 2, hi - lo))


def frame_run(volume, name, mode, storage, skipping, device, camera, size, **settings):
    """A frame of a Renderer made now (built and uploaded once), as a call to time."""
    r = bcl.Renderer(volume, name, mode=mode, device=device, storage=storage, skipping=skipping)
    return lambda: r.frame(camera, size, refine=False, **settings)


def markdown(result: dict) -> str:
    lines = [
        f"Device: {result['device']} (driver {result['driver_version']}); "
        f"{result['size'][0]}x{result['size'][1]}, median of {result['frames']} frames after "
        f"a warm-up, wall time of Renderer.frame (kernel, read-back; built and uploaded once); "
        f"each dataset's configurations timed in one run, interleaved.",
        "",
        "Mode iso, skipping off (the paper's settings):",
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
    lines += ["", "Per mode, empty-space skipping off and on:", "",
              "| dataset | mode | filter | storage | fps, skipping off | fps, on | on / off |",
              "|---|---|---|---|---|---|---|"]
    for row in result["modes"]:
        lines.append(f"| {row['dataset']} | {row['mode']} | {row['filter']} | {row['storage']} "
                     f"| {row['fps_off']:.2f} | {row['fps_on']:.2f} | "
                     f"{row['fps_on'] / row['fps_off']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--datasets",
        default="ml,stent",
        help="comma-separated: ml, stent, or PATH[:ISO] of BCC files (as bcl report)",
    )
    ap.add_argument("--size", default="512x512")
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--storages", default="image,buffer")
    ap.add_argument("--filters", default="box-linear",
                    help="comma-separated filters of the modes' table (box-linear)")
    ap.add_argument("--modes", default=",".join(MODES))
    ap.add_argument("--out", default=str(RESULTS / "bench_render.json"))
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.size.split("x"))
    device = bcl.default_device()
    d = device.cl_device
    print(f"device: {device.name} (driver {d.driver_version})")
    storages, modes = args.storages.split(","), args.modes.split(",")
    rows, mode_rows = [], []
    for ds in load_datasets(args.datasets):
        camera = bcl.Camera.framing(ds.volume.bounds, ds.azimuth, ds.elevation)
        runs = {}
        for storage in storages:
            for name in PAPER_FILTERS:
                runs[("paper", name, storage)] = frame_run(
                    ds.volume, name, "iso", storage, False, device, camera, size, iso=ds.iso)
            for mode in modes:
                for name in args.filters.split(","):
                    for skipping in (False, True):
                        runs[(mode, name, storage, skipping)] = frame_run(
                            ds.volume, name, mode, storage, skipping, device, camera, size,
                            **mode_settings(ds, mode))
        fps = interleaved_rates(runs, args.frames)
        for storage in storages:
            row = dict(dataset=ds.label, shape=list(ds.volume.shape), iso=ds.iso,
                       storage=storage, fps={n: fps[("paper", n, storage)] for n in PAPER_FILTERS})
            row["ratio_to_box_nearest"] = {
                n: row["fps"][n] / row["fps"]["box-nearest"] for n in PAPER_FILTERS
            }
            rows.append(row)
            for mode in modes:
                for name in args.filters.split(","):
                    off, on = fps[(mode, name, storage, False)], fps[(mode, name, storage, True)]
                    mode_rows.append(dict(dataset=ds.label, mode=mode, filter=name,
                                          storage=storage, fps_off=off, fps_on=on))
                    print(f"{ds.label:<12}{mode:<5}{name:<16}{storage:<8}"
                          f"{off:8.2f}{on:8.2f} fps  x{on / off:.2f}", flush=True)
    result = dict(
        benchmark="bench_render",
        **environment(device),
        size=list(size),
        frames=args.frames,
        settings="step = half the smallest spacing, no refinement, early termination, central "
        "differences, Blinn-Phong head light; dvr: bone, opacity 0 / 0.3 / 0.9 at 0.8 / 1.2 / 3 "
        "iso, corrected to the step, termination at 0.99; mip: window = data range",
        paper_fps=PAPER_FPS,
        rows=rows,
        modes=mode_rows,
    )
    print(markdown(result))
    write_results(args.out, result, markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())

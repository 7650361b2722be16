#!/usr/bin/env python3
"""Benchmark the ray caster's two gradients, `gradient="analytic"` (the filter's exact
gradient: one evaluation, which also gives dvr its value) against `"central"` (central
differences: six more evaluations): frames per second at 512 x 512 of shaded dvr and of iso
(no hit refinement) per dataset and filter, each mode's two configurations timed in one
interleaved run (each one frame per round, medians over --frames rounds for dvr and
--iso-frames for iso, after a warm-up: read the ratios; iso's frames are the faster and
its ratio the closer to 1, so it gets more rounds), of whole frames and of the kernel
alone (profiling events); the angular error of both gradients
against Marschner-Lobb's analytic one at random interior points (mean, RMS, p95 in degrees,
as the report's accuracy columns); and with --first-launch, each program's first launch
from a fresh PoCL cache (build and PoCL's compile at the first enqueue), one child process
each: iso's exact-gradient program is the one Renderer builds when made, so its time is
the Renderer's plus its first frame's, central's its first frame's (its own build); dvr's
shaded programs are both built by their first frame.

Run outside pytest (the optimized build). Writes JSON (default
docs/results/bench_gradients.json) and the markdown tables beside it.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pyopencl as cl
from bench_render import frame_run

import bcl
from bcl.report.accuracy import angular_errors, central_gradient, interior_points
from bcl.report.measure import load_datasets
from benchlib import RESULTS, environment, interleaved_rates, write_results

KINDS = ("analytic", "central")
DVR_OPACITY, DVR_RAMP = 0.3, 0.1   # per step from the iso-value up; ramp, of the range

FIRST_LAUNCH = """
import json, sys, time
import bcl
vol = bcl.datasets.marschner_lobb(64)
filter, mode, kind = sys.argv[1:4]
shaded = dict(shading=bcl.Shading(), tf="gray ramp") if mode == "dvr" else dict(iso=0.5)
t0 = time.perf_counter()
r = bcl.Renderer(vol, filter, mode=mode)
t1 = time.perf_counter()
r.frame(size=(16, 16), gradient=kind, **shaded)
t2 = time.perf_counter()
print(json.dumps({"renderer_s": t1 - t0, "first_frame_s": t2 - t1}))
"""


def dvr_tf(ds) -> bcl.TransferFunction:
    """magma from just below the iso-value up, opacity DVR_OPACITY per step above it."""
    lo, hi = ds.volume.value_range
    span = (hi - lo) or 1.0
    points = [(ds.iso - DVR_RAMP * span, 0.0), (ds.iso, DVR_OPACITY), (hi, DVR_OPACITY)]
    return bcl.TransferFunction.from_colormap("magma", points)


def fps(ds, name: str, size: int, frames: dict, queue) -> dict:
    """Frames per second of iso and shaded dvr with each gradient, one interleaved run per
    mode of frames[mode] rounds: of whole frames (Renderer.frame) and of the kernel alone
    (its profiling events on `queue`), so that a difference in the ray caster's program
    shows apart from the host's part."""
    vol = ds.volume_for(name)
    camera = bcl.Camera.framing(ds.volume.bounds)
    tf = dvr_tf(ds)
    runs = {}
    for kind in KINDS:
        runs["iso", kind] = frame_run(vol, name, "iso", "buffer", None, bcl.default_device(),
                                      queue, camera, (size, size), iso=ds.iso, refine=False,
                                      gradient=kind)
        runs["dvr", kind] = frame_run(vol, name, "dvr", "buffer", None, bcl.default_device(),
                                      queue, camera, (size, size), tf=tf,
                                      shading=bcl.Shading(), gradient=kind)
    out = {}
    for mode in ("iso", "dvr"):
        rates = interleaved_rates({key: run for key, run in runs.items() if key[0] == mode},
                                  frames[mode])
        for kind in KINDS:
            out[f"{mode}_{kind}_fps"], out[f"{mode}_{kind}_kernel_fps"] = rates[mode, kind]
        out[f"{mode}_speedup"] = out[f"{mode}_analytic_fps"] / out[f"{mode}_central_fps"]
        out[f"{mode}_kernel_speedup"] = (out[f"{mode}_analytic_kernel_fps"]
                                         / out[f"{mode}_central_kernel_fps"])
    return out


def accuracy(ds, name: str, points: int) -> dict:
    """Angles of both gradients against the analytic signal's, at interior points."""
    vol = ds.volume_for(name)
    pts = interior_points(ds.volume, points, 0)
    truth = ds.volume.signal.gradient(*pts.T)
    exact = bcl.sample(vol, pts, name, derivatives=1)[:, 1:]
    central = central_gradient(vol, pts, name, 0.5 * min(vol.spacing))
    return {"analytic": angular_errors(exact, truth), "central": angular_errors(central, truth)}


def first_launch(name: str, mode: str, kind: str, options: str) -> float:
    """Seconds from nothing to the first frame of the program of (name, mode, kind), in a
    child with a fresh PoCL cache (see the module's docstring)."""
    with tempfile.TemporaryDirectory(prefix="pocl-fresh-") as cache:
        env = {**os.environ, "POCL_CACHE_DIR": cache}
        env.pop("BCL_BUILD_OPTIONS", None)
        if options:
            env["BCL_BUILD_OPTIONS"] = options
        done = subprocess.run([sys.executable, "-c", FIRST_LAUNCH, name, mode, kind], env=env,
                              capture_output=True, text=True, check=True, timeout=1800)
    t = json.loads(done.stdout.strip().splitlines()[-1])
    own_build = mode == "iso" and kind == "analytic"   # the program the Renderer builds
    return t["first_frame_s"] + (t["renderer_s"] if own_build else 0.0)


def markdown(result: dict) -> str:
    s = result["settings"]
    lines = [f"# Gradients: analytic (exact) against central differences, "
             f"{s['size']}^2, {result['environment'].get('device', '')}", "",
             f"load (uptime) before: {result['load_before']}; after: {result['load_after']}",
             "", f"Frames per second (whole frames; medians of {s['iso_frames']} interleaved "
             f"rounds for iso, {s['frames']} for dvr) and analytic / central: of frames, and "
             "of the kernel alone (profiling events)", "",
             "| dataset | filter | iso analytic fps | iso central fps | iso speedup | kernel | "
             "dvr shaded analytic fps | dvr shaded central fps | dvr speedup | kernel |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["fps"]:
        lines.append(f"| {r['dataset']} | {r['filter']} | {r['iso_analytic_fps']:.3g} | "
                     f"{r['iso_central_fps']:.3g} | {r['iso_speedup']:.2f}x | "
                     f"{r['iso_kernel_speedup']:.2f}x | {r['dvr_analytic_fps']:.3g} | "
                     f"{r['dvr_central_fps']:.3g} | {r['dvr_speedup']:.2f}x | "
                     f"{r['dvr_kernel_speedup']:.2f}x |")
    lines += ["", f"Angle to Marschner-Lobb's gradient, degrees ({s['points']:,} interior "
              "points; where the true gradient is at least 5% of its largest):", "",
              "| filter | analytic mean | RMS | p95 | central mean | RMS | p95 |",
              "|---|---|---|---|---|---|---|"]
    for name, e in result["accuracy"].items():
        a, c = e["analytic"], e["central"]
        lines.append(f"| {name} | {a['mean_deg']:.3f} | {a['rms_deg']:.3f} | "
                     f"{a['p95_deg']:.3f} | {c['mean_deg']:.3f} | {c['rms_deg']:.3f} | "
                     f"{c['p95_deg']:.3f} |")
    if result.get("first_launch"):
        lines += ["", "First launch from a fresh PoCL cache (seconds):", "",
                  "| filter | mode | build options | analytic | central |", "|---|---|---|---|---|"]
        for r in result["first_launch"]:
            lines.append(f"| {r['filter']} | {r['mode']} | {r['options'] or 'optimized'} | "
                         f"{r['analytic_s']:.1f} | {r['central_s']:.1f} |")
    return "\n".join(lines) + "\n"


def uptime() -> str:
    """The load averages over 1, 5 and 15 minutes (the machine is shared)."""
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--datasets", default="ml,stent")
    ap.add_argument("--filters", default="box-linear,bspline-cubic")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--frames", type=int, default=5, help="rounds of shaded dvr")
    ap.add_argument("--iso-frames", type=int, default=15, help="rounds of iso")
    ap.add_argument("--points", type=int, default=200_000)
    ap.add_argument("--first-launch", action="store_true",
                    help="also time each program's first launch from a fresh PoCL cache")
    ap.add_argument("--launch-filters", default="box-linear,bspline-cubic",
                    help="the filters whose first launches are timed (each takes minutes)")
    ap.add_argument("--launch-options", default=",-cl-opt-disable",
                    help="the BCL_BUILD_OPTIONS the first launches are timed with, "
                         "comma-separated ('': optimized; -cl-opt-disable: as the tests build)")
    ap.add_argument("--out", default=str(RESULTS / "bench_gradients.json"))
    args = ap.parse_args()
    names = [n.strip() for n in args.filters.split(",") if n.strip()]
    datasets = load_datasets(args.datasets)
    frames = {"iso": args.iso_frames, "dvr": args.frames}
    queue = cl.CommandQueue(bcl.default_device().context,
                            properties=cl.command_queue_properties.PROFILING_ENABLE)
    result = {"environment": environment(bcl.default_device()), "load_before": uptime(),
              "settings": {"size": args.size, "frames": args.frames,
                           "iso_frames": args.iso_frames, "points": args.points},
              "fps": [], "accuracy": {}, "first_launch": []}
    for ds in datasets:
        for name in names:
            if ds.volume_for(name) is None:   # e.g. a CC filter on a scan with no CC volume
                print(f"{ds.key} {name}: no volume for this filter's lattice, skipped")
                continue
            print(f"{ds.key} {name}: timing", flush=True)
            result["fps"].append({"dataset": ds.key, "filter": name,
                                  **fps(ds, name, args.size, frames, queue)})
            print(result["fps"][-1], flush=True)
            if ds.key == "ml":
                result["accuracy"][name] = accuracy(ds, name, args.points)
    if args.first_launch:
        for options in args.launch_options.split(","):
            for name in (n.strip() for n in args.launch_filters.split(",") if n.strip()):
                for mode in ("iso", "dvr"):
                    print(f"first launch {name} {mode} {options or 'optimized'}", flush=True)
                    times = {f"{k}_s": first_launch(name, mode, k, options) for k in KINDS}
                    result["first_launch"].append({"filter": name, "mode": mode,
                                                   "options": options, **times})
    result["load_after"] = uptime()
    write_results(args.out, result, markdown(result))
    print(np.round([[r["iso_speedup"], r["dvr_speedup"]] for r in result["fps"]], 2))


if __name__ == "__main__":
    main()

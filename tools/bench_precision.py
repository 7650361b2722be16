#!/usr/bin/env python3
"""Where a render's time goes as samples shrink: the bcl_sample kernel (profiling events) of
box-linear and of its fetch-only bound, per sample precision (float32, unorm16, half), on a
volume that outgrows the CPU's caches (a real scan given with --scan, converted in memory,
or the shipped stent) and on a crop of it that fits them (--crop a-cells per side), with
points in ray-marching order (tools/bench_sample.py's coherent_points) and uniformly random.
If 16-bit samples pay only where the volume is out of cache, the render is memory-bound
there; if kernel rates match in and out of cache, the time goes to arithmetic and gathers.
Every variant once per round, rounds interleaved (a loaded machine's noise falls on all);
medians. Writes JSON (default docs/results/bench_precision.json) and a markdown table."""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np
import pyopencl as cl
from bench_render import scan_dataset
from bench_sample import Timers, coherent_points, kernel_timer, random_points

import bcl
from bcl.filters.registry import fetch_only, get_filter
from bcl.kernels.precision import PRECISIONS
from benchlib import RESULTS, add_device_option, bench_devices, environment, write_results


def crop(volume: bcl.BCCVolume, cells: int) -> bcl.BCCVolume:
    """The central cells^3 block of both sub-lattices (fewer along a shorter axis)."""
    sl = tuple(slice(max(0, (n - cells) // 2), max(0, (n - cells) // 2) + cells)
               for n in volume.shape)
    origin = [o + h * s.start for o, h, s in zip(volume.origin, volume.spacing, sl[::-1])]
    return bcl.BCCVolume(np.ascontiguousarray(volume.a[sl]), np.ascontiguousarray(volume.b[sl]),
                         spacing=volume.spacing, origin=origin)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scan", default=None, metavar="FILE",
                    help="a real scan or BCC file (default: the shipped stent)")
    ap.add_argument("--crop", type=int, default=48, help="a-cells per side of the crop (48)")
    ap.add_argument("--points", type=int, default=2**21)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--storage", default="buffer")
    ap.add_argument("--out", default=str(RESULTS / "bench_precision.json"))
    add_device_option(ap)
    args = ap.parse_args(argv)
    whole = scan_dataset(args.scan).volume if args.scan else bcl.datasets.stent()
    volumes = {"whole": whole, "crop": crop(whole, args.crop)}
    for device, out in bench_devices(args.device, args.out):
        run_device(device, volumes, args, out)
    return 0


def run_device(device, volumes, args, out) -> None:
    queue = cl.CommandQueue(device.context,
                            properties=cl.command_queue_properties.PROFILING_ENABLE)
    load_before = os.getloadavg()[0]
    f = get_filter("box-linear")
    parts = {"box-linear": f, "fetch-only": fetch_only(f)}
    timers, buffers, mf = Timers(), [], cl.mem_flags
    for vname, vol in volumes.items():
        for pname, pts in (("coherent", coherent_points(vol, args.points)),
                           ("random", random_points(vol, args.points,
                                                    np.random.default_rng(0)))):
            pts_buf = cl.Buffer(device.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=pts)
            out_buf = cl.Buffer(device.context, mf.WRITE_ONLY, 4 * len(pts))
            buffers += [pts_buf, out_buf]
            for label, part in parts.items():
                for p in PRECISIONS:
                    timers.add((vname, pname, label, p), kernel_timer(
                        device, queue, vol, part, args.storage, pts_buf, out_buf, len(pts), p))
    timers.rounds(args.repeats)
    rows = [dict(volume=k[0], points=k[1], kernel=k[2], precision=k[3],
                 **timers.rate(k, args.points)) for k in timers.runs]
    result = dict(benchmark="bench_precision", **environment(device), storage=args.storage,
                  shapes={k: list(v.shape) for k, v in volumes.items()},
                  megabytes_float32={k: 8 * int(np.prod(v.shape)) / 2**20
                                     for k, v in volumes.items()},
                  points=args.points, repeats=args.repeats, load_average_before=load_before,
                  load_average_after=os.getloadavg()[0], rows=rows)
    md = markdown(result)
    print(md)
    write_results(out, result, md)


def markdown(result: dict) -> str:
    rate = {(r["volume"], r["points"], r["kernel"], r["precision"]): r["msamples_per_s"]
            for r in result["rows"]}
    shapes = "; ".join(f"{k} {'x'.join(map(str, v[::-1]))} x 2 "
                       f"({result['megabytes_float32'][k]:.0f} MiB in float32)"
                       for k, v in result["shapes"].items())
    lines = [f"Device: {result['device']}; {result['storage']}; {shapes}; {result['points']} "
             f"points, {result['repeats']} interleaved rounds, medians (kernel time, M "
             f"samples/s); load average {result['load_average_before']:.2f} before, "
             f"{result['load_average_after']:.2f} after.", "",
             "| volume | points | kernel | " + " | ".join(PRECISIONS)
             + " | unorm16 / float32 | half / float32 |", "|---|---|---|" + "---|" * 5]
    for v, p, k in dict.fromkeys((r[0], r[1], r[2]) for r in rate):
        f32 = rate[(v, p, k, "float32")]
        lines.append(f"| {v} | {p} | {k} | "
                     + " | ".join(f"{rate[(v, p, k, q)]:.1f}" for q in PRECISIONS)
                     + f" | {rate[(v, p, k, 'unorm16')] / f32:.2f} | "
                     f"{rate[(v, p, k, 'half')] / f32:.2f} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())

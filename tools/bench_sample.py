#!/usr/bin/env python3
"""Benchmark bcl.sample: million samples per second per filter and storage, against the CPU
ceiling (the same math in C, tools/ceiling), a fetch-only bound and scipy, on the same points
in the same run.

Columns, and what each times:
- end to end: wall time of bcl.sample(volume, points, filter, storage=...) on host arrays,
  as a user calls it: argument checks, buffers, transfers to and from the device, read-back;
- kernel: the bcl_sample kernel alone, from OpenCL profiling events (a queue with profiling
  enabled, used only here), points already in a device buffer;
- bound: the fetch-only kernel (cl/filters/fetch_only.cl: the filter's fetches, trivial
  arithmetic), kernel time as above;
- C ceiling: tools/ceiling/ceiling.c (OpenMP + SIMD) built with and without -ffast-math at
  benchmark time, the faster of the two, on the same points; its values are checked against
  bcl's (the run stops, exit status 1, if any differs by more than 2e-5: a ceiling that
  computes something else is no ceiling). Filters without a C version say so;
- scipy: map_coordinates(order=1, mode="nearest") on a CC grid with the same sample count
  (one thread), what a Python user would reach for.

Every measurement of a volume and point set is interleaved: each round times every variant
once, so load from other processes falls on all of them alike; figures are medians over
--repeats rounds after a warm-up, with the spread (slowest, fastest round) in the JSON.
Writes JSON (default docs/results/bench_sample.json) and a markdown table beside it.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pyopencl as cl
from scipy.ndimage import map_coordinates

import bcl
from bcl.filters.registry import FILTERS, fetch_only, get_filter
from bcl.filters.sampling import launch, placement_args
from bcl.kernels import get_kernel, upload
from bcl.kernels.precision import precision_defines
from benchlib import RESULTS, add_device_option, bench_devices, environment, write_results

sys.path.insert(0, str(Path(__file__).resolve().parent / "ceiling"))
import ceiling  # noqa: E402

TOL = 2e-5  # the ceiling must agree with bcl this closely (data of range ~1, float32 math)


def random_points(volume, n, rng):
    lo = np.array([b[0] for b in volume.bounds])
    hi = np.array([b[1] for b in volume.bounds])
    return rng.uniform(lo, hi, size=(n, 3)).astype(np.float32)


def coherent_points(volume, n):
    """Ray marching order: a square of parallel rays through the volume along a diagonal-ish
    direction, all rays' step s before any ray's step s + 1 (as pixels of one frame march)."""
    lo = np.array([b[0] for b in volume.bounds])
    hi = np.array([b[1] for b in volume.bounds])
    steps = 128
    side = int(np.sqrt(n // steps))
    u, v = np.meshgrid(np.linspace(0.05, 0.95, side), np.linspace(0.05, 0.95, side))
    start = np.stack([u.ravel(), v.ravel(), np.zeros(side * side)], axis=1)
    direction = np.array([0.15, 0.1, 1.0]) / steps
    t = np.arange(steps)[:, None, None]
    unit = (start[None] + t * direction[None, None]) % 1.0
    return (lo + unit.reshape(-1, 3) * (hi - lo)).astype(np.float32)


class Timers:
    """Named measurements, each a callable returning its own seconds, run in rounds."""

    def __init__(self) -> None:
        self.runs: dict[str, object] = {}
        self.seconds: dict[str, list[float]] = {}

    def add(self, label: str, run) -> None:
        self.runs[label] = run
        self.seconds[label] = []

    def rounds(self, repeats: int) -> None:
        for run in self.runs.values():      # warm-up: builds, uploads, first-touch pages
            run()
        for _ in range(repeats):
            for label, run in self.runs.items():
                self.seconds[label].append(run())

    def rate(self, label: str, n: int) -> dict:
        s = self.seconds[label]
        return dict(msamples_per_s=n / statistics.median(s) / 1e6,
                    slowest=n / max(s) / 1e6, fastest=n / min(s) / 1e6)


def wall(fn):
    def run():
        t0 = time.perf_counter()
        fn()
        return time.perf_counter() - t0
    return run


def kernel_timer(device, queue, volume, part, storage, pts_buf, out_buf, n,
                 precision="float32"):
    """Seconds of one bcl_sample launch of `part`, from its profiling event, with the samples
    stored in `precision`."""
    dv = upload(volume, part, storage, device, precision)
    kernel = get_kernel(device, part, storage, "bcl_sample", defines=precision_defines(precision))
    placement = placement_args(volume)

    def run():
        ev = launch(device, kernel, dv, placement, pts_buf, out_buf, n, queue=queue)
        ev.wait()
        return (ev.profile.end - ev.profile.start) * 1e-9
    return run


def check_ceiling(name, storage, got, want, device, fast_math):
    """Stop the benchmark if the C ceiling computes something else than bcl."""
    if storage == "image" and device.is_gpu:
        return None   # texture units interpolate with 8-bit weights: not comparable at 2e-5
    err = float(np.max(np.abs(got.astype(np.float64) - want)))
    if not err <= TOL:
        raise SystemExit(f"FAILED: the C ceiling of {name} ({'with' if fast_math else 'without'}"
                         f" -ffast-math) differs from bcl.sample ({storage}) by {err:.3g} > "
                         f"{TOL:g}: it does not compute the same filter")
    return err


def measure(device, queue, libs, vol, cc, pts, names, storages, repeats, label):
    """Rows for one volume and point set."""
    n = len(pts)
    ctx, mf = device.context, cl.mem_flags
    pts_buf = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=pts)
    out_buf = cl.Buffer(ctx, mf.WRITE_ONLY, 4 * n)
    timers = Timers()
    r = (pts.astype(np.float64) - cc.origin) / cc.spacing
    coords = np.ascontiguousarray(r[:, ::-1].T)
    timers.add("scipy", wall(lambda: map_coordinates(cc.a, coords, order=1, mode="nearest")))
    planes = {}
    outs = {}
    for name in names:
        f = get_filter(name)
        v = cc if f.lattice == "cc" else vol
        for st in storages:
            timers.add(f"{name}/{st}/e2e", wall(
                lambda v=v, name=name, st=st: outs.__setitem__(
                    (name, st), bcl.sample(v, pts, name, device=device, storage=st))))
            timers.add(f"{name}/{st}/kernel",
                       kernel_timer(device, queue, v, f, st, pts_buf, out_buf, n))
            timers.add(f"{name}/{st}/bound",
                       kernel_timer(device, queue, v, fetch_only(f), st, pts_buf, out_buf, n))
        if libs and name in ceiling.FILTERS:
            key = "cc" if f.lattice == "cc" else "bcc"
            if key not in planes:
                planes[key] = ceiling.planes(v, name)
            for fm, lib in libs.items():
                call, out = ceiling.prepare(lib, name, v, pts, planes[key])
                outs[(name, f"c{int(fm)}")] = out
                timers.add(f"{name}/c{int(fm)}", wall(call))
    timers.rounds(repeats)
    sp = timers.rate("scipy", n)
    rows = []
    for name in names:
        f = get_filter(name)
        has_c = bool(libs) and name in ceiling.FILTERS
        c = {}
        if has_c:
            c = {fm: timers.rate(f"{name}/c{int(fm)}", n) for fm in libs}
            best = max(c, key=lambda fm: c[fm]["msamples_per_s"])
        for st in storages:
            e2e = timers.rate(f"{name}/{st}/e2e", n)
            kern = timers.rate(f"{name}/{st}/kernel", n)
            bound = timers.rate(f"{name}/{st}/bound", n)
            row = dict(**label, filter=name, storage=st, end_to_end=e2e, kernel=kern,
                       fetch_only_bound=bound, scipy=sp,
                       kernel_over_bound=kern["msamples_per_s"] / bound["msamples_per_s"],
                       end_to_end_vs_scipy=e2e["msamples_per_s"] / sp["msamples_per_s"])
            if has_c:
                errs = {fm: check_ceiling(name, st, outs[(name, f"c{int(fm)}")],
                                          outs[(name, st)], device, fm) for fm in libs}
                ceil = c[best]["msamples_per_s"]
                row.update(
                    ceiling=dict(c[best], fast_math=best,
                                 without_fast_math=c[False]["msamples_per_s"],
                                 with_fast_math=c[True]["msamples_per_s"]),
                    ceiling_max_abs_diff=max((e for e in errs.values() if e is not None),
                                             default=None),
                    end_to_end_over_ceiling=e2e["msamples_per_s"] / ceil,
                    kernel_over_ceiling=kern["msamples_per_s"] / ceil)
            else:
                row.update(ceiling=None, ceiling_note="no C version" if libs else "not run")
            rows.append(row)
            print(line(row), flush=True)
    return rows


def fmt(x, spec=".1f"):
    return "-" if x is None else format(x, spec)


def line(r) -> str:
    c = r["ceiling"]
    return (f"{r['volume']:<9}{r['points']:<9}{r['filter']:<15}{r['storage']:<7}"
            f"{r['end_to_end']['msamples_per_s']:8.1f}{r['kernel']['msamples_per_s']:8.1f}"
            f"{r['fetch_only_bound']['msamples_per_s']:8.1f}"
            + (f"{c['msamples_per_s']:8.1f}{r['end_to_end_over_ceiling']:7.2f}"
               f"{r['kernel_over_ceiling']:7.2f}" if c else f"{r['ceiling_note']:>22}")
            + f"{r['scipy']['msamples_per_s']:7.1f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="64,256", help="sub-lattice sizes n (n^3 x 2)")
    ap.add_argument("--kinds", default="random,coherent")
    ap.add_argument("--points", type=int, default=1 << 21)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--storages", default="image,buffer")
    ap.add_argument("--filters", default="all", help="comma-separated registry names, or all")
    ap.add_argument("--no-ceiling", action="store_true", help="skip the C ceiling")
    ap.add_argument("--out", default=str(RESULTS / "bench_sample.json"))
    add_device_option(ap)
    args = ap.parse_args(argv)
    libs = {} if args.no_ceiling else {fm: ceiling.build(fm) for fm in (False, True)}
    for device, out in bench_devices(args.device, args.out):
        run_device(device, libs, args, out)
    return 0


def run_device(device, libs, args, out) -> None:
    """The whole benchmark on one device, written to `out`."""
    d = device.cl_device
    queue = cl.CommandQueue(device.context,
                            properties=cl.command_queue_properties.PROFILING_ENABLE)
    names = ([n for n, f in FILTERS.items() if f.lattice in ("bcc", "cc")]   # FCC: no C
             if args.filters == "all" else args.filters.split(","))          # ceiling yet
    storages = args.storages.split(",")
    rng = np.random.default_rng(0)
    load_before = os.getloadavg()
    started = time.strftime("%Y-%m-%d %H:%M:%S")
    print(f"device: {device.name} ({d.version.strip()}, driver {d.driver_version}); "
          f"load average {load_before[0]:.2f}")
    print(f"{'volume':<9}{'points':<9}{'filter':<15}{'store':<7}{'e2e':>8}{'kernel':>8}"
          f"{'bound':>8}{'C':>8}{'e2e/C':>7}{'krn/C':>7}{'scipy':>7}   (M samples/s)")
    rows = []
    for n in (int(s) for s in args.sizes.split(",")):
        bcc = bcl.datasets.marschner_lobb(n)
        m = bcl.datasets.cc_edge_matching(n)
        cc = bcl.datasets.marschner_lobb_cc(m)
        for kind in args.kinds.split(","):
            pts = (random_points(bcc, args.points, rng) if kind == "random"
                   else coherent_points(bcc, args.points))
            label = dict(volume=f"{n}^3x2", cc_equivalent=f"{m}^3", points=kind,
                         n_points=len(pts))
            rows += measure(device, queue, libs, bcc, cc, pts, names, storages, args.repeats,
                            label)
    result = dict(
        benchmark="bench_sample",
        **environment(device),
        started=started,
        load_average_before=load_before[0],
        load_average_after=os.getloadavg()[0],
        repeats=args.repeats,
        compiler=ceiling._compiler() if libs else None,
        openmp_threads=libs[False].ceiling_threads() if libs else None,
        timing="end to end: wall time of bcl.sample on host arrays (checks, buffers, "
               "transfers, read-back); kernel and bound: OpenCL profiling events, points "
               "resident on the device; C ceiling: wall time of the C call (no conversions, "
               "output array reused); medians of interleaved rounds after a warm-up",
        rows=rows,
    )
    write_results(out, result, markdown(result))


def markdown(result: dict) -> str:
    """The measured table, for docs/performance.md."""
    lines = [
        f"Device: {result['device']} ({result['device_version']}, driver "
        f"{result['driver_version']}, {result['compute_units']} compute units); C ceiling: "
        f"{result['compiler']}, {result['openmp_threads']} OpenMP threads; started "
        f"{result['started']}, load average {result['load_average_before']:.2f} before, "
        f"{result['load_average_after']:.2f} after; {result['repeats']} interleaved rounds.",
        f"Timing: {result['timing']}.",
        "",
        "| volume | points | filter | storage | end to end | kernel | fetch-only bound (kernel) "
        "| C ceiling (flags) | end to end / C | kernel / C | kernel / bound | scipy "
        "| end to end x scipy |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        c = r["ceiling"]
        if c:
            flags = "fast-math" if c["fast_math"] else "no fast-math"
            cell = f"{c['msamples_per_s']:.1f} ({flags})"
            ratios = f"{r['end_to_end_over_ceiling']:.2f} | {r['kernel_over_ceiling']:.2f}"
        else:
            cell, ratios = r["ceiling_note"], "- | -"
        lines.append(
            f"| {r['volume']} | {r['points']} | {r['filter']} | {r['storage']} | "
            f"{r['end_to_end']['msamples_per_s']:.1f} | {r['kernel']['msamples_per_s']:.1f} | "
            f"{r['fetch_only_bound']['msamples_per_s']:.1f} | {cell} | {ratios} | "
            f"{r['kernel_over_bound']:.2f} | {r['scipy']['msamples_per_s']:.1f} | "
            f"{r['end_to_end_vs_scipy']:.1f} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())

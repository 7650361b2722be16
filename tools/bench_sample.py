#!/usr/bin/env python3
"""Benchmark bcl.sample's kernels: million samples per second per filter and storage, next to
(a) a fetch-only kernel with the same fetches and trivial arithmetic (the bound) and
(b) scipy.ndimage.map_coordinates(order=1) on a CC grid with the same sample count.

Kernel time only: points stay on the device, each figure is the median of --repeats timed
launches after a warm-up. Writes JSON (default docs/results/bench_sample.json).
"""
from __future__ import annotations

import argparse
import sys

import numpy as np
import pyopencl as cl
from scipy.ndimage import map_coordinates

import bcl
from bcl.filters.registry import FILTERS, fetch_only
from bcl.filters.sampling import launch, placement_args
from bcl.kernels import get_kernel, upload
from benchlib import RESULTS, environment, rate, write_results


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


def kernel_rate(device, volume, f, storage, pts, repeats):
    ctx = device.context
    dv = upload(volume, f, storage, device)
    kernel = get_kernel(device, f, storage, "bcl_sample")
    mf = cl.mem_flags
    pts_buf = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=pts)
    out_buf = cl.Buffer(ctx, mf.WRITE_ONLY, 4 * len(pts))
    placement = placement_args(volume)

    def run():
        launch(device, kernel, dv, placement, pts_buf, out_buf, len(pts))
        device.queue.finish()
    return rate(run, len(pts), repeats)


def scipy_rate(cc, pts, repeats):
    r = (pts.astype(np.float64) - cc.origin) / cc.spacing
    coords = np.ascontiguousarray(r[:, ::-1].T)
    data = cc.a
    return rate(lambda: map_coordinates(data, coords, order=1, mode="nearest"), len(pts), repeats)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="64,256", help="sub-lattice sizes n (n^3 x 2)")
    ap.add_argument("--points", type=int, default=1 << 21)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--storages", default="image,buffer")
    ap.add_argument("--out", default=str(RESULTS / "bench_sample.json"))
    args = ap.parse_args(argv)

    device = bcl.default_device()
    d = device.cl_device
    rng = np.random.default_rng(0)
    rows = []
    print(f"device: {device.name} ({d.version.strip()}, driver {d.driver_version})")
    print(f"{'volume':<12}{'points':<10}{'filter':<16}{'storage':<8}{'Ms/s':>9}{'bound':>9}"
          f"{'of bound':>9}{'scipy':>8}{'x scipy':>9}")
    for n in (int(s) for s in args.sizes.split(",")):
        bcc = bcl.datasets.marschner_lobb(n)
        m = bcl.datasets.cc_edge_matching(n)
        cc = bcl.datasets.marschner_lobb_cc(m)
        for kind in ("random", "coherent"):
            pts = (
                random_points(bcc, args.points, rng)
                if kind == "random"
                else coherent_points(bcc, args.points)
            )
            sp = scipy_rate(cc, pts, max(1, args.repeats // 2))
            for name, f in FILTERS.items():
                vol = cc if f.lattice == "cc" else bcc
                for storage in args.storages.split(","):
                    ms = kernel_rate(device, vol, f, storage, pts, args.repeats)
                    bound = kernel_rate(device, vol, fetch_only(f), storage, pts, args.repeats)
                    row = dict(
                        volume=f"{n}^3x2",
                        cc_equivalent=f"{m}^3",
                        points=kind,
                        n_points=len(pts),
                        filter=name,
                        storage=storage,
                        msamples_per_s=ms,
                        fetch_only_msamples_per_s=bound,
                        scipy_msamples_per_s=sp,
                        of_bound=ms / bound,
                        vs_scipy=ms / sp,
                    )
                    rows.append(row)
                    print(
                        f"{row['volume']:<12}{kind:<10}{name:<16}{storage:<8}{ms:9.1f}"
                        f"{bound:9.1f}{ms / bound:9.2f}{sp:8.1f}{ms / sp:9.1f}",
                        flush=True,
                    )
    result = dict(
        benchmark="bench_sample",
        **environment(device),
        repeats=args.repeats,
        timing="kernel only, points resident on the device; median of repeats after a warm-up",
        rows=rows,
    )
    write_results(args.out, result, markdown(result))
    return 0


def markdown(result: dict) -> str:
    """The measured table, for docs/performance.md."""
    lines = [
        f"Device: {result['device']} ({result['device_version']}, driver "
        f"{result['driver_version']}, {result['compute_units']} compute units); "
        f"{result['timing']}; {result['repeats']} repeats.",
        "",
        "| volume | points | filter | storage | Msamples/s | fetch-only bound | of bound "
        "| scipy (CC, same samples) | x scipy |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        lines.append(
            f"| {r['volume']} | {r['points']} | {r['filter']} | {r['storage']} | "
            f"{r['msamples_per_s']:.1f} | {r['fetch_only_msamples_per_s']:.1f} | "
            f"{r['of_bound']:.2f} | {r['scipy_msamples_per_s']:.1f} | {r['vs_scipy']:.1f} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())

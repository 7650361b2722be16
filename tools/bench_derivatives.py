#!/usr/bin/env python3
"""Benchmark exact derivatives against central differences: million points per second of
bcl.sample end to end (host arrays in and out) for the value (derivatives=0), the value with
the gradient (1), with the Hessian (2, where the filter has one), and the value at the 7
points central differences need (the point and +-h along each axis, one call of 7N points),
on the same random points in the same run, taken in turn (benchlib.interleaved_rates).
Writes JSON (default docs/results/bench_derivatives.json) and a markdown table beside it.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from benchlib import add_device_option, bench_devices, environment, interleaved_rates, write_results  # noqa: E402

RESULTS = Path(__file__).resolve().parent.parent / "docs" / "results"


def central_points(pts: np.ndarray, h: float) -> np.ndarray:
    """The 7N points of central differences: each point, then +-h along x, y, z."""
    offsets = np.vstack([np.zeros(3), *(s * h * np.eye(3)[i] for i in range(3) for s in (1, -1))])
    return (pts[None, :, :] + offsets[:, None, :]).reshape(-1, 3).astype(np.float32)


def measure(device, n: int, points: int, names: list[str], repeats: int) -> list[dict]:
    import bcl
    from bcl.filters.registry import FILTERS

    vol = bcl.datasets.marschner_lobb(n)
    (x0, x1), (y0, y1), (z0, z1) = vol.bounds
    rng = np.random.default_rng(0)
    pts = rng.uniform([x0, y0, z0], [x1, y1, z1], (points, 3)).astype(np.float32)
    seven = central_points(pts, 0.5 * min(vol.spacing))
    rows = []
    for name in names:
        def call(at, k=0, name=name):
            return bcl.sample(vol, at, name, derivatives=k, device=device, storage="buffer")

        runs = {f"order {k}": (lambda k=k, call=call: call(pts, k))
                for k in range(FILTERS[name].derivatives + 1)}
        runs["7 points"] = lambda call=call: call(seven)
        rates = interleaved_rates(runs, repeats)
        rows.append({"filter": name, **{k: points * r[0] / 1e6 for k, r in rates.items()}})
        print(rows[-1], flush=True)
    return rows


def markdown(result: dict) -> str:
    head = ("| filter | value | gradient | Hessian | value at 7 points | gradient / 7 points |\n"
            "|---|---|---|---|---|---|\n")
    fmt = lambda v: "-" if v is None else f"{v:.3g}"   # noqa: E731
    lines = [f"| {r['filter']} | {fmt(r.get('order 0'))} | {fmt(r.get('order 1'))} | "
             f"{fmt(r.get('order 2'))} | {fmt(r['7 points'])} | "
             f"{fmt(r['order 1'] / r['7 points'] if 'order 1' in r else None)} |"
             for r in result["rows"]]
    return (f"bcl.sample end to end on buffers, million points/s, {result['points']} random "
            f"points in Marschner-Lobb {result['n']}^3 x 2, device {result['env']['device']} "
            f"(medians of {result['repeats']} interleaved rounds).\n\n" + head + "\n".join(lines)
            + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=32, help="sub-lattice size (n^3 x 2)")
    ap.add_argument("--points", type=int, default=1 << 18)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--filters", default="box-linear,dc-linear,bspline-cubic,box-quintic")
    ap.add_argument("--out", default=str(RESULTS / "bench_derivatives.json"))
    add_device_option(ap)
    args = ap.parse_args(argv)
    names = [s.strip() for s in args.filters.split(",") if s.strip()]
    for device, out in bench_devices(args.device, args.out):
        rows = measure(device, args.n, args.points, names, args.repeats)
        result = {"n": args.n, "points": args.points, "repeats": args.repeats,
                  "env": environment(device), "rows": rows}
        write_results(out, result, markdown(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

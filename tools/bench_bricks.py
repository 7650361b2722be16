#!/usr/bin/env python3
"""What bricks cost: frame time of the stent (bcl.datasets.stent) drawn whole and in bricks
within device memory budgets (bcl.Renderer's device_memory), per mode, at 512^2 by default,
box-linear on buffers. Every variant once per round, rounds interleaved (a loaded machine's
noise falls on all alike); medians. Writes JSON (default docs/results/bench_bricks.json) and
a markdown table (docs/rendering.md, "Bricks", quotes it)."""
from __future__ import annotations

import argparse
import sys

import bcl
from benchlib import (
    RESULTS,
    add_device_option,
    bench_devices,
    environment,
    interleaved_rates,
    write_results,
)

MODES = {"iso": dict(iso=10.0), "dvr": {}, "mip": dict(window=(15, 30))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=512, help="image side in pixels (512)")
    ap.add_argument("--budgets", default="4MiB,1MiB",
                    help="device memory budgets to brick within, comma-separated (4MiB,1MiB)")
    ap.add_argument("--modes", default=",".join(MODES))
    ap.add_argument("--filter", default="box-linear")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", default=str(RESULTS / "bench_bricks.json"))
    add_device_option(ap)
    args = ap.parse_args(argv)
    volume = bcl.datasets.stent()
    size = (args.size, args.size)
    budgets = [None, *args.budgets.split(",")]
    for device, out in bench_devices(args.device, args.out):
        rows = []
        for mode in args.modes.split(","):
            renderers = {b: bcl.Renderer(volume, args.filter, mode=mode, device=device,
                                         storage="buffer", device_memory=b) for b in budgets}
            runs = {b: (lambda r=r, kw=MODES[mode]: r.frame(None, size, **kw)) for b, r in
                    renderers.items()}
            rates = interleaved_rates(runs, args.repeats)
            for b, r in renderers.items():
                rows.append(dict(mode=mode, budget=b or "whole",
                                 bricks=1 if r.bricks is None else r.bricks.count,
                                 ms=1000.0 / rates[b][0]))
                print(rows[-1], flush=True)
        md = ["| mode | budget | bricks | ms per frame | vs whole |", "|---|---|---|---|---|"]
        whole = {row["mode"]: row["ms"] for row in rows if row["budget"] == "whole"}
        md += [f"| {r['mode']} | {r['budget']} | {r['bricks']} | {r['ms']:.0f} | "
               f"{r['ms'] / whole[r['mode']]:.2f}x |" for r in rows]
        write_results(out, dict(environment=environment(device), size=size,
                                filter=args.filter, volume=repr(volume), rows=rows),
                      "\n".join(md) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Peak memory of bcl.sample against the size of its input: for each N, a fresh child
process makes N float64 points (the input, 24 N bytes) and samples a small volume at them
(the output, 4 N bytes); its peak resident set (resource.getrusage's ru_maxrss) less its
resident set just before the points were made is what sampling them took. The goal:
at most 1.5 x the input plus the output. Writes JSON (default
docs/results/bench_sample_memory.json) and a markdown table beside it.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from benchlib import RESULTS, environment, write_results

GOAL = 1.5   # x the input, plus the output

CHILD = """
import resource, sys
import numpy as np
import bcl

def rss():   # the current resident set, bytes
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize()

n = int(sys.argv[1])
rng = np.random.default_rng(0)
volume = bcl.BCCVolume(*rng.random((2, 16, 16, 16)))
bcl.sample(volume, np.zeros((1, 3)))          # device, kernel and volume ready
before = rss()
points = np.empty((n, 3))                     # float64: the input, made in place (no
rng.random(out=points)                        # temporary to raise the peak)
points *= 15.0
values = bcl.sample(volume, points)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(before, peak, points.nbytes, values.nbytes)
"""


def measure(n: int) -> dict:
    """One fresh process's figures for N points, in bytes and as multiples of the input."""
    out = subprocess.run([sys.executable, "-c", CHILD, str(n)], capture_output=True,
                         text=True, check=True).stdout.split()
    before, peak, input_bytes, output_bytes = map(int, out)
    used = peak - before
    return {"points": n, "input_bytes": input_bytes, "output_bytes": output_bytes,
            "peak_rss_bytes": peak, "rss_before_bytes": before, "used_bytes": used,
            "used_over_input": used / input_bytes,
            "goal_bytes": int(GOAL * input_bytes + output_bytes),
            "within_goal": used <= GOAL * input_bytes + output_bytes}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--points", type=int, nargs="+", default=[10**6, 10**7, 3 * 10**7])
    p.add_argument("--out", type=Path, default=RESULTS / "bench_sample_memory.json")
    args = p.parse_args(argv)
    rows = []
    for n in args.points:
        rows.append(measure(n))
        r = rows[-1]
        print(f"{n:>11,} points: input {r['input_bytes'] / 2**20:8.1f} MiB, used "
              f"{r['used_bytes'] / 2**20:8.1f} MiB = {r['used_over_input']:.2f} x the input "
              f"({'within' if r['within_goal'] else 'ABOVE'} the goal {GOAL} x + output)")
    table = ["| points | input MiB | output MiB | used MiB | used / input | within goal |",
             "|---:|---:|---:|---:|---:|:---:|"]
    table += [f"| {r['points']:,} | {r['input_bytes'] / 2**20:.1f} | "
              f"{r['output_bytes'] / 2**20:.1f} | {r['used_bytes'] / 2**20:.1f} | "
              f"{r['used_over_input']:.2f} | {'yes' if r['within_goal'] else 'no'} |"
              for r in rows]
    write_results(args.out, {"environment": environment(), "goal": f"used <= {GOAL} x input "
                             "+ output", "runs": rows},
                  f"Peak memory of bcl.sample (tools/bench_sample_memory.py): used = peak RSS "
                  f"less RSS before the points were made; goal <= {GOAL} x input + output.\n\n"
                  + "\n".join(table) + "\n")
    return 0 if all(r["within_goal"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())

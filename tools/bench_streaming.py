#!/usr/bin/env python3
"""Peak host memory of streaming from the file: an orbit of a volume file N^3 x 2 several
times the device memory budget, streamed (bcl.files.lattice_file.stream) against loaded
whole (bcl.load), both in bricks within the budget. Each run is a fresh child process (its
peak resident set, VmHWM, is its own); the baseline child renders a 16^3 x 2 file, i.e.
Python, pyopencl and the kernels. On a CPU device (PoCL) device memory is host memory, so
the bricks kept on the device (up to the budget) count too. Writes JSON (default
docs/results/bench_streaming.json).

    python tools/bench_streaming.py [--n 192] [--budget 14MiB] [--frames 4]
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchlib import RESULTS, environment

CHILD = """
import sys, time
import bcl
from bcl.files.lattice_file.stream import stream
from bcl.rendering.many import orbit_cameras
how, path, budget, frames = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
volume = stream(path) if how == "stream" else bcl.load(path)
r = bcl.Renderer(volume, "box-linear", mode="mip", storage="buffer", device_memory=budget)
t0 = time.perf_counter()
for camera in orbit_cameras(volume.bounds, frames):
    r.frame(camera, (64, 64))
reads = getattr(volume, "reads", None)
for line in open('/proc/self/status'):
    if line.startswith('VmHWM'):
        print('VMHWM', int(line.split()[1]) * 1024)
print('BRICKS', r.bricks.count, 'SECONDS', time.perf_counter() - t0,
      'READ', reads.samples if reads else 0)
"""

MAKE = """
import sys
import bcl
bcl.save(bcl.datasets.marschner_lobb(int(sys.argv[2])), sys.argv[1])
"""


def child(*args: str) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, *args], capture_output=True,
                         text=True, check=True).stdout.split()
    return dict(vmhwm=int(out[out.index("VMHWM") + 1]),
                bricks=int(out[out.index("BRICKS") + 1]),
                seconds=float(out[out.index("SECONDS") + 1]),
                samples_read=int(out[out.index("READ") + 1]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=192, help="samples per axis per sub-lattice")
    ap.add_argument("--budget", default="14MiB")
    ap.add_argument("--frames", type=int, default=4)
    ap.add_argument("--out", default=str(RESULTS / "bench_streaming.json"))
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        big, small = Path(tmp) / "big.bcc.zarr", Path(tmp) / "small.bcc.zarr"
        for path, n in ((big, args.n), (small, 16)):
            subprocess.run([sys.executable, "-c", MAKE, str(path), str(n)], check=True)
        frames = str(args.frames)
        t0 = time.perf_counter()
        rows = {"baseline": child("stream", str(small), args.budget, frames),
                "stream": child("stream", str(big), args.budget, frames),
                "load": child("load", str(big), args.budget, frames)}
    volume_bytes = 2 * 4 * args.n ** 3
    result = dict(environment=environment(), n=args.n, budget=args.budget,
                  frames=args.frames, volume_bytes=volume_bytes, runs=rows,
                  wall_seconds=time.perf_counter() - t0)
    base = rows["baseline"]["vmhwm"]
    for name in ("stream", "load"):
        extra = rows[name]["vmhwm"] - base
        print(f"{name}: peak RSS {rows[name]['vmhwm'] / 2**20:.0f} MiB, "
              f"{extra / 2**20:.0f} MiB over the baseline ({extra / volume_bytes:.2f}x the "
              f"{volume_bytes / 2**20:.0f} MiB volume), {rows[name]['bricks']} bricks, "
              f"{rows[name]['seconds']:.1f} s for {args.frames} frames, "
              f"{rows[name]['samples_read']} samples read")
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

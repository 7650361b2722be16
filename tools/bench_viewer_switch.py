"""The viewer's filter switch measured in process: a `bcl.viewer.core.Viewer` on a volume
(default the shipped stent, or --scan FILE), its background builds (viewer/builds.py) run
to their end, then per filter the first full frame after switching to it (what the user
waits for) and the frame after it (the warm frame): what is left of a kernel build in the
first shows as their difference. Optimized build (run outside pytest); run it with
POCL_KERNEL_CACHE=0 for a first start (PoCL's disk cache of compiled kernels off, as on a
fresh machine or after an update). Writes JSON and a table
(docs/results/bench_viewer_switch.json).

    POCL_KERNEL_CACHE=0 PYTHONPATH=. .venv/bin/python tools/bench_viewer_switch.py \
        [--scan FILE] [--filters A,B]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchlib import RESULTS, environment, write_results  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
STENT = ROOT / "data" / "stent.bcc.zarr"


def timed_frame(viewer, session, **fields) -> float:
    """ms to the encoded full frame of a `set` with `fields`, as the server renders it."""
    from bcl.viewer.messages import parse

    session.handle(parse(json.dumps({"type": "set", **fields})))
    t0 = time.perf_counter()
    viewer.render(session.take())
    return 1e3 * (time.perf_counter() - t0)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scan", help="a BCC file or a scan bcl view reads (default: stent)")
    ap.add_argument("--filters", default="box-linear,cc-trilinear,box-cubic",
                    help="comma-separated filters built and switched to, in this order")
    ap.add_argument("--mode", default="iso", help="the mode built and rendered (iso)")
    ap.add_argument("--size", type=int, default=512, help="frame side (512)")
    ap.add_argument("--out", default=str(RESULTS / "bench_viewer_switch.json"))
    args = ap.parse_args()
    import bcl
    from bcl.viewer.builds import Builds
    from bcl.viewer.core import Viewer

    volume = bcl.load(args.scan or STENT)
    viewer = Viewer(volume, label=Path(args.scan or STENT).name)
    names = [n for n in args.filters.split(",") if n in viewer.filters]
    viewer.builds = Builds(viewer, [args.mode])
    viewer.builds.waiting = [(n, args.mode) for n in names]
    load_before = os.getloadavg()
    t0 = time.perf_counter()
    viewer.builds.start()
    viewer.builds.join()
    builds_s = time.perf_counter() - t0
    session = viewer.session()
    size = [args.size, args.size]
    rows = []
    for name in names:
        first = timed_frame(viewer, session, filter=name, mode=args.mode, size=size)
        warm = timed_frame(viewer, session, iso=session.state.iso)
        rows.append({"filter": name, "first_frame_ms": first, "warm_frame_ms": warm})
    result = {"volume": viewer.label, "mode": args.mode, "size": size, "builds_s": builds_s,
              "failed": viewer.builds.to_json()["failed"], "switches": rows,
              "load_average": [load_before, os.getloadavg()],
              "pocl_kernel_cache": os.environ.get("POCL_KERNEL_CACHE", "1"),
              "environment": environment(viewer.device)}
    table = ["| filter | first frame after switch (ms) | next frame (ms) |", "|---|---|---|",
             *(f"| {r['filter']} | {r['first_frame_ms']:.0f} | {r['warm_frame_ms']:.0f} |"
               for r in rows)]
    markdown = (f"{viewer.label}, {args.mode}, {args.size}^2, on {viewer.device.name}; "
                f"background builds {builds_s:.1f} s; POCL_KERNEL_CACHE="
                f"{os.environ.get('POCL_KERNEL_CACHE', '1')}; load average "
                f"{load_before[0]:.1f} -> {os.getloadavg()[0]:.1f}\n\n" + "\n".join(table) + "\n")
    write_results(args.out, result, markdown)
    print(markdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Before and after, in one run on one machine: bcl.sample (end to end and kernel) per filter
and storage on 64^3 x 2 random points, and render fps (frame and kernel) on ML 512^2, for two
versions of bcl, next to the C ceiling (tools/ceiling) on the same points.

The versions are source trees (default: --before REV exported with git archive into a
temporary folder; --after the working tree this script is in), each imported through
PYTHONPATH in a child process. Rounds alternate: before, after, the C ceiling, before,
after, ... so that load from other processes falls on both alike; each round's figure is
the median of --calls timed calls after a warm-up, the result the median over --rounds
rounds, with the spread (slowest and fastest round) in the JSON. Every version gets the same
points (a .npy file). What is timed is what bench_sample and bench_render time: end to end
is the wall time of bcl.sample on host arrays; kernel, the kernel's own time from OpenCL
profiling events; frame, the wall time of Renderer.frame (kernel and read-back).

Writes JSON (default docs/results/bench_before_after.json) and a markdown table beside it.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchlib import RESULTS, environment, write_results

sys.path.insert(0, str(Path(__file__).resolve().parent / "ceiling"))
import ceiling  # noqa: E402

REPO = Path(__file__).resolve().parent.parent

# One round in a child: only API both versions have (bcl.sample, get_kernel, upload,
# placement_args, launch on device.queue, Renderer.frame and its last_event), so the same code
# times the old and the new tree. The profiling queue is put in device.queue, where the
# renderer launches its frames (Renderer.last_event: the last launch).
RENDER_FILTERS = "box-nearest,box-linear,bspline-linear,dc-linear"   # the paper's
CHILD = r"""
import json, statistics, sys, time
import numpy as np, pyopencl as cl, bcl
from bcl.filters.registry import FILTERS
from bcl.filters.sampling import launch, placement_args
from bcl.kernels import get_kernel, upload
from bcl.report.measure import load_datasets

pts_file, storages, calls = sys.argv[1], sys.argv[2].split(","), int(sys.argv[3])
render, sample = sys.argv[4] == "1", sys.argv[5] == "1"
render_filters = sys.argv[6].split(",")
dev = bcl.default_device()
dev.queue = cl.CommandQueue(dev.context, properties=cl.command_queue_properties.PROFILING_ENABLE)
pts = np.load(pts_file)
n = len(pts)
bcc = bcl.datasets.marschner_lobb(64)
cc = bcl.datasets.marschner_lobb_cc(bcl.datasets.cc_edge_matching(64))
mf = cl.mem_flags
pb = cl.Buffer(dev.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=pts)
ob = cl.Buffer(dev.context, mf.WRITE_ONLY, 4 * n)

def med(run):
    run()
    return statistics.median(run() for _ in range(calls))

def wall(fn):
    def run():
        t0 = time.perf_counter(); fn(); return time.perf_counter() - t0
    return run

out = {"sample": {}, "render": {}}
for name, f in FILTERS.items() if sample else ():
    if f.lattice not in ("bcc", "cc"):   # the BCC and CC filters, which every tree has
        continue
    vol = cc if f.lattice == "cc" else bcc
    for st in storages:
        dv = upload(vol, f, st, dev)
        k = get_kernel(dev, f, st, "bcl_sample")
        pl = placement_args(vol)
        def kern():
            e = launch(dev, k, dv, pl, pb, ob, n); e.wait()
            return (e.profile.end - e.profile.start) * 1e-9
        out["sample"][f"{name}/{st}"] = {
            "end_to_end": n / med(wall(lambda: bcl.sample(vol, pts, name, storage=st))) / 1e6,
            "kernel": n / med(kern) / 1e6}
if render:
    ds = load_datasets("ml")[0]
    cam = bcl.Camera.framing(ds.volume.bounds, ds.azimuth, ds.elevation)
    for name in render_filters:
        for st in storages:
            r = bcl.Renderer(ds.volume, name, storage=st)
            frame = lambda: r.frame(camera=cam, iso=ds.iso, size=(512, 512), refine=False)
            def kern():
                frame(); e = r.last_event
                return (e.profile.end - e.profile.start) * 1e-9
            out["render"][f"{name}/{st}"] = {"frame": 1 / med(wall(frame)), "kernel": 1 / med(kern)}
json.dump(out, sys.stdout)
"""


def export(rev: str, into: Path) -> Path:
    """The tree of `rev` (git archive) in a folder under `into`."""
    dest = into / rev.replace("/", "_")
    dest.mkdir()
    archive = subprocess.run(["git", "-C", str(REPO), "archive", rev], capture_output=True,
                             check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    return dest


def child_round(tree: Path, pts_file: Path, storages: str, calls: int, render: bool,
                sample: bool, cwd: Path, render_filters: str = RENDER_FILTERS) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    proc = subprocess.run([sys.executable, "-c", CHILD, str(pts_file), storages, str(calls),
                           "1" if render else "0", "1" if sample else "0", render_filters],
                          capture_output=True, text=True, env=env, cwd=cwd, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"the round in {tree} failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout)


def ceiling_round(libs, pts, calls: int) -> dict:
    """M samples/s of the faster C build per filter, this round."""
    import bcl

    bcc = bcl.datasets.marschner_lobb(64)
    cc = bcl.datasets.marschner_lobb_cc(bcl.datasets.cc_edge_matching(64))
    rates = {}
    for name in ceiling.FILTERS:
        vol = cc if name == "cc-trilinear" else bcc
        best = 0.0
        for lib in libs.values():
            call, _ = ceiling.prepare(lib, name, vol, pts)
            call()
            times = []
            for _ in range(calls):
                t0 = time.perf_counter()
                call()
                times.append(time.perf_counter() - t0)
            best = max(best, len(pts) / statistics.median(times) / 1e6)
        rates[name] = best
    return rates


def summary(values: list[float]) -> dict:
    return dict(median=statistics.median(values), slowest=min(values), fastest=max(values))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", default="c1704dd", help="git revision of the 'before' tree")
    ap.add_argument("--before-tree", help="a source tree to use instead of --before")
    ap.add_argument("--after-tree", default=str(REPO), help="default: this working tree")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--calls", type=int, default=3, help="timed calls per round (median)")
    ap.add_argument("--points", type=int, default=1 << 21)
    ap.add_argument("--storages", default="buffer,image")
    ap.add_argument("--no-render", action="store_true")
    ap.add_argument("--no-sample", action="store_true", help="render only")
    ap.add_argument("--render-filters", default=RENDER_FILTERS,
                    help="comma-separated filters of the render part (ML iso, 512^2; "
                         "default %(default)s)")
    ap.add_argument("--out", default=str(RESULTS / "bench_before_after.json"))
    args = ap.parse_args(argv)

    import bcl

    for name in args.render_filters.split(","):   # the render part draws ML on BCC
        if not args.no_render and (name not in bcl.FILTERS or bcl.FILTERS[name].lattice != "bcc"):
            ap.error(f"--render-filters: {name!r} is not a BCC filter; choose from "
                     f"{', '.join(n for n, f in bcl.FILTERS.items() if f.lattice == 'bcc')}")
    named = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", args.before],
                           capture_output=True, text=True, check=False)
    if not args.before_tree and named.returncode != 0:
        ap.error(f"--before: {args.before!r} is not a revision of {REPO} "
                 f"(git: {named.stderr.strip()})")
    before_name = args.before_tree or named.stdout.strip()   # the commit, not 'HEAD'

    device = bcl.default_device()
    libs = {fm: ceiling.build(fm) for fm in (False, True)}
    load_before = os.getloadavg()
    started = time.strftime("%Y-%m-%d %H:%M:%S")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        before = Path(args.before_tree) if args.before_tree else export(args.before, tmp)
        after = Path(args.after_tree)
        bcc = bcl.datasets.marschner_lobb(64)
        lo = np.array([b[0] for b in bcc.bounds])
        hi = np.array([b[1] for b in bcc.bounds])
        pts = np.random.default_rng(0).uniform(lo, hi, size=(args.points, 3)).astype(np.float32)
        pts_file = tmp / "points.npy"
        np.save(pts_file, pts)
        got = {"before": [], "after": [], "ceiling": []}
        for r in range(args.rounds):
            for which, tree in (("before", before), ("after", after)):
                got[which].append(child_round(tree, pts_file, args.storages, args.calls,
                                              not args.no_render, not args.no_sample, tmp,
                                              args.render_filters))
            if not args.no_sample:
                got["ceiling"].append(ceiling_round(libs, pts, args.calls))
            print(f"round {r + 1} of {args.rounds} done", flush=True)
    rows, render_rows = [], []
    def both(part, key, measures):
        return [{m: summary([g[part][key][m] for g in got[which]]) for m in measures}
                for which in ("before", "after")]

    for key in got["after"][0]["sample"]:
        name, st = key.split("/")
        b, a = both("sample", key, ("end_to_end", "kernel"))
        c = (summary([g[name] for g in got["ceiling"]])
             if name in ceiling.FILTERS and got["ceiling"] else None)
        row = dict(filter=name, storage=st, before=b, after=a, ceiling=c,
                   speedup_end_to_end=a["end_to_end"]["median"] / b["end_to_end"]["median"],
                   speedup_kernel=a["kernel"]["median"] / b["kernel"]["median"])
        if c:
            for when, d in (("before", b), ("after", a)):
                row[f"{when}_end_to_end_over_ceiling"] = d["end_to_end"]["median"] / c["median"]
                row[f"{when}_kernel_over_ceiling"] = d["kernel"]["median"] / c["median"]
        rows.append(row)
    for key in got["after"][0]["render"]:
        name, st = key.split("/")
        b, a = both("render", key, ("frame", "kernel"))
        render_rows.append(dict(filter=name, storage=st, before=b, after=a,
                                speedup_frame=a["frame"]["median"] / b["frame"]["median"],
                                speedup_kernel=a["kernel"]["median"] / b["kernel"]["median"]))
    result = dict(benchmark="bench_before_after", **environment(device), started=started,
                  load_average_before=load_before[0], load_average_after=os.getloadavg()[0],
                  before=before_name, after=str(args.after_tree),
                  rounds=args.rounds, calls=args.calls, n_points=args.points,
                  sample_rows=rows, render_rows=render_rows)
    write_results(args.out, result, markdown(result))
    print(markdown(result))
    return 0


def markdown(res: dict) -> str:
    lines = [
        f"Device: {res['device']} (driver {res['driver_version']}); before = {res['before']}, "
        f"after = {res['after']}; started {res['started']}, load average "
        f"{res['load_average_before']:.2f} before, {res['load_average_after']:.2f} after; "
        f"{res['rounds']} alternating rounds (before, after, C ceiling), each the median of "
        f"{res['calls']} calls; {res['n_points']} random points in ML 64^3 x 2 (81^3 CC).",
    ]
    if res["sample_rows"]:
        lines += [
            "",
            "M samples/s; end to end = bcl.sample wall time, kernel = profiling events; C = the "
            "faster C ceiling build, same points, same rounds.",
            "",
            "| filter | storage | end to end before | after | x | kernel before | after | x | C "
            "| before / C (e2e) | after / C (e2e) | after / C (kernel) |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
    for r in res["sample_rows"]:
        b, a, c = r["before"], r["after"], r["ceiling"]
        tail = (f"{c['median']:.1f} | {r['before_end_to_end_over_ceiling']:.2f} | "
                f"{r['after_end_to_end_over_ceiling']:.2f} | {r['after_kernel_over_ceiling']:.2f}"
                if c else "no C version | - | - | -")
        lines.append(
            f"| {r['filter']} | {r['storage']} | {b['end_to_end']['median']:.1f} | "
            f"{a['end_to_end']['median']:.1f} | {r['speedup_end_to_end']:.2f} | "
            f"{b['kernel']['median']:.1f} | {a['kernel']['median']:.1f} | "
            f"{r['speedup_kernel']:.2f} | {tail} |")
    if res["render_rows"]:
        lines += ["", "Render, ML 512^2 (fps; frame = Renderer.frame wall time, kernel = "
                  "profiling events):", "",
                  "| filter | storage | frame before | after | x | kernel before | after | x |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in res["render_rows"]:
            b, a = r["before"], r["after"]
            lines.append(
                f"| {r['filter']} | {r['storage']} | {b['frame']['median']:.2f} | "
                f"{a['frame']['median']:.2f} | {r['speedup_frame']:.2f} | "
                f"{b['kernel']['median']:.2f} | {a['kernel']['median']:.2f} | "
                f"{r['speedup_kernel']:.2f} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""How a frame's cost grows: frame time against volume size, image size and brick size,
drawn whole and in bricks, on one device and on two (its sub-devices by device fission,
bcl.device.split_device). Marschner-Lobb N^3 x 2, box-linear on buffers, the default
camera and each mode's defaults. Three sweeps around a base point (--base-volume,
--base-image): volume sizes, image sizes (each whole and in bricks of a quarter of the
volume's bytes), and device memory budgets (the brick size); at each point every variant
(budget x devices) is timed in turn, rounds interleaved, medians after a warm-up frame (the
build). Writes JSON (default docs/results/bench_cost.json) and a markdown table.

    python tools/bench_cost.py                                   # the full scale (minutes)
    python tools/bench_cost.py --volumes 24,32 --images 16,32 --budgets 40KiB,20KiB \\
        --base-volume 24 --base-image 24 --repeats 1 --out /tmp/cost.json   # seconds
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import bcl
from bcl.device import split_device
from bcl.errors import DeviceError
from bcl.memory import parse_bytes
from benchlib import (
    RESULTS,
    add_device_option,
    bench_devices,
    environment,
    interleaved_rates,
    write_results,
)

BRICK_SHARE = 4   # "in bricks" in the volume and image sweeps: a quarter of the volume's bytes


def volume_bytes(volume) -> int:
    """The float32 samples of both sub-lattices (the skipping grid comes on top)."""
    return sum(p.size for p in volume.planes) * 4


def budget_label(budget: int | str | None) -> str:
    """'whole' without a budget; a number of bytes in KiB or MiB."""
    if budget is None:
        return "whole"
    if isinstance(budget, str):
        return budget
    return f"{budget / 2**20:.3g}MiB" if budget >= 2**20 else f"{budget / 2**10:.3g}KiB"


def time_point(volume, image: int, budgets: list, placements: dict, mode: str,
               repeats: int) -> list[dict]:
    """One row per (budget, devices): ms per frame at `image`^2, variants interleaved."""
    renderers = {(b, name): bcl.Renderer(volume, "box-linear", mode=mode, storage="buffer",
                                         device_memory=b, **placement)
                 for b in budgets for name, placement in placements.items()}
    size = (image, image)
    rates = interleaved_rates({key: (lambda r=r: r.frame(None, size))
                               for key, r in renderers.items()}, repeats)
    rows = []
    for (b, name), r in renderers.items():
        rows.append(dict(n=volume.shape[0], image=image, budget=budget_label(b),
                         bricks=1 if r.bricks is None else r.bricks.count, devices=name,
                         ms=1000.0 / rates[(b, name)][0]))
        print(rows[-1], flush=True)
    return rows


def markdown(rows: list[dict]) -> str:
    md = ["| sweep | N^3 x 2 | image | budget | bricks | devices | ms per frame |",
          "|---|---|---|---|---|---|---|"]
    md += [f"| {r['sweep']} | {r['n']} | {r['image']}^2 | {r['budget']} | {r['bricks']} | "
           f"{r['devices']} | {r['ms']:.1f} |" for r in rows]
    return "\n".join(md) + "\n"


def plot_title(result: dict) -> str:
    load = ""
    if "load_before" in result:
        load = (f"; load average {result['load_before'][0]:.1f} before, "
                f"{result['load_after'][0]:.1f} after")
    return (f"{result['mode']}, {result['filter']}, {result['storage']}; "
            f"{result['environment'].get('device', '')}{load}")


def plot(rows: list[dict], title: str, path: Path) -> None:
    """Three panels, one per sweep: ms per frame against the volume's samples per axis, the
    image's side and the bricks a budget makes; a line per variant (whole or in bricks, one
    device or two), log-log where the sweep doubles."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bcl.files.atomic import atomic_file

    sweeps = (("volume", "n", "N (Marschner-Lobb N^3 x 2)"), ("image", "image", "image side"),
              ("brick", "bricks", "bricks (budget)"))
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for ax, (sweep, x, label) in zip(axes, sweeps):
        mine = [r for r in rows if r["sweep"] == sweep]
        lines: dict[str, list] = {}
        for r in mine:
            budget = ("no budget" if r["budget"] == "whole"
                      else f"budget 1/{BRICK_SHARE} of the volume")
            name = f"{budget}, {r['devices']}" if sweep != "brick" else r["devices"]
            lines.setdefault(name, []).append((r[x], r["ms"]))
        for name, points in lines.items():
            points.sort()
            ax.plot(*zip(*points), marker="o", label=name)
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("ms per frame")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=100, bbox_inches="tight")
    plt.close(fig)
    print(f"wrote {path}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--volumes", default="64,128,256,512",
                    help="volume sweep: N of Marschner-Lobb N^3 x 2 (64,128,256,512)")
    ap.add_argument("--images", default="256,512,1024,2048",
                    help="image sweep: image sides in pixels (256,512,1024,2048)")
    ap.add_argument("--budgets", default="64MiB,16MiB,4MiB",
                    help="brick sweep: device memory budgets (64MiB,16MiB,4MiB)")
    ap.add_argument("--base-volume", type=int, default=128,
                    help="N of the image and brick sweeps (128)")
    ap.add_argument("--base-image", type=int, default=512,
                    help="image side of the volume and brick sweeps (512)")
    ap.add_argument("--mode", default="iso", choices=["iso", "dvr", "mip"])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", default=str(RESULTS / "bench_cost.json"))
    ap.add_argument("--plot", metavar="JSON",
                    help="only draw the plot of an earlier run's JSON (beside it, .png)")
    add_device_option(ap)
    args = ap.parse_args(argv)
    if args.plot:
        done = json.loads(Path(args.plot).read_text())
        plot(done["rows"], plot_title(done), Path(args.plot).with_suffix(".png"))
        return 0
    ints = {name: [int(v) for v in getattr(args, name).split(",")]
            for name in ("volumes", "images")}
    budgets = [b.strip() for b in args.budgets.split(",")]
    for b in budgets:
        parse_bytes(b, "--budgets")
    for device, out in bench_devices(args.device, args.out):
        load_before = os.getloadavg()
        rows = sweeps(device, args, ints["volumes"], ints["images"], budgets)
        result = dict(environment=environment(device), mode=args.mode, filter="box-linear",
                      storage="buffer", brick_share=BRICK_SHARE, rows=rows,
                      load_before=load_before, load_after=os.getloadavg())
        write_results(out, result, markdown(rows))
        plot(rows, plot_title(result), Path(out).with_suffix(".png"))
    return 0


def sweeps(device, args, volumes: list[int], images: list[int], budgets: list) -> list:
    """The rows of the three sweeps on `device` and on its two sub-devices."""
    # made once: each (sub-)device builds the program once, at its first warm-up frame
    placements = {"one": dict(device=device)}
    try:
        placements["two sub-devices"] = dict(devices=split_device(device, 2))
    except DeviceError as exc:
        print(f"bench_cost: one device only: {exc}", file=sys.stderr)
    rows = []

    def sweep(name: str, volume, image: int, point_budgets: list) -> None:
        point = time_point(volume, image, point_budgets, placements, args.mode, args.repeats)
        rows.extend(dict(sweep=name, **r) for r in point)

    for n in volumes:
        volume = bcl.datasets.marschner_lobb(n)
        sweep("volume", volume, args.base_image, [None, volume_bytes(volume) // BRICK_SHARE])
    volume = bcl.datasets.marschner_lobb(args.base_volume)
    for image in images:
        sweep("image", volume, image, [None, volume_bytes(volume) // BRICK_SHARE])
    sweep("brick", volume, args.base_image, budgets)
    return rows

if __name__ == "__main__":
    sys.exit(main())

"""`bcl report`: Tables 1 and 2 and the accuracy table, measured on one device (or each)."""
from __future__ import annotations

import argparse
from pathlib import Path

from . import args as shared


def add_parser(sub) -> None:
    p = sub.add_parser(
        "report", help="the paper's Tables 1 and 2 and an accuracy table, measured on this device",
        description="Measure texture lookups and arithmetic per evaluation (Table 1), frames per "
                    "second at the paper's settings (Table 2), errors against the analytic signal "
                    "(values, gradients, images) and what each lattice buys; write report.md, "
                    "report.json, CSV files, plots and frames to DIR.")
    p.add_argument("--datasets", default="ml,stent",
                   help="comma-separated: ml (Marschner-Lobb 64^3 x 2), stent (the CT in data/), "
                        "or PATH[:ISO] of a BCC file (ml,stent)")
    p.add_argument("--filters", default="all", help="all, or comma-separated filter names (all)")
    p.add_argument(
        "--size",
        type=shared.size,
        default=None,
        help="WIDTHxHEIGHT (512x512; 128x128 with --quick)",
    )
    p.add_argument(
        "--frames", type=int, default=None, help="timed frames per cell (5; 2 with --quick)"
    )
    p.add_argument(
        "--points", type=int, default=1_000_000, help="random points for the accuracy (1,000,000)"
    )
    p.add_argument(
        "--storage",
        default="auto",
        help="auto, image, buffer or a comma-separated list, e.g. image,buffer (auto)",
    )
    shared.add_device(p)
    p.add_argument(
        "--all-devices", action="store_true", help="report on every device, one sub-folder each"
    )
    p.add_argument("--out", default="bcl-report", help="output folder (bcl-report)")
    p.add_argument(
        "--quick", action="store_true",
        help="128x128 frames, 2 per cell, a smaller lattice sweep: minutes once every "
             "filter's programs are in PoCL's cache (the first run compiles them: about "
             "20 minutes on a 2-core CPU)")
    shared.add_progress(p)
    p.set_defaults(func=run)


def _slug(text: str) -> str:
    return "-".join("".join(c if c.isalnum() else " " for c in text.lower()).split())[:80]


def run(args: argparse.Namespace) -> int:
    from ..device import Device, list_devices
    from ..report.files import check_output_dir, write_report
    from ..report.measure import QUICK, Settings, load_datasets, measure, parse_filters

    filters = parse_filters(args.filters)
    quick = QUICK if args.quick else {}
    settings = Settings(
        size=args.size or quick.get("size", (512, 512)),
        frames=quick.get("frames", 5) if args.frames is None else args.frames,
        points=args.points,
        storages=tuple(args.storage.split(",")),
        quick=args.quick,
    )
    sets = load_datasets(args.datasets)
    out = check_output_dir(args.out)
    if args.all_devices:
        targets = [(Device(d), out / _slug(f"{d.platform.name} {d.name}")) for d in list_devices()]
    else:
        targets = [(shared.device(args), out)]
    for device, folder in targets:
        result = measure(device, sets, filters, settings, shared.show_progress(args))
        check_output_dir(folder)
        write_report(result, folder)
        print(
            f"{device.name}: wrote {Path(folder) / 'report.md'}"
            + ("" if result.data["complete"] else " (interrupted: what was finished)")
        )
        if result.data["interrupted"]:
            return 130
    return 0

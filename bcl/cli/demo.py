"""`bcl demo`: each filter's error and throughput on Marschner-Lobb 64^3 x 2."""
from __future__ import annotations

import argparse

from . import args as shared


def add_parser(sub) -> None:
    p = sub.add_parser("demo", help="Marschner-Lobb at 64^3 x 2: each filter's error and speed")
    p.add_argument("--n", type=int, default=64, help="samples per axis of each sub-lattice (64)")
    p.add_argument("--points", type=int, default=1_000_000, help="random points (1,000,000)")
    shared.add_storage(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..report.demo import main

    if args.points < 1 or args.n < 2:
        raise ValueError(f"bcl demo needs --points >= 1 and --n >= 2, got --points "
                         f"{args.points} --n {args.n}")
    return main(args.n, args.points, args.storage)

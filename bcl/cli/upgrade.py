"""`bcl upgrade`: rewrite an older BCC file as the current version, in place, atomically."""
from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    p = sub.add_parser(
        "upgrade",
        help="rewrite an older BCC file (version 1) as the current version, in place",
        description="Rewrite a BCC file bcl wrote in an older version as the current one "
        "(version 2: each sub-lattice an OME-NGFF 0.5 image, so OME-Zarr tools open it). "
        "Every sample and root attribute is kept. The new file is written beside FILE and "
        "takes its name only once complete; until then FILE is untouched. Anything that is "
        "not a BCC file is refused.",
    )
    p.add_argument("file", help="the BCC file (a .bcc.zarr folder) to upgrade")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..files.lattice_file.layout import VERSION
    from ..files.upgrade import upgrade

    if upgrade(args.file):
        print(f"upgraded {args.file} to version {VERSION}")
    else:
        print(f"{args.file} is already version {VERSION}; nothing to do")
    return 0

"""`bcl view`: serve an interactive viewer of a volume (or the embedded Marschner-Lobb) on a
local web page (bcl/viewer/, docs/viewer.md)."""
from __future__ import annotations

import argparse
import os
import sys

from . import args as shared


def add_parser(sub) -> None:
    p = sub.add_parser("view", help="serve an interactive viewer in the browser (bcl[viewer])",
                       description="Serve an interactive viewer of VOLUME on a local web page "
                                   "until Ctrl-C (docs/viewer.md).")
    p.add_argument("volume", nargs="?",
                   help="a BCC volume file, or a CC scan bcl convert reads (converted in "
                        "memory first, with a progress bar); default: Marschner-Lobb 64^3 x 2")
    p.add_argument("--port", type=int, default=8000, help="port (8000); 0 picks a free one")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (127.0.0.1); any other serves whoever reaches "
                        "it and has the printed URL's token, over unencrypted http")
    p.add_argument("--max-connections", type=int, metavar="N",
                   help="connections served at once, the others refused (default: 64, or a "
                        "quarter of the open-file limit if less)")
    p.add_argument("--snapshots", metavar="FOLDER",
                   help="let the page's snapshot button write PNG + camera JSON here (off)")
    p.add_argument("--no-prebuild", action="store_true",
                   help="do not build every filter's and mode's program in the background at "
                        "start (a switch then builds its program: seconds)")
    p.add_argument("--open", action="store_true", help="open the page in the system browser")
    p.add_argument("--fps", type=float, default=30.0,
                   help="frame budget while dragging (30): each preview's size and step are "
                        "chosen from the last previews' measured cost to render this many "
                        "frames per second")
    shared.add_level(p, "show")
    shared.add_modality(p, "for the presets offered (a file's recorded one is replaced)")
    shared.add_storage(p)
    shared.add_device(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    try:
        from ..viewer.budget import check_fps
        from ..viewer.connections import check_cap
        from ..viewer.core import Viewer
        from ..viewer.server import serve
    except ImportError as exc:   # aiohttp missing: say which extra brings it
        raise ValueError(f"bcl view needs the viewer extra (pip install 'bcl[viewer]'): "
                         f"{exc}") from None
    if not 0 <= args.port <= 65535:
        raise ValueError(f"--port must be in [0, 65535], got {args.port}")
    check_fps(args.fps)
    if args.max_connections is not None:
        check_cap(args.max_connections)
    if args.snapshots and not os.path.isdir(args.snapshots):
        raise ValueError(f"--snapshots: no such folder {args.snapshots}")
    volume, label = read_volume(args)
    viewer = Viewer(volume, device=shared.device(args), storage=args.storage, label=label,
                    fps=args.fps, coarse=read_coarse(args, volume))
    try:
        serve(viewer, args.host, args.port, open_browser=args.open, snapshots=args.snapshots,
              max_connections=args.max_connections, prebuild=not args.no_prebuild)
    except KeyboardInterrupt:
        print("bcl view: stopped", file=sys.stderr)
    return 0


def read_coarse(args: argparse.Namespace, volume) -> object:
    """The BCC file's pyramid level after the one shown, for previews the frame budget finds
    too slow at full resolution; None where the file has no such level (or is no file)."""
    if not args.volume:
        return None
    from ..files.lattice_file.metadata import is_bcl_file, open_file
    from ..files.lattice_file.read import load

    if not is_bcl_file(args.volume) or len(open_file(args.volume).levels) <= args.level + 1:
        return None
    coarse = load(args.volume, level=args.level + 1)
    coarse.modality = volume.modality
    return coarse


def read_volume(args: argparse.Namespace) -> tuple:
    """(volume, label): the BCC file, the scan converted in memory, or Marschner-Lobb; read
    before the server starts, so a bad file is a one-line error. `--modality` says what
    the volume is, which picks the presets the page offers."""
    if args.volume:
        from ..conversion.pipeline import scan_volume
        from ..files.lattice_file.metadata import is_bcl_file
        from ..files.lattice_file.read import load

        if is_bcl_file(args.volume):
            volume = load(args.volume, level=args.level)
        elif args.level:
            raise ValueError(f"--level reads a pyramid level of a BCC file; {args.volume} is a "
                             f"scan (bcl convert --levels N makes a file with a pyramid)")
        else:   # a scan: converted in memory (a progress bar once it is read)
            volume = scan_volume(args.volume, progress=True)
        label = args.volume + (f" (level {args.level})" if args.level else "")
    elif args.level:
        raise shared.level_without_file()
    else:
        from ..lattice import datasets

        volume, label = datasets.marschner_lobb(64), "Marschner-Lobb 64^3 x 2"
    if args.modality:
        volume.modality = args.modality
    return volume, label

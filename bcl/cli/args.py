"""Argument types and groups that several commands share, written once."""
from __future__ import annotations

import argparse
import sys


def size(text: str) -> tuple[int, int]:
    """WIDTHxHEIGHT, e.g. 512x512."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"size must be WIDTHxHEIGHT, e.g. 512x512, got {text!r}") from None
    return w, h


def triple(text: str) -> tuple[float, float, float]:
    """X,Y,Z (or XxYxZ): three numbers."""
    try:
        vals = tuple(float(v) for v in text.replace("x", ",").split(","))
    except ValueError:
        vals = ()
    if len(vals) != 3:
        raise argparse.ArgumentTypeError(f"expected three numbers X,Y,Z, got {text!r}")
    return vals  # type: ignore[return-value]


def shape(text: str) -> tuple[int, int, int]:
    """XxYxZ: three positive integers."""
    vals = triple(text)
    if any(v != int(v) or v < 1 for v in vals):
        raise argparse.ArgumentTypeError(
            f"shape must be three positive integers XxYxZ, got {text!r}"
        )
    return tuple(int(v) for v in vals)  # type: ignore[return-value]


def add_either(parser: argparse.ArgumentParser, on: str, off: str, dest: str,
               help: str) -> None:
    """Two exclusive flags for one yes / no / unset (None: decide later) option."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(on, dest=dest, action="store_true", default=None, help=help)
    group.add_argument(off, dest=dest, action="store_false")


def add_progress(parser: argparse.ArgumentParser) -> None:
    """--progress / --no-progress; `show_progress(args)` reads it."""
    add_either(parser, "--progress", "--no-progress", "progress",
               "show a progress bar (default: when stderr is a terminal)")


def show_progress(args: argparse.Namespace) -> bool:
    return args.progress if args.progress is not None else sys.stderr.isatty()


def add_storage(parser: argparse.ArgumentParser) -> None:
    """--storage auto|image|buffer."""
    from ..kernels.storage import STORAGES

    parser.add_argument(
        "--storage",
        choices=["auto", *STORAGES],
        default="auto",
        help="how the volume sits on the device: auto (images on GPUs, buffers "
        "elsewhere), image or buffer (auto)",
    )


def add_device(parser: argparse.ArgumentParser) -> None:
    """--device NAME (a 'platform / device' substring or P:D indices)."""
    parser.add_argument(
        "--device",
        help="device name substring or P:D indices "
        "(default: BCL_DEVICE, PYOPENCL_CTX, the first GPU, any)",
    )


def device(args: argparse.Namespace):
    """The device --device names, or the default device."""
    from ..device import default_device, select_device

    return select_device(args.device) if getattr(args, "device", None) else default_device()

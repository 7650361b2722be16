"""`bcl`: the parser, dispatch to the command modules, and the one-line error convention
(exit 2 with `bcl: error: ...` for bad input, 130 on Ctrl-C)."""
from __future__ import annotations

import argparse
import os
import sys
import warnings

from ..errors import DeviceError
from . import convert, demo, info, render, report, upgrade, view

COMMANDS = (info, report, demo, render, convert, upgrade, view)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="bcl", description="BCC-lattice volume reconstruction in OpenCL"
    )
    sub = p.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return p


def _one_line(message, category, filename, lineno, line=None) -> str:
    return f"bcl: warning: {' '.join(str(message).split())}\n"


def main(argv: list[str] | None = None) -> int:
    """Run one command. The command modules import their heavy dependencies (OpenCL, zarr,
    dask) inside `run`, so Ctrl-C while they load is caught here too."""
    warnings.formatwarning = _one_line   # a warning is one `bcl: warning:` line, as errors
    try:
        args = parser().parse_args(argv)
        return args.func(args)
    except BrokenPipeError:   # `bcl info | head`: the reader of stdout left; nothing to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (DeviceError, ValueError, TypeError, OSError) as exc:
        print(f"bcl: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("bcl: interrupted; no output was left behind", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

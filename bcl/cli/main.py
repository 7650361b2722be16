"""`bcl`: the parser, dispatch to the command modules, and the one-line error convention
(exit 2 with `bcl: error: ...` for bad input, 130 on Ctrl-C)."""
from __future__ import annotations

import argparse
import os
import select
import sys
import warnings

from ..errors import DeviceError
from ..files import atomic
from . import convert, demo, info, render, report, upgrade, view
from .args import Parser

COMMANDS = (info, report, demo, render, convert, upgrade, view)


def parser() -> argparse.ArgumentParser:
    p = Parser(
        prog="bcl", description="BCC-lattice volume reconstruction in OpenCL"
    )
    sub = p.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return p


PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))   # bcl/
_python_format = warnings.formatwarning


def _one_line(message, category, filename, lineno, line=None) -> str:
    """bcl's own warnings as one `bcl: warning:` line, as its errors; others as Python says."""
    if issubclass(category, UserWarning) and os.path.abspath(filename).startswith(PACKAGE):
        return f"bcl: warning: {' '.join(str(message).split())}\n"
    return _python_format(message, category, filename, lineno, line)


def _error(exc: BaseException) -> int:
    """The one-line error convention: `bcl: error: ...` on stderr, exit status 2."""
    print(f"bcl: error: {' '.join(str(exc).split())}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    """Run one command. The command modules import their heavy dependencies (OpenCL, zarr,
    dask) inside `run`, so Ctrl-C while they load is caught here too. Output is flushed
    here, so a reader that left (`bcl info | head`) is seen as SIGPIPE's 141, quietly."""
    before, warnings.formatwarning = warnings.formatwarning, _one_line
    atomic.placed.clear()
    try:
        args = parser().parse_args(argv)
        code = args.func(args)
        sys.stdout.flush()
        return code
    except BrokenPipeError as exc:
        if not _stdout_broken():   # another pipe or socket: an error like any other
            return _error(exc)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())   # no error at exit
        return 141
    except (DeviceError, ValueError, TypeError, OSError) as exc:
        return _error(exc)
    except KeyboardInterrupt:
        print(_interrupted(atomic.placed), file=sys.stderr)
        return 130
    finally:
        warnings.formatwarning = before


def _interrupted(written: atomic.Placed) -> str:
    """The line of a Ctrl-C: what was written whole before it, or that nothing was left (a
    Ctrl-C during a rename is deferred until it ends, files/atomic.py)."""
    if not written.count:
        return "bcl: interrupted; no output was left behind"
    names = ", ".join(str(p) for p in written.last)
    more = f" ({written.count} in all)" if written.count > len(written.last) else ""
    return f"bcl: interrupted; written whole before it: {names}{more}"


def _stdout_broken() -> bool:
    """Whether the broken pipe is stdout's (not a socket's or a child's): a pipe whose reader
    has gone polls as an error. (Flushing again does not tell: a failed flush may drop what
    it could not write, and the next one succeeds.)"""
    try:
        poll = select.poll()
        poll.register(sys.stdout.fileno(), select.POLLOUT)
        if any(events & select.POLLERR for _, events in poll.poll(0)):
            return True
        sys.stdout.flush()
    except BrokenPipeError:
        return True
    except (OSError, ValueError, AttributeError):   # no stdout, or not a file
        return False
    return False


if __name__ == "__main__":
    sys.exit(main())

"""A cap on the server's open connections, below the process's open-file limit: past the
limit, accept() fails for everyone (and asyncio logs each failure), so the extra clients
are answered 503 with a reason and closed at once instead, and the server keeps room for
the files and the OpenCL driver it also needs."""
from __future__ import annotations

import asyncio
import errno
import resource
import sys
import time
from collections.abc import Callable

MAX_DEFAULT = 64
REFUSED_LINGER_S = 2.0   # how long a refused client may keep its socket before it is cut
WARN_EVERY_S = 10.0


def open_file_limit() -> int:
    soft, _ = resource.getrlimit(resource.RLIMIT_NOFILE)
    return 2**20 if soft == resource.RLIM_INFINITY else soft


def default_cap() -> int:
    """At most 64 connections, and a quarter of the open-file limit."""
    return max(1, min(MAX_DEFAULT, open_file_limit() // 4))


def check_cap(cap: int) -> int:
    """`cap` if it leaves half the open-file limit for everything else, else ValueError."""
    most = max(1, open_file_limit() // 2)
    if not 1 <= cap <= most:
        raise ValueError(f"--max-connections must be in [1, {most}] (half the open-file "
                         f"limit, ulimit -n: {open_file_limit()}), got {cap}")
    return cap


class _Counted(asyncio.Protocol):
    """The server's protocol for one connection, passed through, counted while it lives."""

    def __init__(self, inner: asyncio.Protocol, cap: Capped) -> None:
        self.inner, self.cap = inner, cap

    def connection_made(self, transport) -> None:
        self.inner.connection_made(transport)

    def data_received(self, data: bytes) -> None:
        self.inner.data_received(data)

    def eof_received(self) -> bool | None:
        return self.inner.eof_received()

    def pause_writing(self) -> None:
        self.inner.pause_writing()

    def resume_writing(self) -> None:
        self.inner.resume_writing()

    def connection_lost(self, exc: Exception | None) -> None:
        self.cap.open -= 1
        self.inner.connection_lost(exc)


class _Refused(asyncio.Protocol):
    """A connection over the cap: a 503 with the reason, then closed (cut after a short
    linger if the client does not close its side)."""

    def __init__(self, response: bytes) -> None:
        self.response, self.timer = response, None

    def connection_made(self, transport) -> None:
        transport.write(self.response)
        if transport.can_write_eof():
            transport.write_eof()   # the client reads the answer, then closes
        self.timer = asyncio.get_running_loop().call_later(REFUSED_LINGER_S, transport.abort)

    def data_received(self, data: bytes) -> None:
        """The request is not read: the answer is the same whatever it says."""

    def connection_lost(self, exc: Exception | None) -> None:
        if self.timer is not None:
            self.timer.cancel()


class Capped:
    """A protocol factory (what loop.create_server takes) that lets through at most `limit`
    connections of `factory` at once and refuses the others."""

    def __init__(self, factory: Callable[[], asyncio.Protocol], limit: int) -> None:
        self.factory, self.limit, self.open = factory, limit, 0
        text = (f"bcl view: too many connections (at most {limit} at once, "
                f"--max-connections); close other tabs or try again later\n").encode()
        self.response = (b"HTTP/1.1 503 Service Unavailable\r\nContent-Type: text/plain; "
                         b"charset=utf-8\r\nConnection: close\r\nRetry-After: 5\r\n"
                         b"Content-Length: %d\r\n\r\n%s" % (len(text), text))

    def __call__(self) -> asyncio.Protocol:
        if self.open >= self.limit:
            return _Refused(self.response)
        self.open += 1
        return _Counted(self.factory(), self)


def quiet_fd_exhaustion(loop: asyncio.AbstractEventLoop) -> None:
    """Where a burst still runs out of descriptors, asyncio logs a traceback per failed
    accept() (hundreds a second, which can fill a pipe and stall the server): one warning
    line every 10 s instead; asyncio retries the accept by itself."""
    last = -WARN_EVERY_S

    def handle(loop: asyncio.AbstractEventLoop, context: dict) -> None:
        nonlocal last
        exc = context.get("exception")
        if not (isinstance(exc, OSError) and exc.errno in (errno.EMFILE, errno.ENFILE)):
            loop.default_exception_handler(context)
        elif time.monotonic() - last >= WARN_EVERY_S:
            last = time.monotonic()
            print(f"bcl view: warning: out of file descriptors (ulimit -n: "
                  f"{open_file_limit()}); new connections wait", file=sys.stderr, flush=True)
    loop.set_exception_handler(handle)

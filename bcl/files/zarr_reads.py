"""Reads zarr still has in flight after one of them failed. zarr 3 reads a slab's chunks as
concurrent tasks on its own I/O thread's event loop; when one chunk does not decode, the
error reaches bcl while its siblings are still running, and at exit asyncio reported each
of them (`Future exception was never retrieved`, `Task was destroyed but it is pending!`),
up to 200 lines after bcl's one error line. `settle` waits for them and takes their
errors, so the one line stays one.
"""
from __future__ import annotations

import asyncio
import time

SETTLE_S = 5.0   # a slab's remaining chunk reads take milliseconds; never wait longer


async def _settle_all(deadline: float) -> None:
    me = asyncio.current_task()
    while time.monotonic() < deadline:
        tasks = [t for t in asyncio.all_tasks() if t is not me and not t.done()]
        if tasks:
            await asyncio.wait(tasks, timeout=max(0.0, deadline - time.monotonic()))
        for t in asyncio.all_tasks():
            if t.done() and not t.cancelled():
                t.exception()    # taken: asyncio no longer reports it as never retrieved
        if not tasks:
            return


def settle(timeout: float = SETTLE_S) -> None:
    """Wait (at most `timeout` seconds) until zarr's I/O loop has no read in flight, taking
    the errors of those that failed. Does nothing where zarr has no loop running."""
    try:
        from zarr.core import sync
    except ImportError:   # another zarr: nothing known to settle
        return
    loop = sync.loop[0]
    if loop is None or not loop.is_running() or loop.is_closed():
        return
    future = asyncio.run_coroutine_threadsafe(_settle_all(time.monotonic() + timeout), loop)
    try:
        future.result(timeout + 1.0)
    except Exception:  # noqa: BLE001 - settling is best effort; the caller's error stands
        future.cancel()

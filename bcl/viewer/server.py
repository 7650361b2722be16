"""The web viewer: aiohttp serves the page, its script and one WebSocket per tab; each tab is
a `core.Session`. Renders run on one worker thread (the device's queue is shared), so the
event loop keeps reading messages while a frame renders, and newest-wins holds per tab. A big
frame is rendered in tiles, each one job on that thread, so the tabs' tiles take turns (the
thread's queue is first come, first served) and a tab that left, or sent newer input, stops
its frame at the next tile.
"""
from __future__ import annotations

import asyncio
import contextlib
import errno
import ipaddress
import os
import shutil
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pyopencl as cl
from aiohttp import WSCloseCode, WSMsgType, web

from ..errors import DeviceError
from ..rendering.tiles import advance
from .access import Access, guard, open_privately
from .connections import Capped, default_cap, quiet_fd_exhaustion
from .core import Session, Viewer
from .messages import MAX_TF_BYTES, MAX_WS_MESSAGE_BYTES, BadMessage, Message, parse
from .pixels import check_encoding, jpeg_available
from .snapshot import snapshot_into

STATIC = Path(__file__).with_name("static")
VIEWER = web.AppKey("viewer", Viewer)
POOL = web.AppKey("pool", ThreadPoolExecutor)
BUILD_POLL_S = 0.25   # how often a tab's task looks for finished background builds
# how often a frame waiting for a background build of its filter looks for its end: off the
# render thread, so other tabs render meanwhile (builds.py)
BUILT_POLL_S = 0.02
SOCKETS = web.AppKey("sockets", set)
SNAPSHOTS = web.AppKey("snapshots", object)   # the folder snapshots go to, or None: refused
ACCESS = web.AppKey("access", Access)


class _Socket(web.WebSocketResponse):
    """aiohttp's WebSocket, bounded to the largest message the protocol takes; a message
    over that bound cannot be skipped (its bytes would have to be read), so aiohttp closes
    the socket (1009) and this says why in the close frame (the page shows it)."""

    TOO_BIG = (f"a message over {MAX_WS_MESSAGE_BYTES} bytes, the most bcl view takes "
               f"(a transfer function file: {MAX_TF_BYTES // 1024} KiB)").encode()

    def __init__(self) -> None:
        # no permessage-deflate: frames are raw pixels (or a JPEG) of up to megabytes, which
        # zlib would compress on a thread and the browser inflate, each frame (measured on
        # the chest CT, from the send of a 512^2 frame to the page's handler: 21.5 ms,
        # against 14.9 ms without: docs/results/bench_viewer_ct_before.json, _ct.json)
        super().__init__(max_msg_size=MAX_WS_MESSAGE_BYTES, heartbeat=30, compress=False)

    async def close(self, *, code: int = WSCloseCode.OK, message: bytes = b"",
                    drain: bool = True) -> bool:
        if code == WSCloseCode.MESSAGE_TOO_BIG and not message:
            message = self.TOO_BIG
        return await super().close(code=code, message=message, drain=drain)


async def _index(request: web.Request) -> web.FileResponse:
    return web.FileResponse(STATIC / "index.html")


async def _no_icon(request: web.Request) -> web.Response:
    return web.Response(status=204)


async def _render_loop(ws: web.WebSocketResponse, session: Session, wake: asyncio.Event,
                       viewer: Viewer, pool: ThreadPoolExecutor) -> None:
    """Render the session's newest request whenever there is one; one frame in flight, one
    tile of it at a time on the pool, abandoned between tiles once the tab has closed or has
    newer input (which is rendered next)."""
    loop = asyncio.get_running_loop()
    while not ws.closed:
        await wake.wait()
        wake.clear()
        request = session.take()
        if request is None:
            continue
        while viewer.building(request.state) and not ws.closed and session.pending is None:
            await asyncio.sleep(BUILT_POLL_S)
        try:
            steps = viewer.render_steps(request)
            done, frame = False, None
            while not done and not ws.closed and session.pending is None:
                done, frame = await loop.run_in_executor(pool, advance, steps, viewer.lock)
        except (ValueError, DeviceError, cl.Error, MemoryError) as exc:
            # a driver's error or a full host memory ends this frame, not the tab's renders
            what = str(exc) if isinstance(exc, ValueError | DeviceError) else (
                f"the device failed this frame ({type(exc).__name__}: {exc})")
            await ws.send_json({"type": "error", "message": " ".join(what.split())})
            continue
        if not done:
            steps.close()   # abandoned between tiles: no step of it is running
            continue
        with contextlib.suppress(ConnectionError):   # the tab went away mid-frame
            await ws.send_bytes(frame.message_to_send())
        if session.refinements:   # the next, sharper frame of the same state
            wake.set()


async def _snapshot(ws: web.WebSocketResponse, session: Session, app: web.Application,
                    msg: Message) -> None:
    """Write the session's view to the snapshot folder, under a name the server picks."""
    folder = app[SNAPSHOTS]
    if folder is None:
        raise BadMessage("snapshots are off; start bcl view with --snapshots FOLDER")
    state, loop, viewer = session.state, asyncio.get_running_loop(), app[VIEWER]
    try:
        # one tile per pool job, as frames are, so a big snapshot takes turns with other
        # tabs' tiles instead of holding the one render thread for its whole frame,
        # after the background build of its filter, if one is in progress
        while viewer.building(state):
            await asyncio.sleep(BUILT_POLL_S)
        # made on the pool too: it may build a renderer
        steps = await loop.run_in_executor(app[POOL], viewer.frame_steps, state, state.size)
        done, rgba = False, None
        while not done:
            done, rgba = await loop.run_in_executor(app[POOL], advance, steps, viewer.lock)
        image, meta = await loop.run_in_executor(
            app[POOL], lambda: snapshot_into(viewer, state, folder, rgba))
    except (ValueError, OSError, DeviceError) as exc:
        raise BadMessage(f"snapshot failed: {exc}") from None
    await ws.send_json({"type": "snapshot", "id": msg.id, "image": str(image),
                        "camera": str(meta)})


async def _build_news(ws: web.WebSocketResponse, viewer: Viewer) -> None:
    """Tell the tab of each finished background build until none is left (Builds)."""
    seen = viewer.builds.version
    while viewer.builds.waiting:
        await asyncio.sleep(BUILD_POLL_S)
        if viewer.builds.version != seen:
            seen = viewer.builds.version
            await ws.send_json(viewer.builds.to_json())
    if viewer.builds.version != seen:
        await ws.send_json(viewer.builds.to_json())


def frame_encoding(asked: str | None, peer: str | None) -> str:
    """The encoding of a tab's frames: what its page URL asks (`frames=rgba8|jpeg`, e.g.
    jpeg through an ssh tunnel, whose far end is loopback here), else raw RGBA8 for a
    loopback peer and JPEG for one across a network (pixels.py: 1 MiB against ~30 KiB a
    512^2 frame; raw where simplejpeg is not installed). ValueError for an unknown name."""
    if asked is not None:
        return check_encoding(asked)
    local = peer is not None and is_loopback(peer)
    return "jpeg" if not local and jpeg_available() else "rgba8"


async def _socket(request: web.Request) -> web.StreamResponse:
    viewer, pool = request.app[VIEWER], request.app[POOL]
    try:
        encoding = frame_encoding(request.query.get("frames"), request.remote)
    except ValueError as exc:
        return web.Response(status=400, text=f"bcl view: {exc}\n")
    ws = _Socket()
    await ws.prepare(request)
    request.app[SOCKETS].add(ws)
    session, wake = viewer.session(), asyncio.Event()
    session.encoding = encoding
    renderer = asyncio.create_task(_render_loop(ws, session, wake, viewer, pool))
    news = None
    try:
        await ws.send_json({**viewer.info(), "snapshots": request.app[SNAPSHOTS] is not None})
        news = asyncio.create_task(_build_news(ws, viewer))
        async for raw in ws:
            if raw.type not in (WSMsgType.TEXT, WSMsgType.BINARY):
                break
            msg = None
            try:
                msg = parse(raw.data)
                if msg.type == "snapshot":
                    await _snapshot(ws, session, request.app, msg)
                    continue
                answer = session.handle(msg)
                if answer is not None:   # answered without a frame (save_tf)
                    await ws.send_json(answer)
                    continue
            except BadMessage as exc:
                await ws.send_json(session.refusal(exc, msg))
                continue
            wake.set()
    finally:
        request.app[SOCKETS].discard(ws)
        for task in (renderer, news):
            if task is not None:
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError, ConnectionResetError):
                    await task
    return ws


async def _close_sockets(app: web.Application) -> None:
    for ws in list(app[SOCKETS]):
        await ws.close(code=1001, message=b"server shutting down")


def make_app(viewer: Viewer, snapshots: str | os.PathLike | None = None,
             access: Access | None = None) -> web.Application:
    """The application: GET / (the page), /static/ (its script), /ws (the WebSocket);
    `snapshots`: the folder the page's snapshot button writes to (None: no snapshots);
    `access`: the Host names and token requests need (default: loopback, a fresh token)."""
    access = access or Access.for_host("127.0.0.1")
    app = web.Application(middlewares=[guard(access)])
    app[ACCESS] = access
    app[VIEWER] = viewer
    app[SNAPSHOTS] = None if snapshots is None else Path(snapshots)
    app[POOL] = ThreadPoolExecutor(1, thread_name_prefix="bcl-render")
    app[SOCKETS] = set()
    app.router.add_get("/", _index)
    app.router.add_get("/ws", _socket)
    app.router.add_get("/favicon.ico", _no_icon)
    app.router.add_static("/static/", STATIC)
    app.on_shutdown.append(_close_sockets)

    async def stop_pool(app: web.Application) -> None:
        app[POOL].shutdown(wait=True, cancel_futures=True)
    app.on_cleanup.append(stop_pool)
    return app


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


async def _serve(viewer: Viewer, host: str, port: int, ready: Callable[[str], None],
                 snapshots: str | os.PathLike | None, max_connections: int) -> None:
    access = Access.for_host(host)
    runner = web.AppRunner(make_app(viewer, snapshots, access), handle_signals=False)
    await runner.setup()
    listening, loop = None, asyncio.get_running_loop()
    quiet_fd_exhaustion(loop)
    try:
        try:   # the server's own listener, so that connections over the cap are refused
            listening = await loop.create_server(
                Capped(runner.server, max_connections), host or None, port)
        except OSError as exc:
            why = ("is in use; pick another --port, or --port 0 for a free one"
                   if exc.errno == errno.EADDRINUSE else f"cannot be opened ({exc.strerror})")
            raise OSError(exc.errno, f"port {port} on {host} {why}") from None
        bound = listening.sockets[0].getsockname()[1]
        ready(f"http://{'[' + host + ']' if ':' in host else host}:{bound}/?token={access.token}")
        await asyncio.Event().wait()
    finally:
        if listening is not None:
            listening.close()
        await runner.cleanup()


def serve(viewer: Viewer, host: str = "127.0.0.1", port: int = 8000,
          open_browser: bool = False, snapshots: str | os.PathLike | None = None,
          max_connections: int | None = None, prebuild: bool = True) -> None:
    """Serve until Ctrl-C: print the URL with its token (and a warning when not bound to
    loopback); at most `max_connections` at once (default: `connections.default_cap`);
    `prebuild`: build every filter's and mode's program in the background from the start."""
    if not is_loopback(host):
        print(f"bcl view: warning: serving on {host}: whoever has the URL's token and can "
              f"reach this address can view and drive the viewer; traffic is unencrypted "
              f"(http), so the network can read the token", file=sys.stderr)

    opened: list[Path] = []   # the private folders of --open's forwarding pages

    def ready(url: str) -> None:
        print(f"bcl view: {viewer.label} on {viewer.device.name} at {url} (Ctrl-C stops)",
              flush=True)
        if open_browser:
            opened.append(open_privately(url))
    viewer.builds.start(background=prebuild)
    try:
        asyncio.run(_serve(viewer, host, port, ready, snapshots,
                           max_connections or default_cap()))
    finally:
        # Ctrl-C must not wait on a program PoCL is compiling (tens of seconds for a cubic
        # filter's): builds write nothing, so after a short wait the process leaves without
        # the interpreter's teardown, which could crash inside the compiler's thread.
        stopped = viewer.builds.stop(timeout=3.0)
        for folder in opened:
            shutil.rmtree(folder, ignore_errors=True)
        if not stopped:
            if sys.exc_info()[0] is KeyboardInterrupt:   # what `bcl view` says on Ctrl-C
                print("bcl view: stopped", file=sys.stderr)
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(0)

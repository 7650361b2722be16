"""The web viewer: aiohttp serves the page, its script and one WebSocket per tab; each tab is
a `core.Session`. Renders run on one worker thread (the device's queue is shared), so the
event loop keeps reading messages while a frame renders, and newest-wins holds per tab.
"""
from __future__ import annotations

import asyncio
import contextlib
import errno
import ipaddress
import os
import sys
import webbrowser
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from urllib.parse import urlsplit

from aiohttp import WSMsgType, web

from ..errors import DeviceError
from .core import Session, Viewer
from .messages import MAX_MESSAGE_BYTES, BadMessage, Message, parse
from .snapshot import snapshot_into

STATIC = Path(__file__).with_name("static")
VIEWER = web.AppKey("viewer", Viewer)
POOL = web.AppKey("pool", ThreadPoolExecutor)
SOCKETS = web.AppKey("sockets", set)
SNAPSHOTS = web.AppKey("snapshots", object)   # the folder snapshots go to, or None: refused


async def _index(request: web.Request) -> web.FileResponse:
    return web.FileResponse(STATIC / "index.html")


async def _no_icon(request: web.Request) -> web.Response:
    return web.Response(status=204)


def _same_origin(request: web.Request) -> bool:
    """Browsers send Origin on WebSocket requests: refuse other sites' pages, which could
    otherwise drive a loopback viewer from the user's own browser."""
    origin = request.headers.get("Origin")
    return origin is None or urlsplit(origin).netloc == request.host


async def _render_loop(ws: web.WebSocketResponse, session: Session, wake: asyncio.Event,
                       viewer: Viewer, pool: ThreadPoolExecutor) -> None:
    """Render the session's newest request whenever there is one; one frame in flight."""
    loop = asyncio.get_running_loop()
    while not ws.closed:
        await wake.wait()
        wake.clear()
        request = session.take()
        if request is None:
            continue
        try:
            frame = await loop.run_in_executor(pool, viewer.render, request)
        except (ValueError, DeviceError) as exc:
            await ws.send_json({"type": "error", "message": " ".join(str(exc).split())})
            continue
        with contextlib.suppress(ConnectionError):   # the tab went away mid-frame
            await ws.send_bytes(frame.message())


async def _snapshot(ws: web.WebSocketResponse, session: Session, app: web.Application,
                    msg: Message) -> None:
    """Write the session's view to the snapshot folder, under a name the server picks."""
    folder = app[SNAPSHOTS]
    if folder is None:
        raise BadMessage("snapshots are off; start bcl view with --snapshots FOLDER")
    state, loop = session.state, asyncio.get_running_loop()
    try:
        image, meta = await loop.run_in_executor(
            app[POOL], lambda: snapshot_into(app[VIEWER], state, folder))
    except (ValueError, OSError, DeviceError) as exc:
        raise BadMessage(f"snapshot failed: {exc}") from None
    await ws.send_json({"type": "snapshot", "id": msg.id, "image": str(image),
                        "camera": str(meta)})


async def _socket(request: web.Request) -> web.WebSocketResponse:
    if not _same_origin(request):
        raise web.HTTPForbidden(text="cross-origin WebSocket refused")
    viewer, pool = request.app[VIEWER], request.app[POOL]
    ws = web.WebSocketResponse(max_msg_size=MAX_MESSAGE_BYTES, heartbeat=30)
    await ws.prepare(request)
    request.app[SOCKETS].add(ws)
    session, wake = viewer.session(), asyncio.Event()
    renderer = asyncio.create_task(_render_loop(ws, session, wake, viewer, pool))
    try:
        await ws.send_json({**viewer.info(), "snapshots": request.app[SNAPSHOTS] is not None})
        async for raw in ws:
            if raw.type not in (WSMsgType.TEXT, WSMsgType.BINARY):
                break
            try:
                msg = parse(raw.data)
                if msg.type == "snapshot":
                    await _snapshot(ws, session, request.app, msg)
                    continue
                session.handle(msg)
            except BadMessage as exc:
                await ws.send_json({"type": "error", "message": str(exc)})
                continue
            wake.set()
    finally:
        request.app[SOCKETS].discard(ws)
        renderer.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await renderer
    return ws


async def _close_sockets(app: web.Application) -> None:
    for ws in list(app[SOCKETS]):
        await ws.close(code=1001, message=b"server shutting down")


def make_app(viewer: Viewer, snapshots: str | os.PathLike | None = None) -> web.Application:
    """The application: GET / (the page), /static/ (its script), /ws (the WebSocket);
    `snapshots`: the folder the page's snapshot button writes to (None: no snapshots)."""
    app = web.Application()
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
                 snapshots: str | os.PathLike | None) -> None:
    runner = web.AppRunner(make_app(viewer, snapshots), handle_signals=False)
    await runner.setup()
    try:
        site = web.TCPSite(runner, host, port)
        try:
            await site.start()
        except OSError as exc:
            why = ("is in use; pick another --port, or --port 0 for a free one"
                   if exc.errno == errno.EADDRINUSE else f"cannot be opened ({exc.strerror})")
            raise OSError(exc.errno, f"port {port} on {host} {why}") from None
        bound = runner.addresses[0][1]
        ready(f"http://{'[' + host + ']' if ':' in host else host}:{bound}/")
        await asyncio.Event().wait()
    finally:
        await runner.cleanup()


def serve(viewer: Viewer, host: str = "127.0.0.1", port: int = 8000,
          open_browser: bool = False, snapshots: str | os.PathLike | None = None) -> None:
    """Serve until Ctrl-C: print the URL (and a warning when not bound to loopback)."""
    if not is_loopback(host):
        print(f"bcl view: warning: serving on {host}: anyone who can reach this address can "
              f"view and drive the viewer; frames are served unauthenticated", file=sys.stderr)

    def ready(url: str) -> None:
        print(f"bcl view: {viewer.label} on {viewer.device.name} at {url} (Ctrl-C stops)",
              flush=True)
        if open_browser:
            webbrowser.open(url)
    asyncio.run(_serve(viewer, host, port, ready, snapshots))

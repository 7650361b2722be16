"""`bcl.widget`: the viewer as a Jupyter widget (anywidget). The same core as the web page
(`core.Viewer`, `core.Session`, the protocol's checks) and the same page script
(static/viewer.js), over the kernel's comm instead of a WebSocket: no extra port, no asset
from a CDN. Frames are custom messages, the header as content and the pixels (raw RGBA8, or
JPEG for a kernel across a network) as one binary buffer; a worker thread renders the
newest request, so a burst of slider events costs at most one stale frame, as on the page.
"""
from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import Any

import anywidget
import traitlets

from ..errors import DeviceError
from .core import Session, Viewer
from .messages import BadMessage, parse
from .pixels import check_encoding

STATIC = Path(__file__).with_name("static")


class ViewerWidget(anywidget.AnyWidget):
    """One viewer session in a notebook cell; `bcl.widget` makes one."""

    _esm = (STATIC / "viewer.js").read_text() + "\n" + (STATIC / "widget.js").read_text()
    _css = (STATIC / "viewer.css").read_text()
    _info = traitlets.Dict().tag(sync=True)   # the page's `info` message, read on render

    def __init__(self, viewer: Viewer, frames: str = "rgba8", **kwargs: Any) -> None:
        check_encoding(frames)   # first: a bad name is refused before the widget exists
        super().__init__(**kwargs)
        self.viewer = viewer
        self.session: Session = viewer.session()
        self.session.encoding = frames
        self._info = {**viewer.info(), "snapshots": False}
        self._wake = threading.Event()
        self._lock = threading.Lock()   # the comm's thread hands, the worker takes
        self._closed = False
        self._worker = threading.Thread(target=self._render_loop, daemon=True,
                                         name="bcl-widget-render")
        self._worker.start()
        self.on_msg(self._on_message)

    def _on_message(self, widget: Any, content: Any, buffers: list) -> None:
        """A message from the front end: checked as the server checks WebSocket text
        (`messages.parse`), applied to the session; refusals go back as `error`."""
        msg = None
        try:
            msg = parse(json.dumps(content, allow_nan=True))
            if msg.type == "snapshot":
                raise BadMessage("the widget writes no snapshots; use "
                                 "bcl.viewer.snapshot.write_snapshot(w.viewer, w.session.state, "
                                 "PATH)")
            with self._lock:
                answer = self.session.handle(msg)
        except (BadMessage, TypeError, ValueError) as exc:
            self.send(self.session.refusal(exc, msg))
            return
        if answer is not None:   # answered without a frame (save_tf)
            self.send(answer)
            return
        self._wake.set()

    def _render_loop(self) -> None:
        while not self._closed:
            self._wake.wait()
            self._wake.clear()
            with self._lock:
                request = self.session.take()
            if request is None:
                continue
            try:
                frame = self.viewer.render(request)
            except (ValueError, DeviceError) as exc:
                self.send({"type": "error", "message": " ".join(str(exc).split())})
                continue
            self.send(frame.header, buffers=[frame.pixels])
            if self.session.refinements:   # the next, sharper frame of the same state
                self._wake.set()

    def close(self) -> None:
        """Stop the render thread, then close the widget."""
        self._closed = True
        self._wake.set()
        self.viewer.builds.stop()
        super().close()


def widget(volume: Any, *, device: Any = None, storage: str | None = None,
           label: str = "volume", prebuild: bool = True, frames: str = "rgba8"
           ) -> ViewerWidget:
    """An interactive viewer of `volume` for a notebook cell: the controls of `bcl view`
    (filter, mode, transfer-function preset, window, iso-value, panes), server-rendered;
    `prebuild`: build every filter's and mode's program in the background from the start;
    `frames`: 'rgba8' (raw, for a kernel on the browser's machine) or 'jpeg' (a kernel
    across a network: about 30 KiB a 512^2 frame instead of 1 MiB)."""
    check_encoding(frames)
    viewer = Viewer(volume, device=device, storage=storage, label=label)
    viewer.builds.start(background=prebuild)   # every program, in the background (builds.py)
    return ViewerWidget(viewer, frames)

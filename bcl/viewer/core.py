"""The viewer's core, shared by the web server and the Jupyter widget: one `Viewer` per volume
(its device, its renderers, what it offers), one `Session` per client (its own camera and
settings), and newest-wins rendering: a session holds at most one pending request, which each
new message replaces, so a client that moves faster than frames render never waits for stale
frames. Knows nothing of aiohttp or Jupyter.
"""
from __future__ import annotations

import json
import math
import struct
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from typing import Any

from ..device import Device, resolve
from ..filters.registry import FILTERS, get_filter
from ..lattice.signals import MarschnerLobb
from ..lattice.volume import CCVolume, Volume
from ..rendering.renderer import MAX_STEPS_PER_RAY, Renderer
from .messages import MIN_SIDE, BadMessage, Message
from .orbit import Orbit
from .png import encode_png

# Rendering modes offered. The place for "dvr" and "mip": add them here once Renderer.frame
# takes a mode, and pass `request.state.mode` to it in `Viewer.render`; the page shows the
# mode select as soon as this has more than one entry.
MODES: tuple[str, ...] = ("iso",)
PREVIEW_DIVISOR = 3     # while dragging: a third of the width and height, a ninth of the rays
RENDERER_CACHE = 4      # renderers kept (one program + upload each), least recently used out
ANALYTIC = "analytic"


@dataclass(frozen=True)
class ViewState:
    """Everything one client's frame depends on."""

    filter: str                                   # a registered name, or 'analytic'
    params: tuple[tuple[str, float], ...]         # the filter's parameters that were set
    iso: float                                    # in data units
    step: float | None                            # world units; None: half the smallest spacing
    size: tuple[int, int]                         # (width, height) of a full frame
    orbit: Orbit
    mode: str = MODES[0]

    @property
    def spec(self) -> str:
        """The filter as bcl.Renderer takes it: 'cwb-cubic:lam=0.25'."""
        if self.filter == ANALYTIC:
            if self.params:
                raise ValueError("filter 'analytic' has no parameters")
            return ANALYTIC
        return get_filter(self.filter).with_params(**dict(self.params)).spec

    def to_json(self) -> dict[str, Any]:
        return {"filter": self.filter, "params": dict(self.params), "iso": self.iso,
                "step": self.step, "size": list(self.size), "mode": self.mode,
                "camera": self.orbit.to_json()}


@dataclass(frozen=True)
class Request:
    """One frame to render: a snapshot of a session's state, so rendering needs no lock."""

    state: ViewState
    preview: bool
    id: int | None

    @property
    def size(self) -> tuple[int, int]:
        w, h = self.state.size
        if not self.preview:
            return w, h
        return max(MIN_SIDE, w // PREVIEW_DIVISOR), max(MIN_SIDE, h // PREVIEW_DIVISOR)


@dataclass(frozen=True)
class Frame:
    """A rendered, encoded frame: the header (JSON) and the PNG bytes."""

    header: dict[str, Any]
    png: bytes

    def message(self) -> bytes:
        """The binary WebSocket message: header length (uint32, big-endian), header, PNG."""
        head = json.dumps(self.header).encode()
        return struct.pack(">I", len(head)) + head + self.png


def _filter_names(volume: Volume) -> list[str]:
    """The filters this volume can be rendered with: those of its lattice that accept it (a
    coefficient volume accepts only its own), and 'analytic' where its signal is known."""
    names = []
    for name, f in FILTERS.items():
        try:
            f.check_volume(volume)
        except ValueError:
            continue
        names.append(name)
    if isinstance(volume.signal, MarschnerLobb):
        names.append(ANALYTIC)
    return names


class Viewer:
    """A volume ready to view on one device: the filters it offers and a small cache of
    renderers shared by all sessions. `render` may run on a worker thread; renders are
    serialised by a lock, as they share the device's queue."""

    def __init__(self, volume: Volume, *, device: Device | None = None,
                 storage: str | None = None, label: str = "volume") -> None:
        self.volume, self.label, self.storage = volume, label, storage
        self.device = resolve(device)
        self.filters = _filter_names(volume)
        if not self.filters:
            raise ValueError(f"no registered filter can render {volume!r}")
        self.value_range = tuple(float(v) for v in volume.value_range)
        self._renderers: OrderedDict[str, Renderer] = OrderedDict()
        self.lock = threading.Lock()   # one render at a time: they share the device queue

    def default_state(self) -> ViewState:
        held = self.volume.coefficients_for
        name = (held.split(":")[0] if held else
                "cc-trilinear" if isinstance(self.volume, CCVolume) else "box-linear")
        params = tuple(get_filter(held).values) if held else ()
        lo, hi = self.value_range
        iso = 0.5 if lo <= 0.5 <= hi else 0.5 * (lo + hi)
        return ViewState(name, params, iso, None, (512, 512), Orbit.framing(self.volume.bounds))

    def info(self) -> dict[str, Any]:
        """What a client needs to build its controls (the first message it gets)."""
        def describe(name: str) -> dict[str, Any]:
            if name == ANALYTIC:
                return {"name": name, "summary": "the exact Marschner-Lobb signal (reference)",
                        "params": []}
            f = FILTERS[name]
            return {"name": name, "summary": f.summary,
                    "params": [{"name": p.name, "default": p.default, "low": p.low,
                                "high": p.high, "summary": p.summary} for p in f.params]}
        return {"type": "info", "device": self.device.name, "volume": self.label,
                "value_range": list(self.value_range),
                "default_step": 0.5 * min(self.volume.spacing),
                "filters": [describe(n) for n in self.filters], "modes": list(MODES),
                "state": self.default_state().to_json()}

    def renderer(self, spec: str) -> Renderer:
        """The renderer for filter `spec`, built on first use, least recently used dropped."""
        r = self._renderers.pop(spec, None)
        if r is None:
            r = Renderer(self.volume, spec, device=self.device, storage=self.storage)
        self._renderers[spec] = r
        while len(self._renderers) > RENDERER_CACHE:
            self._renderers.popitem(last=False)
        return r

    def render(self, request: Request) -> Frame:
        """Render and encode one request (ValueError or bcl.DeviceError if it cannot be)."""
        s = request.state
        with self.lock:
            t0 = time.perf_counter()
            renderer = self.renderer(s.spec)
            t1 = time.perf_counter()
            rgba = renderer.frame(s.orbit.camera(), request.size, iso=s.iso, step=s.step)
            t2 = time.perf_counter()
        png = encode_png(rgba, level=1 if request.preview else 6)
        w, h = request.size
        header = {"type": "frame", "id": request.id, "width": w, "height": h,
                  "preview": request.preview, "build_ms": 1e3 * (t1 - t0),
                  "render_ms": 1e3 * (t2 - t1), "encode_ms": 1e3 * (time.perf_counter() - t2),
                  "device": self.device.name, "state": s.to_json()}
        return Frame(header, png)

    def session(self) -> Session:
        return Session(self)


@dataclass
class Session:
    """One client: its state and its one pending request (newest wins)."""

    viewer: Viewer
    state: ViewState = field(init=False)
    pending: Request | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        self.state = self.viewer.default_state()

    def handle(self, msg: Message) -> None:
        """Apply a checked message to the state and replace the pending request with one for
        the new state: a preview while the camera is being moved, else a full frame.
        BadMessage (state unchanged) if it asks for what this volume cannot do."""
        s, f, preview = self.state, msg.fields, False
        if msg.type == "set":
            s = self._set(s, f)
        elif msg.type == "orbit":
            s, preview = replace(s, orbit=s.orbit.drag(f["dx"], f["dy"])), True
        elif msg.type == "pan":
            s, preview = replace(s, orbit=s.orbit.pan(f["dx"], f["dy"], s.size[1])), True
        elif msg.type == "zoom":
            s, preview = replace(s, orbit=s.orbit.zoom(f["delta"])), True
        elif msg.type == "camera":
            s = replace(s, orbit=replace(s.orbit, **f))
        elif msg.type == "reset":
            s = replace(s, orbit=self.viewer.default_state().orbit)
        elif msg.type != "render":
            raise BadMessage(f"{msg.type!r} is not handled by this viewer")
        self.state = s
        self.pending = Request(s, preview, msg.id)

    def _set(self, s: ViewState, f: dict[str, Any]) -> ViewState:
        viewer = self.viewer
        if "filter" in f:
            if f["filter"] not in viewer.filters:
                raise BadMessage(f"unknown filter {f['filter']!r}; this volume offers "
                                 f"{', '.join(viewer.filters)}")
            if f["filter"] != s.filter:
                s = replace(s, filter=f["filter"], params=())
        if "params" in f:
            s = replace(s, params=tuple(sorted({**dict(s.params), **f["params"]}.items())))
            try:
                s.spec   # noqa: B018 -- checks the names and ranges through the registry
            except ValueError as exc:
                raise BadMessage(str(exc)) from None
        if "iso" in f:
            lo, hi = viewer.value_range
            if not lo <= f["iso"] <= hi:
                raise BadMessage(f"iso must be within the data range [{lo:.6g}, {hi:.6g}], "
                                 f"got {f['iso']:g}")
            s = replace(s, iso=f["iso"])
        if "step" in f:
            step = f["step"]
            diagonal = math.dist(*zip(*viewer.volume.bounds))
            if step is not None and diagonal / step > MAX_STEPS_PER_RAY:
                raise BadMessage(f"step {step:g} would take more than {MAX_STEPS_PER_RAY} "
                                 f"steps across the volume")
            s = replace(s, step=step)
        if "size" in f:
            s = replace(s, size=f["size"])
        if "mode" in f:
            if f["mode"] not in MODES:
                raise BadMessage(f"unknown mode {f['mode']!r}; offered: {', '.join(MODES)}")
            s = replace(s, mode=f["mode"])
        return s

    def take(self) -> Request | None:
        """The newest request, if any, and clear it: what to render next."""
        request, self.pending = self.pending, None
        return request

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
from collections.abc import Callable, Generator
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..device import Device, resolve
from ..filters.registry import FILTERS, default_filter, get_filter, reconstructed_range
from ..lattice.signals import MarschnerLobb
from ..lattice.volume import Volume
from ..rendering.camera import Camera
from ..rendering.modes import MODES as RENDERING_MODES
from ..rendering.modes import check_settings, get_mode, gradient_kind
from ..rendering.presets import DEFAULT_ANY, PRESETS, default_name, offered
from ..rendering.renderer import MAX_STEPS_PER_RAY, Renderer, render_filter
from ..rendering.tiles import run_steps
from ..rendering.transfer import TransferFunction
from ..rendering.views import SIDES, VIEWS, view_direction
from .budget import DEFAULT_FPS, FrameBudget
from .builds import Builds, make_renderer
from .controls import controls, declarations, json_value
from .messages import MIN_SIDE, BadMessage, Message, limits
from .orbit import Orbit
from .pixels import ENCODINGS

# Rendering modes offered, every one bcl renders; the page shows a select for them.
MODES: tuple[str, ...] = tuple(RENDERING_MODES)
# the settings ViewState holds in fields of their own, with the viewer's own checks (iso
# within its filter's data range, the step's limits, tf a preset offered, window null: through tf)
OWN_FIELDS = ("iso", "step", "tf", "window")
RENDERER_CACHE = 4      # renderers kept (one program + upload each), least recently used out
ANALYTIC = "analytic"
PANE_COUNTS = (1, 2, 4)  # side by side: 2 panes in a row, 4 in a 2 x 2 grid
# The work one request may ask for, so that no client can make a frame of minutes: samples
# (rays x steps across the volume's diagonal, over every pane and the analytic reference;
# about 6 s on 2 CPU cores), and steps no finer than 1/STEP_FLOOR of the smallest spacing
# (finer ones add time, not detail).
MAX_FRAME_SAMPLES = 2e9
STEP_FLOOR = 64
# The full frame after a gesture, where it is predicted to take longer than REFINE_OVER_MS
# (the viewer's goal for the full frame after release), comes after frames at those of these
# divisors of each side that are sharper than the last preview shown, so that a sharper
# frame shows soon after release and the full one follows. A full frame predicted within
# REFINE_OVER_MS comes at once: frames before it would only delay it (on the chest CT a
# 1/2 refinement of 40-70 ms put a 250 ms full frame past 300 ms).
REFINE_DIVISORS = (4, 2)
REFINE_OVER_MS = 300.0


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
    tf: str = DEFAULT_ANY                         # a preset's name (dvr; mip without window)
    window: tuple[float, float] | None = None     # mip's (level, width); None: through tf
    panes: tuple[str, ...] = ()                   # 2 or 4 filter specs side by side; (): one
    tf_loaded: str | None = None                  # a loaded TF's from_dict JSON; replaces tf
    # the other declared settings that were set (name, value as Renderer.frame takes it),
    # by name; each mode reads its own, the rest take their defaults
    settings: tuple[tuple[str, Any], ...] = ()

    @property
    def pane_size(self) -> tuple[int, int]:
        """The full size of one pane: half the width with 2 panes, half each side with 4."""
        w, h = self.size
        return {0: (w, h), 2: (w // 2, h), 4: (w // 2, h // 2)}[len(self.panes)]

    @property
    def cost_key(self) -> tuple:
        """What a frame's cost per ray-step depends on, as the frame budget tells its
        measurements apart (FrameBudget.record): the filter and its parameters, the mode
        and its other settings (dvr's shading, ...), the step and the panes; not the camera,
        iso-value or transfer function, which change at every frame of a drag."""
        return self.filter, self.params, self.mode, self.settings, self.step, self.panes

    @property
    def spec(self) -> str:
        """The filter as bcl.Renderer takes it: 'cwb-cubic:lam=0.25'."""
        if self.filter == ANALYTIC:
            if self.params:
                raise ValueError("filter 'analytic' has no parameters")
            return ANALYTIC
        return get_filter(self.filter).with_params(**dict(self.params)).spec

    def to_json(self) -> dict[str, Any]:
        """The state as frame headers carry it: its own fields and every setting set."""
        return {**{n: json_value(v) for n, v in self.settings}, "filter": self.filter,
                "params": dict(self.params), "iso": self.iso,
                "step": self.step, "size": list(self.size), "mode": self.mode, "tf": self.tf,
                "window": None if self.window is None else list(self.window),
                "panes": list(self.panes), "camera": self.orbit.to_json(),
                "tf_loaded": self.tf_loaded is not None}


@dataclass(frozen=True)
class Request:
    """One frame to render: a snapshot of a session's state, so rendering needs no lock."""

    state: ViewState
    preview: bool
    id: int | None
    divisor: int = 1         # of each side (previews: chosen by the frame budget)
    step_multiple: int = 1   # of the state's step (previews: chosen by the frame budget)
    level: int = 0           # the pyramid level rendered (1: a preview, `Viewer.levels`)
    encoding: str = "rgba8"  # of the pixels sent (`pixels.ENCODINGS`): the client's
    # when the input it answers was handled (`clock_ms`), so that a frame's header says how
    # long it waited before rendering (tools/bench_viewer.py splits each frame's time so)
    input_at: float = field(default_factory=lambda: clock_ms())

    @property
    def size(self) -> tuple[int, int]:
        """The size of one pane's image: previews at a fraction of each side."""
        w, h = self.state.pane_size
        d = self.divisor
        return (w, h) if d == 1 else (max(MIN_SIDE, w // d), max(MIN_SIDE, h // d))


@dataclass(frozen=True)
class Frame:
    """A rendered frame: the header (JSON; its width and height size the pixels) and the
    pixels in the header's `encoding`: raw 8-bit straight-alpha RGBA (`pixels.rgba8`) or a
    JPEG (`pixels.jpeg`)."""

    header: dict[str, Any]
    pixels: bytes

    def message(self) -> bytes:
        """The binary WebSocket message: header length (uint32, big-endian), header, pixels."""
        head = json.dumps(self.header).encode()
        return struct.pack(">I", len(head)) + head + self.pixels

    def message_to_send(self) -> bytes:
        """`message`, its header's clock stamped with the send time: a transport makes it
        as it sends."""
        self.header["clock"]["sent"] = clock_ms()
        return self.message()


def clock_ms() -> float:
    """Wall-clock milliseconds since the epoch: the clock of the frame headers' `clock`
    times, which a browser on the same machine shares (performance.timeOrigin + now())."""
    return 1e3 * time.time()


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


def pane_spec(viewer: Viewer, spec: str) -> str:
    """A pane's filter, 'NAME' or 'NAME:PARAM=VALUE', checked against what `viewer` offers."""
    if spec.split(":")[0] not in viewer.filters:
        raise BadMessage(f"unknown pane filter {spec!r}; this volume offers "
                         f"{', '.join(viewer.filters)}")
    if spec == ANALYTIC:
        return spec
    try:
        return get_filter(spec).spec
    except ValueError as exc:
        raise BadMessage(f"pane filter {spec!r}: {exc}") from None


def psnr(image: np.ndarray, reference: np.ndarray) -> float | None:
    """PSNR (dB) of a frame's colour against the analytic frame (bcl report's measure:
    scikit-image, both over black, data range 1); None where they are equal."""
    from ..report.accuracy import psnr_db

    value = psnr_db(image, reference)
    return value if math.isfinite(value) else None


class Viewer:
    """A volume ready to view on one device: the filters it offers and a small cache of
    renderers shared by all sessions. `render` may run on a worker thread; renders are
    serialised by a lock, as they share the device's queue."""

    def __init__(self, volume: Volume, *, device: Device | None = None,
                 storage: str | None = None, label: str = "volume",
                 fps: float = DEFAULT_FPS, coarse: Volume | None = None) -> None:
        """`coarse`: the file's next pyramid level, for previews the budget finds the full
        level too slow for (`bcl.load(path, level=1)`)."""
        self.budget = FrameBudget(fps)   # first: a bad budget is refused before any work
        self.volume, self.label, self.storage = volume, label, storage
        self.levels = [volume] if coarse is None else [volume, coarse]
        # the filters the coarse level takes (not 'analytic': it holds a filtered signal)
        self.coarse_filters = set() if coarse is None else {
            n for n in _filter_names(coarse) if n != ANALYTIC}
        self.device = resolve(device)
        self.filters = _filter_names(volume)
        if not self.filters:
            raise ValueError(f"no registered filter can render {volume!r}")
        self.value_range = tuple(float(v) for v in volume.value_range)
        self.presets = offered(volume.modality)   # the presets that fit (HU ones on a CT)
        self._renderers: OrderedDict[tuple[str, str, int], Renderer] = OrderedDict()
        self._tfs: dict[str, TransferFunction] = {}
        self.analytic = isinstance(volume.signal, MarschnerLobb)
        self.lock = threading.Lock()   # one render at a time: they share the device queue
        # one renderer made at a time (the background builds' thread and the render thread):
        # the upload and program caches are not thread-safe, and two threads missing one
        # at once would upload the volume twice and compile one program twice
        self.build_lock = threading.Lock()
        self.builds = Builds(self, MODES)   # started by the server and the widget

    def default_state(self) -> ViewState:
        held = self.volume.coefficients_for
        name = held.split(":")[0] if held else default_filter(self.volume.lattice)
        params = tuple(get_filter(held).values) if held else ()
        stats = self.volume.statistics   # the data's defaults, as bcl render's
        return ViewState(name, params, stats.iso, None, (512, 512),
                         Orbit.framing(self.volume.bounds), tf=default_name(self.volume.modality),
                         window=stats.window)

    @property
    def views_unavailable(self) -> str | None:
        """Why the named views (anterior, left, ...) are not offered, or None: they are."""
        if self.volume.space in SIDES:
            return None
        recorded = ("no orientation" if self.volume.space is None
                    else f"scanner space {self.volume.space!r}")
        return (f"{self.label} records {recorded}, so its anatomical sides are unknown (an LPS "
                f"or RAS space comes from NRRD, NIfTI or DICOM input)")

    def view_orbit(self, name: str, state: ViewState) -> Orbit:
        """The orbit of named view `name` (`bcl.Camera.named`, framed for `state`'s size);
        BadMessage where the volume records no LPS/RAS space or the name is unknown."""
        why = self.views_unavailable
        if why is not None:
            raise BadMessage(f"view {name!r}: {why}")
        if name not in VIEWS:
            raise BadMessage(f"unknown view {name!r}; offered: {', '.join(VIEWS)}")
        w, h = state.pane_size
        camera = Camera.named(self.volume, name, fov=state.orbit.fov, aspect=w / h)
        _, up = view_direction(name, self.volume.space)
        return Orbit.facing(camera, up, state.orbit.home)

    def tf_spec(self, preset: str) -> dict[str, Any]:
        """Preset `preset` in this volume's data units (TransferFunction.from_dict's form)."""
        return PRESETS[preset].spec(self.volume.statistics)

    def tf_json(self, state: ViewState) -> dict[str, Any]:
        """`state`'s transfer function (loaded, else its preset) in from_dict's form."""
        return self.tf_spec(state.tf) if state.tf_loaded is None else json.loads(state.tf_loaded)

    def transfer(self, state: ViewState) -> TransferFunction:
        """`state`'s transfer function; presets kept, loaded ones made on each use (cheap)."""
        if state.tf_loaded is not None:
            return TransferFunction.from_dict(json.loads(state.tf_loaded))
        if state.tf not in self._tfs:
            self._tfs[state.tf] = TransferFunction.from_dict(self.tf_spec(state.tf))
        return self._tfs[state.tf]

    def settings(self, state: ViewState) -> dict[str, Any]:
        """The Renderer.frame keywords of `state`'s mode (but step): those of iso, tf and
        window it has (bcl.rendering.modes: a window, where set, in place of the transfer
        function) and its other settings that were set."""
        own = {s.name for s in get_mode(state.mode).settings}
        out: dict[str, Any] = {n: v for n, v in state.settings if n in own}
        if "iso" in own:
            out["iso"] = state.iso
        if "window" in own and state.window is not None:
            out["window"] = state.window
        elif "tf" in own:
            out["tf"] = self.transfer(state)
        return out

    def check_frame(self, state: ViewState, spec: str | None = None) -> None:
        """ValueError where `state`'s frame with its filter (or `spec`) would be refused:
        the mode's settings together (`check_settings`: a dvr shading 'curvature') and the
        gradient they ask of the filter (`gradient_kind`: curvature shading needs second
        derivatives), so that a `set` is refused before the state changes, not at render."""
        settings = check_settings(state.mode, self.settings(state))
        gradient_kind(settings.get("gradient"),
                      render_filter(self.volume, state.spec if spec is None else spec),
                      settings.get("shading"))

    def renders(self, state: ViewState, spec: str) -> bool:
        """Whether `state` renders with filter `spec` (`check_frame`)."""
        try:
            self.check_frame(state, spec)
        except ValueError:
            return False
        return True

    def frame(self, state: ViewState, size: tuple[int, int], spec: str | None = None):
        """The float RGBA image of `state` (its filter, or `spec`) at `size`; callers hold
        `lock`. What bcl.render gives for the same camera and settings."""
        return run_steps(self.frame_steps(state, size, spec))

    def frame_steps(self, state: ViewState, size: tuple[int, int], spec: str | None = None,
                    level: int = 0) -> Generator[None, None, np.ndarray]:
        """`frame` one tile per step (Renderer.frame_steps), of pyramid `level`."""
        spec = state.spec if spec is None else spec
        renderer = self.renderer(spec, state.mode, level)
        return renderer.frame_steps(state.orbit.camera(), size, step=state.step,
                                    **self.settings(state))

    def iso_range(self, state: ViewState) -> tuple[float, float]:
        """The iso-values with a surface in `state`'s frame: the data range its filter (each
        pane's, together) reconstructs, the samples' range widened by Filter.overshoot, as
        the renderer's value_range."""
        ranges = [reconstructed_range(self.value_range, render_filter(self.volume, spec).overshoot)
                  for spec in state.panes or (state.spec,)]
        return min(lo for lo, _ in ranges), max(hi for _, hi in ranges)

    def default_step(self, level: int = 0) -> float:
        """Renderer.frame's default step for pyramid `level`: half its smallest spacing."""
        return 0.5 * min(self.levels[level].spacing)

    def step(self, state: ViewState, level: int = 0) -> float:
        """`state`'s marching step in world units (`default_step` where None)."""
        return self.default_step(level) if state.step is None else state.step

    def samples(self, state: ViewState) -> float:
        """The most samples a full frame of `state` can take: every pane's rays (and the
        analytic reference's, beside panes) times the steps across the volume's diagonal."""
        w, h = state.pane_size
        frames = max(1, len(state.panes)) + (self.analytic and bool(state.panes))
        diagonal = math.dist(*zip(*self.volume.bounds))
        return frames * w * h * (math.ceil(diagonal / self.step(state)) + 1)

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
                "default_step": self.default_step(),
                "filters": [describe(n) for n in self.filters], "modes": list(MODES),
                "settings": controls(self), "limits": limits(),
                "tf_presets": {n: self.tf_spec(n) for n in self.presets},
                "views": [] if self.views_unavailable else list(VIEWS),
                "views_unavailable": self.views_unavailable,
                "pane_counts": list(PANE_COUNTS), "state": self.default_state().to_json(),
                "builds": self.builds.to_json()}

    def preview_level(self, state: ViewState) -> int:
        """The pyramid level a reduced preview of `state` renders: 1 where the file has it
        and it takes the filter (a single view: panes compare filters at level 0), else 0."""
        return int(not state.panes and state.filter in self.coarse_filters)

    def renderer(self, spec: str, mode: str = "iso", level: int = 0) -> Renderer:
        """The renderer for filter `spec` in `mode` at pyramid `level`, built on first use,
        least recently used dropped."""
        key = (spec, mode, level)
        r = self._renderers.pop(key, None)
        if r is None:
            r = make_renderer(self, spec, mode, level)
        self._renderers[key] = r
        while len(self._renderers) > RENDERER_CACHE:
            self._renderers.popitem(last=False)
        return r

    def render(self, request: Request, cancel: Callable[[], bool] | None = None) -> Frame:
        """Render and encode one request (ValueError or bcl.DeviceError if it cannot be),
        after the background build of a filter it renders, if one is in progress (outside
        the lock: `wait_for_builds`); `cancel` is asked between tiles (True: FrameCancelled)."""
        self.wait_for_builds(request.state)
        return run_steps(self.render_steps(request), cancel, self.lock)

    def built_filters(self, state: ViewState) -> set[str]:
        """The filters whose programs a frame of `state` launches: its own or its panes'
        and, beside panes, the analytic reference's."""
        names = {spec.split(":")[0] for spec in state.panes or (state.spec,)}
        return names | ({ANALYTIC} if state.panes and self.analytic else set())

    def building(self, state: ViewState) -> bool:
        """Whether a background build of a program of `state`'s frame is in progress: its
        frame would compile that build's first launches again, under the render lock."""
        return self.builds.building(self.built_filters(state), state.mode)

    def wait_for_builds(self, state: ViewState) -> None:
        """Return once `building(state)` is not; never call it holding `lock`."""
        self.builds.wait_for(self.built_filters(state), state.mode)

    def render_steps(self, request: Request) -> Generator[None, None, Frame]:
        """`render` one tile per step; the caller holds `lock` for each step (not between
        them, so that other clients' tiles can run there). A frame in tiles counts its
        render_ms from its first tile to its last, other clients' tiles between included."""
        s = request.state
        if request.step_multiple != 1 or request.level:
            s = replace(s, step=self.step(s, request.level) * request.step_multiple)
        started_at = clock_ms()
        t0 = time.perf_counter()
        self.renderer(s.spec, s.mode, request.level)
        t1 = time.perf_counter()
        if s.panes:
            rgba, panes, times = yield from self._panes(s, request.size)
        else:
            rgba = yield from self.frame_steps(s, request.size, level=request.level)
            panes, times = [], {}
        t2 = time.perf_counter()
        rendered_at = clock_ms()
        pixels = ENCODINGS[request.encoding](rgba)
        h, w = rgba.shape[:2]
        pane_build_ms = times.get("build_ms", 0.0)
        reference_ms = times.get("reference_ms", 0.0)
        render_ms = 1e3 * (t2 - t1) - pane_build_ms - reference_ms
        # every frame, full ones too (the budget's fit of its fixed part needs frames of
        # different sizes); the step relative to the state's: costs are per ray at that step
        self.budget.record(render_ms, w * h, self.step(s) / self.step(request.state),
                           full=not request.preview, frame_of=request.state.cost_key)
        header = {"type": "frame", "id": request.id, "width": w, "height": h,
                  "preview": request.preview, "encoding": request.encoding,
                  "build_ms": 1e3 * (t1 - t0) + pane_build_ms,
                  "render_ms": render_ms, "level": request.level, "step": self.step(s),
                  "iso_range": list(self.iso_range(s)),
                  "budget_ms": self.budget.budget_ms,
                  "reference_ms": reference_ms,
                  "encode_ms": 1e3 * (time.perf_counter() - t2),
                  "device": self.device.name, "panes": panes, "state": s.to_json(),
                  "builds": self.builds.to_json(),
                  # clock_ms times of the input, the render's start and end and (set by the
                  # transport as it sends) the send
                  "clock": {"input": request.input_at, "start": started_at,
                            "rendered": rendered_at, "sent": None}}
        return Frame(header, pixels)

    def _panes(self, s: ViewState, size: tuple[int, int]
               ) -> Generator[None, None, tuple[np.ndarray, list[dict], dict[str, float]]]:
        """The panes of `s` at `size` each, tiled row by row into one image; per pane its
        filter, place, frame time and PSNR against the analytic frame (Marschner-Lobb); and
        the time spent building renderers and rendering that reference (not frame time);
        none where the analytic signal cannot render the settings (curvature shading: it
        has no second derivatives)."""
        w, h = size
        columns = 2
        image = np.zeros(((len(s.panes) // columns) * h, columns * w, 4), np.float32)
        t0 = time.perf_counter()
        reference = (yield from self.frame_steps(s, size, ANALYTIC)) if (
            self.analytic and self.renders(s, ANALYTIC)) else None
        times = {"reference_ms": 1e3 * (time.perf_counter() - t0), "build_ms": 0.0}
        panes = []
        for k, spec in enumerate(s.panes):
            t0 = time.perf_counter()
            self.renderer(spec, s.mode)   # a first use builds: not part of the frame time
            times["build_ms"] += 1e3 * (time.perf_counter() - t0)
            t0 = time.perf_counter()
            rgba = yield from self.frame_steps(s, size, spec)
            ms = 1e3 * (time.perf_counter() - t0)
            x, y = (k % columns) * w, (k // columns) * h
            image[y:y + h, x:x + w] = rgba
            panes.append({"filter": spec, "x": x, "y": y, "width": w, "height": h,
                          "render_ms": ms, "psnr_db": None if reference is None or
                          spec == ANALYTIC else psnr(rgba, reference)})
        return image, panes, times

    def session(self) -> Session:
        return Session(self)


def _kept(mode: str, settings: tuple[tuple[str, Any], ...]) -> tuple[tuple[str, Any], ...]:
    """The set settings a switch to `mode` keeps: all but those of its own that its
    declaration refuses (iso's shading 'curvature' in dvr, where it returns to dvr's
    default: unshaded); the other modes' are kept for when the page comes back to them."""
    own = {s.name: s for s in get_mode(mode).settings}

    def takes(name: str, value: Any) -> bool:
        try:
            own[name].check(value)
        except ValueError:
            return False
        return True
    return tuple((n, v) for n, v in settings if n not in own or takes(n, v))


@dataclass
class Session:
    """One client: its state and its one pending request (newest wins)."""

    viewer: Viewer
    state: ViewState = field(init=False)
    pending: Request | None = field(default=None, init=False)
    # after a gesture, the full frame's coarser forerunners still to send (REFINE_DIVISORS);
    # not "newer input": they never abandon a frame, and any input drops them
    refinements: list[Request] = field(default_factory=list, init=False)
    # the divisor of each side of the last preview asked for (None: the last was full)
    shown_divisor: int | None = field(default=None, init=False)
    encoding: str = field(default="rgba8", init=False)   # of its frames: set by its transport

    def __post_init__(self) -> None:
        self.state = self.viewer.default_state()

    def handle(self, msg: Message) -> dict[str, Any] | None:
        """Apply a checked message to the state and replace the pending request with one for
        the new state: a preview while the camera is being moved, else a full frame.
        BadMessage (state unchanged) if it asks for what this volume cannot do. A message
        answered without a frame (save_tf) returns its answer and leaves the request be."""
        s, f, preview = self.state, msg.fields, False
        if msg.type == "save_tf":   # the current TF as TransferFunction.save writes it
            return {"type": "tf", "id": msg.id, "name": "bcl-view-tf.json",
                    "json": json.dumps(self.viewer.transfer(s).to_dict())}
        if msg.type == "set":   # moving: a slider being dragged, previews as a drag has
            s, preview = self._set(s, f), f.get("moving", False)
        elif msg.type == "orbit":
            s, preview = replace(s, orbit=s.orbit.drag(f["dx"], f["dy"])), True
        elif msg.type == "pan":
            s, preview = replace(s, orbit=s.orbit.pan(f["dx"], f["dy"], s.pane_size[1])), True
        elif msg.type == "zoom":
            s, preview = replace(s, orbit=s.orbit.zoom(f["delta"])), True
        elif msg.type == "camera":
            s = replace(s, orbit=replace(s.orbit, **f))
        elif msg.type == "load_tf":
            s = replace(s, tf_loaded=f["text"])
        elif msg.type == "view":
            s = replace(s, orbit=self.viewer.view_orbit(f["name"], s))
        elif msg.type == "reset":
            s = replace(s, orbit=self.viewer.default_state().orbit)
        elif msg.type != "render":
            raise BadMessage(f"{msg.type!r} is not handled by this viewer")
        self.state = s
        panes = max(1, len(s.panes))
        divisor, multiple = (self.viewer.budget.choose(s.pane_size, MIN_SIDE, panes)
                             if preview else (1, 1))
        # a reduced preview means the full level at full size is over the budget: the
        # coarser pyramid level, where there is one
        level = self.viewer.preview_level(s) if divisor > 1 else 0
        request = Request(s, preview, msg.id, divisor, multiple, level, self.encoding)
        self.pending, self.refinements = request, []
        if msg.type == "set" and preview:
            # a slider moving: its full frame follows the preview unless newer input comes,
            # as no release ends a slider's drag (the preview is it where it is full size)
            full = replace(request, preview=False, divisor=1, step_multiple=1, level=0)
            self.pending, self.refinements = (
                (request, [full]) if (divisor, multiple) != (1, 1) else (full, []))
            preview = False   # what follows is not a gesture's release
        elif not preview and self.shown_divisor is not None:
            self._refine(request, self.shown_divisor)
        self.shown_divisor = divisor if preview else None
        return None

    def _refine(self, full: Request, shown: int) -> None:
        """After a gesture whose last preview was at 1/`shown` of each side: where the full
        frame is predicted over REFINE_OVER_MS, the refinements sharper than that preview
        first (REFINE_DIVISORS: 1/4 and 1/2 of each side; a pixel there spans 4 and 2 of
        the full frame's, at least the coarser level's voxel where the full frame's pixel
        is about one of level 0's, so they render that level where the file has one)."""
        s, budget = full.state, self.viewer.budget
        w, h = s.pane_size
        predicted = budget.predicted_full_ms(max(1, len(s.panes)) * w * h) or 0.0
        if predicted <= REFINE_OVER_MS:
            return
        coarse = self.viewer.preview_level(s)
        chain = [replace(full, preview=True, divisor=d, level=coarse)
                 for d in REFINE_DIVISORS if d < shown] + [full]
        self.pending, self.refinements = chain[0], chain[1:]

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
            s = replace(s, iso=viewer.volume.statistics.iso if f["iso"] is None else f["iso"])
        if "step" in f:
            step = f["step"]
            diagonal = math.dist(*zip(*viewer.volume.bounds))
            if step is not None and diagonal / step > MAX_STEPS_PER_RAY:
                raise BadMessage(f"step {step:g} would take more than {MAX_STEPS_PER_RAY} "
                                 f"steps across the volume")
            floor = min(viewer.volume.spacing) / STEP_FLOOR
            if step is not None and step < floor:
                raise BadMessage(f"step {step:.3g} is below {floor:.3g}, 1/{STEP_FLOOR} of "
                                 f"the smallest spacing: finer steps add time, not detail")
            s = replace(s, step=step)
        if "size" in f:
            s = replace(s, size=f["size"])
        if "mode" in f:
            if f["mode"] not in MODES:
                raise BadMessage(f"unknown mode {f['mode']!r}; offered: {', '.join(MODES)}")
            s = replace(s, mode=f["mode"], settings=_kept(f["mode"], s.settings))
        if "filter" in f or "mode" in f:
            why = viewer.builds.unavailable(s.filter, s.mode)
            if why is not None:
                raise BadMessage(f"filter {s.filter!r} is unavailable in mode {s.mode}: its "
                                 f"program failed to build: {why}")
        if f.get("tf", "") is None:   # null: the starting preset
            f = {**f, "tf": viewer.default_state().tf}
        if "tf" in f:
            if f["tf"] not in viewer.presets:
                raise BadMessage(f"unknown transfer function preset {f['tf']!r}; offered: "
                                 f"{', '.join(viewer.presets)}")
            s = replace(s, tf=f["tf"], tf_loaded=None)
        if "window" in f:
            s = replace(s, window=f["window"])
        declared = declarations()
        others = {n: v for n, v in f.items() if n in declared and n not in OWN_FIELDS}
        if others:   # None: not set, the mode's default
            merged = {**dict(s.settings), **others}
            s = replace(s, settings=tuple(sorted((n, v) for n, v in merged.items()
                                                 if v is not None)))
        if "panes" in f:
            if len(f["panes"]) not in (0, *PANE_COUNTS[1:]):
                raise BadMessage(f"panes must be 2 or 4 filters (or [] for one view), got "
                                 f"{len(f['panes'])}")
            s = replace(s, panes=tuple(pane_spec(viewer, spec) for spec in f["panes"]))
        lo, hi = viewer.iso_range(s)   # after the filter, its parameters and the panes
        if "iso" in f and not lo <= s.iso <= hi:
            shown = f"filter {s.spec!r}" if not s.panes else "the panes' filters"
            raise BadMessage(f"iso must be within the data range of {shown}, "
                             f"[{lo:.6g}, {hi:.6g}], got {s.iso:g}")
        s = replace(s, iso=min(max(s.iso, lo), hi))   # a new filter's range may end short of it
        try:   # the settings together, against each filter the frame renders
            for spec in s.panes or (s.spec,):
                viewer.check_frame(s, spec)
        except ValueError as exc:
            raise BadMessage(" ".join(str(exc).split())) from None
        samples = viewer.samples(s)
        if samples > MAX_FRAME_SAMPLES:
            (w, h), panes = s.size, f" in {len(s.panes)} panes" if s.panes else ""
            raise BadMessage(f"a {w} x {h} frame{panes} at step {viewer.step(s):.3g} would "
                             f"take up to {samples:.3g} samples, over the limit of "
                             f"{MAX_FRAME_SAMPLES:.3g} samples per frame: use a smaller size or a "
                             f"larger step")
        return s

    def refusal(self, exc: Exception, msg: Message | None) -> dict[str, Any]:
        """The `error` answering refused message `msg` (None: it did not parse): its words,
        and where it had an id that id and the state it left as it was, so that the page
        shows the controls it set as they are."""
        answer: dict[str, Any] = {"type": "error", "message": str(exc)}
        if msg is not None and msg.id is not None:
            answer.update(id=msg.id, state=self.state.to_json())
        return answer

    def take(self) -> Request | None:
        """The newest request, if any, and clear it: what to render next; else the next
        refinement of the last full frame."""
        request, self.pending = self.pending, None
        if request is None and self.refinements:
            request = self.refinements.pop(0)
        return request

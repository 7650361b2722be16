"""Every filter's and mode's program for the viewer's volume, built on a background thread
at start, so that switching filter or mode on the page costs one frame, not a kernel build
of seconds. The device caches built programs (kernels/programs.py): a build here is reused
by the renderer a frame later creates. A build that fails marks that filter unavailable in
that mode with the build log's first error; the others are unaffected.

PoCL compiles a kernel's work-group function at its first launch, not at its build, so a
build here renders one small frame; else the user's first full frame after a switch would
still compile for seconds (measured: tools/bench_viewer_switch.py). (PoCL compiles another
copy for launches at a non-zero global offset; the renderer's tiles pass their first
work-item as an argument instead, so one launch compiles all a frame needs.)

Those first launches compile for seconds each, so a build renders its frame on a queue of
its own, not under the viewer's render lock: under it, every build stopped the user's frames
for its compiles (on the chest CT, 1 frame in a 4 s drag and releases of 7-30 s while the
builds ran). Its renderer is its own, with its own kernels of the program the device caches
(kernels/programs.py), so a frame of the (filter, mode) being built is safe at any time;
but it would compile those launches again, under the render lock, stopping every tab. So it
waits for the build (`wait_for`) before it starts, outside the lock and the render thread
(Viewer.render, the server's render loop polling `building`): other tabs' frames go on."""
from __future__ import annotations

import threading
from collections.abc import Collection, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import pyopencl as cl

from ..errors import DeviceError
from ..rendering.renderer import Renderer

if TYPE_CHECKING:
    from .core import Viewer



WARM_SIZE = (16, 16)   # the frame a build renders: one launch, whatever the device


def warm(renderer: Renderer, camera, settings: dict[str, Any]) -> None:
    """Render one small frame, so that the kernel a frame of the viewer's sizes launches is
    compiled now (the renderer learns no speed from a program's first launch)."""
    renderer.frame(camera, WARM_SIZE, **settings)


def first_error(text: str) -> str:
    """The first line of a build log (or message) that names an error, else its first line."""
    lines = [line.strip() for line in str(text).splitlines() if line.strip()]
    for line in lines:
        if "error" in line.lower() and line.lower() != "build failed":
            return line[:300]
    return (lines[0] if lines else "build failed")[:300]


class Builds:
    """The background builds of one viewer: each (filter, mode) waiting, ready or failed."""

    def __init__(self, viewer: Viewer, modes: Sequence[str]) -> None:
        self.viewer = viewer
        self.waiting = [(f, m) for f in viewer.filters for m in modes]
        self.failed: dict[tuple[str, str], str] = {}
        self.version = 0   # counts changes, so that pollers send only news
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._building: tuple[str, str] | None = None   # (filter, mode) in progress
        self._built = threading.Condition(self._lock)

    def start(self, background: bool = True) -> None:
        """Build in the background (a daemon thread: an interrupted start leaves nothing);
        `background` False: build nothing there (`clear`)."""
        if not background:
            self.clear()
        elif self._thread is None:
            self._thread = threading.Thread(target=self._run, name="bcl-builds", daemon=True)
            self._thread.start()

    def clear(self) -> None:
        """Build nothing in the background: each program builds at its first frame instead
        (seconds at a switch; `bcl view --no-prebuild`, `bcl.widget(prebuild=False)`)."""
        with self._lock:
            self.waiting = []
            self.version += 1

    def stop(self, timeout: float | None = 30.0) -> bool:
        """Stop after the build in progress and wait for it up to `timeout` s; whether it
        ended (a daemon thread cut inside a driver's compiler at interpreter exit may crash
        it: a caller that cannot wait leaves with os._exit, bcl/viewer/server.py)."""
        self._stop.set()
        self.join(timeout)
        return self._thread is None or not self._thread.is_alive()

    def join(self, timeout: float | None = None) -> None:
        if self._thread is not None:
            self._thread.join(timeout)

    def _run(self) -> None:
        while not self._stop.is_set():
            with self._lock:
                if not self.waiting:
                    return
                key = self.waiting[0]
            error = self._build(*key)
            with self._lock:
                self.waiting.remove(key)
                if error is not None:
                    self.failed[key] = error
                self.version += 1

    def _build(self, name: str, mode: str) -> str | None:
        """Build (name, mode): a renderer made under the build lock and one small frame in
        one launch on its own queue (`warm`), both off the render lock, frames of (name, mode)
        waiting meanwhile (`wait_for`); None, or the first error."""
        viewer = self.viewer
        state = replace(viewer.default_state(), filter=name, params=(), mode=mode)
        with self._lock:
            self._building = (name, mode)
        try:
            r = make_renderer(viewer, state.spec, mode)
            r.queue = cl.CommandQueue(viewer.device.context)
            warm(r, state.orbit.camera(), viewer.settings(state))
        except (cl.Error, DeviceError, ValueError) as exc:
            return first_error(str(exc))
        except Exception as exc:   # anything else too: the page must not show it building forever
            return first_error(f"{type(exc).__name__}: {exc}")
        finally:
            with self._lock:
                self._building = None
                self._built.notify_all()
        return None

    def building(self, names: Collection[str], mode: str) -> bool:
        """Whether one of filters `names` in `mode` is being built now."""
        with self._lock:
            return self._is_building(names, mode)

    def wait_for(self, names: Collection[str], mode: str) -> None:
        """Return once none of filters `names` in `mode` is being built: a frame of one
        would compile its first launches again (seconds) rather than find them compiled.
        Never call it holding the render lock: the tabs' frames would wait with it."""
        with self._lock:
            self._built.wait_for(lambda: not self._is_building(names, mode))

    def _is_building(self, names: Collection[str], mode: str) -> bool:
        return self._building is not None and self._building in {(n, mode) for n in names}

    def unavailable(self, name: str, mode: str) -> str | None:
        """Why (name, mode) cannot be rendered (its build's first error), or None."""
        with self._lock:
            return self.failed.get((name, mode))

    def to_json(self) -> dict[str, Any]:
        """The page's view: what is still building, and what failed with its error."""
        with self._lock:
            return {"type": "builds", "building": [f"{f} ({m})" for f, m in self.waiting],
                    "failed": [{"filter": f, "mode": m, "error": e}
                               for (f, m), e in self.failed.items()]}


def make_renderer(viewer: Viewer, spec: str, mode: str, level: int = 0) -> Renderer:
    """The renderer of (spec, mode) for the viewer's volume (at pyramid `level`: 0, or 1 for
    previews, `Viewer.levels`), device and storage, made under the viewer's build lock (never
    while holding it is the render lock taken: no cycle)."""
    with viewer.build_lock:
        return Renderer(viewer.levels[level], spec, mode=mode, device=viewer.device,
                        storage=viewer.storage)

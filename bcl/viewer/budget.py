"""The frame budget while the user drags: each preview's resolution and step are chosen from
the measured cost of the last frames, so that a preview takes at most 1/fps seconds on this
device and volume (measured, not guessed: the cost of what just ran).

A frame's cost is a fixed part (the renderer's set-up, the launch, the read-back: about the
same at every size) plus a part per ray-step. A cost per ray alone, measured on small
previews, carries the fixed part over to every ray and predicts bigger frames far too slow
(on the chest CT 64^2 previews cost 9 ms, 512^2 frames 67 ms: 2.3 against 0.26 us a ray),
which held the drag at the smallest preview when a larger one fitted. So the fixed part is
fitted (Theil-Sen: medians of slopes, one slow frame does not move it) whenever the frames
measured differ in size, and kept for when they do not.

What a frame costs per ray-step depends on what it renders: a filter or mode can cost ten
times another, and a frame of half the step twice as much per ray-step of the state's step
(the unit of `costs`). So a frame of another filter, parameters, mode or mode setting, step
or panes than the last frames' starts the measurement over (`record`'s `frame_of`): else
the medians of the last 8 frames predicted the old ones' cost for 5 frames more (a drag's
previews over the budget, the full frame after release refined or not by the old times).
The fixed part (the set-up, the launch, the read-back) is kept: the same for every filter.
Tabs rendering different filters in turn share the viewer's budget: it keeps only the last
frame's measurement then."""
from __future__ import annotations

import itertools
import math
import statistics
from collections import deque
from collections.abc import Hashable

DEFAULT_FPS = 30.0
MEASURED = 8   # frames whose cost is remembered (medians: one slow frame does not jerk it)
SPREAD = 1.5   # two frames' work must differ by this factor to measure the cost per ray-step
# (divisor of each side, multiple of the step) from the best preview to the cheapest: the
# resolution goes first (a coarser step shows as banding sooner than a softer image)
CHOICES = ((1, 1), (2, 1), (3, 1), (4, 1), (4, 2), (6, 2), (8, 2), (8, 4))
UNMEASURED = (3, 1)   # before any preview was measured


def check_fps(fps: float) -> float:
    """`fps` as a budget, or ValueError naming the valid range."""
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and fps > 0):
        raise ValueError(f"--fps must be a positive number of frames per second (e.g. 30), "
                         f"got {fps}")
    return float(fps)


class FrameBudget:
    """Picks (divisor, step multiple) for previews of a full size from measured costs."""

    def __init__(self, fps: float = DEFAULT_FPS) -> None:
        self.fps = check_fps(fps)
        # (ms, work): work = rays / step multiple, the ray-steps relative to the state's step
        self.costs: deque[tuple[float, float]] = deque(maxlen=MEASURED)
        self.fixed_ms = 0.0   # the fixed part, as last fitted (0 until frames differ in size)
        # full frames (rays, ms) as measured: the full frame after a gesture is predicted
        # from them, where there are any of its size (an iso preview at a coarser step or
        # level costs more per ray-step than a full frame: rays stop at the surface)
        self.full: deque[tuple[int, float]] = deque(maxlen=MEASURED)
        self.frame_of: Hashable = None   # what the frames measured render (`record`)

    @property
    def budget_ms(self) -> float:
        return 1e3 / self.fps

    def record(self, render_ms: float, rays: int, step_multiple: float,
               full: bool = False, frame_of: Hashable = None) -> None:
        """A frame's measured render time for `rays` rays at `step_multiple` x the step
        (`full`: a full frame, at the state's step and level); `frame_of`: what it renders
        (ViewState.cost_key; None: what the last frames did): another than the last
        frames' drops what they measured but the fixed part."""
        if frame_of is not None and frame_of != self.frame_of:
            if self.frame_of is not None:
                self.costs.clear()
                self.full.clear()
            self.frame_of = frame_of
        if rays > 0 and render_ms > 0:
            self.costs.append((render_ms, rays / step_multiple))
            self._fit_fixed()
            if full:
                self.full.append((rays, render_ms))

    def _fit_fixed(self) -> None:
        """The fixed part, where the frames measured differ enough in work: the median of
        each frame's time less the median slope between pairs of frames (Theil-Sen)."""
        slopes = [(m1 - m0) / (w1 - w0)
                  for (m0, w0), (m1, w1) in itertools.combinations(self.costs, 2)
                  if max(w0, w1) >= SPREAD * min(w0, w1)]
        if not slopes:
            return
        slope = statistics.median(slopes)
        if slope > 0:
            fixed = statistics.median(m - slope * w for m, w in self.costs)
            self.fixed_ms = min(max(fixed, 0.0), min(m for m, _ in self.costs))

    def predicted_ms(self, rays: int, step_multiple: int) -> float | None:
        """The time predicted for `rays` rays at `step_multiple` x the step: the fixed part
        and the median cost per ray-step of the frames measured beyond it."""
        if not self.costs:
            return None
        per_work = statistics.median(max(m - self.fixed_ms, 0.0) / w for m, w in self.costs)
        return self.fixed_ms + per_work * rays / step_multiple

    def predicted_full_ms(self, rays: int) -> float | None:
        """The time predicted for a full frame of `rays` rays: the median of the last full
        frames of that many rays, else `predicted_ms` at the state's step."""
        same = [ms for r, ms in self.full if r == rays]
        return statistics.median(same) if same else self.predicted_ms(rays, 1)

    def choose(self, size: tuple[int, int], min_side: int, panes: int = 1
               ) -> tuple[int, int]:
        """(divisor, step multiple) for `panes` images of `size`: the best choice predicted
        to fit the budget, the cheapest if none does, UNMEASURED before any measurement."""
        if not self.costs:
            return UNMEASURED
        w, h = size
        for divisor, multiple in CHOICES:
            rays = panes * max(min_side, w // divisor) * max(min_side, h // divisor)
            if self.predicted_ms(rays, multiple) <= self.budget_ms:
                return divisor, multiple
        return CHOICES[-1]

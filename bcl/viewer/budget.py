"""The frame budget while the user drags: each preview's resolution and step are chosen from
the measured cost of the last previews, so that a preview takes at most 1/fps seconds on
this device and volume (measured, not guessed: the cost per ray-step of what just ran)."""
from __future__ import annotations

import math
import statistics
from collections import deque

DEFAULT_FPS = 30.0
MEASURED = 5   # previews whose cost is remembered (median: one slow frame does not jerk it)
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
        self.costs: deque[float] = deque(maxlen=MEASURED)   # ms per ray per step multiple^-1

    @property
    def budget_ms(self) -> float:
        return 1e3 / self.fps

    def record(self, render_ms: float, rays: int, step_multiple: float) -> None:
        """A preview's measured render time for `rays` rays at `step_multiple` x the step."""
        if rays > 0 and render_ms > 0:
            self.costs.append(render_ms * step_multiple / rays)

    def predicted_ms(self, rays: int, step_multiple: int) -> float | None:
        if not self.costs:
            return None
        return statistics.median(self.costs) * rays / step_multiple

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

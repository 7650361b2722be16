"""Wall-clock medians for the report and the benchmarks (never for tests)."""
from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def median_seconds(run: Callable[[], object], repeats: int, warmup: int = 1) -> float:
    """Median wall time of `repeats` calls of `run` after `warmup` untimed calls (the first
    builds programs and uploads volumes)."""
    if repeats < 1:
        raise ValueError(f"repeats must be at least 1, got {repeats}")
    for _ in range(warmup):
        run()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def frames_per_second(renderer, frames: int, **frame_args) -> float:
    """1 / the median time of renderer.frame(**frame_args) over `frames` frames after one
    warm-up frame: kernel and read-back, as a viewer would see (the program is built and the
    volume uploaded once, in the bcl.Renderer)."""
    return 1.0 / median_seconds(lambda: renderer.frame(**frame_args), frames)

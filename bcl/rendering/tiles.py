"""Big frames in tiles: consecutive ranges of the ray caster's work-items (bands of image
rows, in row-major order), each one launch of about TILE_SECONDS, so that a caller can stop
between tiles or let other work run: Python's signal handler (Ctrl-C) runs only between C
calls, and pyopencl's wait for a launch is one; a viewer whose client left abandons the rest,
and its other clients' tiles run between. A work-item casts the same rays whatever launch it
is part of, so a tiled frame is the one-launch frame, bit for bit. A frame predicted to take
about two tiles or less stays one launch.

A frame in steps is a generator (`Renderer.frame_steps`): each `next()` renders one tile, the
last returns the result (StopIteration.value); `run_steps` drives one to its end.
"""
from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Generator, Iterator
from dataclasses import dataclass
from typing import TypeVar

T = TypeVar("T")

TILE_SECONDS = 0.2        # a tile's target time: how long Ctrl-C or another client waits
FIRST_TILE_SAMPLES = 2**25  # a tile's samples before any frame of its renderer was timed
GROWTH = 4                # a tile at most this many times the one before: a band of rays
#                           that miss the volume is fast, the next band may not be
ONE_LAUNCH_TILES = 2      # a frame predicted within this many tiles' time: one launch
NO_LOCK = contextlib.nullcontext()


class FrameCancelled(Exception):
    """A frame abandoned between its tiles because its caller's cancel check said so."""


@dataclass
class Speed:
    """A renderer's measured seconds per sample, counting the samples as the bound every ray
    could take (rays x steps across the volume): learnt from each launch timed, newest wins
    (the next band of rows is most like the last one)."""

    seconds_per_sample: float | None = None

    def learn(self, samples: float, seconds: float) -> None:
        if samples > 0 and seconds > 0:
            self.seconds_per_sample = seconds / samples

    def tile_samples(self) -> float:
        """The samples of a tile of about TILE_SECONDS."""
        if self.seconds_per_sample is None:
            return FIRST_TILE_SAMPLES
        return TILE_SECONDS / self.seconds_per_sample


class TilePlan:
    """The work-item ranges [start, stop) of one frame of `items` work-items of
    `samples_per_item` samples each, launched in groups of `group`: every boundary a
    multiple of `group`, the last stop `items` rounded up to one. Iterate it, telling it
    each tile's time (`took`) before asking for the next: each tile is sized from the speed
    measured on the one before."""

    def __init__(self, items: int, group: int, samples_per_item: float, speed: Speed) -> None:
        self.group, self.speed, self.samples_per_item = group, speed, samples_per_item
        self.end = -(-items // group) * group
        self.whole = items * samples_per_item <= ONE_LAUNCH_TILES * speed.tile_samples()
        self._start, self._size = 0, 0

    def _next_size(self) -> int:
        groups = max(1, math.floor(self.speed.tile_samples() / self.samples_per_item /
                                   self.group))
        size = groups * self.group
        return size if not self._size else min(size, GROWTH * self._size)

    def __iter__(self) -> Iterator[tuple[int, int]]:
        while self._start < self.end:
            stop = self.end if self.whole else min(self.end, self._start + self._next_size())
            self._size = stop - self._start
            yield self._start, stop
            self._start = stop

    def took(self, seconds: float) -> None:
        """The time of the tile just rendered: what sizes the next."""
        self.speed.learn(self._size * self.samples_per_item, seconds)


def ready(value: T) -> Generator[None, None, T]:
    """Steps that are done before the first: a frame with nothing to render."""
    return value
    yield   # noqa: B901 -- unreachable: makes this a generator


def advance(steps: Generator[None, None, T],
            lock: contextlib.AbstractContextManager = NO_LOCK
            ) -> tuple[bool, T | None]:
    """One step of `steps`, holding `lock` (a device's queue is shared): (True, the result)
    once the last step has run, else (False, None)."""
    with lock:
        try:
            next(steps)
        except StopIteration as stop:
            return True, stop.value
    return False, None


def run_steps(steps: Generator[None, None, T], cancel: Callable[[], bool] | None = None,
              lock: contextlib.AbstractContextManager = NO_LOCK) -> T:
    """Drive `steps` to its result, asking `cancel` between steps: True abandons the rest
    (FrameCancelled). `lock` is held for each step, not between them."""
    while True:
        done, result = advance(steps, lock)
        if done:
            return result   # type: ignore[return-value]
        if cancel is not None and cancel():
            steps.close()
            raise FrameCancelled("the frame was abandoned between its tiles")


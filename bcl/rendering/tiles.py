"""Big frames in tiles: consecutive ranges of the ray caster's work-items (bands of image
rows, in row-major order; a work-item casts a packet of pixels over one or more rows), each
one launch of about TILE_SECONDS, so that a caller can stop between tiles or let other work
run: Python's signal handler (Ctrl-C) runs only between C calls, and pyopencl's wait for a
launch is one; a viewer whose client left abandons the rest, and its other clients' tiles
run between. A work-item casts the same rays whatever launch it
is part of, so a tiled frame is the one-launch frame, bit for bit. A frame predicted to take
about two tiles or less stays one launch.

A frame in steps is a generator (`Renderer.frame_steps`): each `next()` renders one tile, the
last returns the result (StopIteration.value); `run_steps` drives one to its end.
"""
from __future__ import annotations

import contextlib
from collections.abc import Callable, Generator, Iterator
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

T = TypeVar("T")

TILE_SECONDS = 0.2        # a tile's target time: how long Ctrl-C or another client waits
FIRST_TILE_SAMPLES = 2**25  # a tile's samples before any frame of its renderer was timed
EASING = 0.8              # a launch faster than the estimate lowers it by this factor at most
ONE_LAUNCH_TILES = 2      # a frame predicted within this many tiles' time: one launch
NO_LOCK = contextlib.nullcontext()


class FrameCancelled(Exception):
    """A frame abandoned between its tiles because its caller's cancel check said so."""


@dataclass
class Speed:
    """A renderer's measured seconds per sample (as `row_samples` estimates them), learnt
    from each launch timed: a slower launch raises the estimate at once, a faster one lowers
    it by EASING at most (rays that stop early, at a surface or once opaque, are faster than
    estimated, and the next band may not be; an estimate too slow only makes shorter
    launches)."""

    seconds_per_sample: float | None = None

    def learn(self, samples: float, seconds: float) -> None:
        if samples > 0 and seconds > 0:
            old, new = self.seconds_per_sample, seconds / samples
            self.seconds_per_sample = new if old is None else max(new, EASING * old)

    def tile_samples(self) -> float:
        """The samples of a tile of about TILE_SECONDS."""
        if self.seconds_per_sample is None:
            return FIRST_TILE_SAMPLES
        return TILE_SECONDS / self.seconds_per_sample


def row_samples(view: np.ndarray) -> np.ndarray:
    """The samples each image row's rays take, estimated from a sub-grid of rays (every
    4th row, up to 64 columns) cast through the box as cl/rendering/ray.h casts them from the
    packed bcl_view `view`: each chord over the step, plus one per ray for what a ray costs
    that misses. Rows of rays that miss cost little, the rows through the volume's middle
    the most: the estimate that sizes tiles evenly."""
    def field(name: str) -> np.ndarray:
        return view[name].view(np.float32).reshape(-1).astype(np.float64)

    eye, f, r, u, lo, hi = (field(n)[:3] for n in ("eye", "forward", "right", "up",
                                                    "box_lo", "box_hi"))
    width, height = int(view["width"][0]), int(view["height"][0])
    tan_half, aspect, step = (float(view[n][0]) for n in ("tan_half_fov", "aspect", "step"))
    rows = np.unique(np.r_[np.arange(0, height, 4), height - 1])
    cols = np.unique(np.linspace(0, width - 1, min(width, 64)).round().astype(int))
    x = (2.0 * (cols + 0.5) / width - 1.0) * tan_half * aspect
    y = (1.0 - 2.0 * (rows + 0.5) / height) * tan_half
    d = f + x[None, :, None] * r + y[:, None, None] * u
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        a, b = (lo - eye) / d, (hi - eye) / d
    near, far = np.minimum(a, b), np.maximum(a, b)
    # per ray over the 3 axes, an axis whose slab the ray runs in (0 / 0 = NaN) left out as
    # nanmax / nanmin leave it (fmax / fmin axis by axis: the same, about 7x sooner)
    t0 = np.maximum(np.fmax(np.fmax(near[..., 0], near[..., 1]), near[..., 2]), 0.0)
    t1 = np.fmin(np.fmin(far[..., 0], far[..., 1]), far[..., 2])
    per_ray = np.maximum(t1 - t0, 0.0) / step + 1.0
    return np.interp(np.arange(height), rows, per_ray.mean(axis=1)) * width


PACKET_ROWS = 2   # image rows of a packet of rays (cl/rendering/raycast.cl): see packet_shape


def packet_shape(rays: int) -> tuple[int, int]:
    """(columns, rows) of the pixels one work-item casts, `rays` in all: PACKET_ROWS rows
    where `rays` divides by it, so that a packet's rays stay close together through the
    volume (they share blocks of the skipping grid and cache lines); one row otherwise."""
    rows = PACKET_ROWS if rays % PACKET_ROWS == 0 else 1
    return rays // rows, rows


class TilePlan:
    """The work-item ranges [start, stop) of one frame whose image rows take `rows` samples
    each (`row_samples`), each work-item a packet of `packet` (columns, rows) pixels
    (`packet_shape`), launched in groups of `group`: every boundary a whole band of packet
    rows (so a tile's pixels are whole image rows, a range of the row-major image), each
    launch rounded up to a whole group (its work-items past the tile cast the next tile's
    pixels, the same values), a tile at least `min_groups` groups (one per compute unit
    keeps them all busy). Iterate it, telling it each tile's time (`took`) before asking
    for the next: each tile is sized from the speed measured on the ones before."""

    def __init__(self, rows: np.ndarray, width: int, packet: tuple[int, int], group: int,
                 speed: Speed, min_groups: int = 1) -> None:
        self.width, self.group, self.speed = width, group, speed
        self.packet_rows = packet[1]
        self.across = -(-width // packet[0])   # work-items per band
        self.min_groups = max(1, min_groups)
        rows = np.asarray(rows, np.float64)
        self.height = len(rows)
        bands = -(-self.height // self.packet_rows)
        self._bands = np.pad(rows, (0, bands * self.packet_rows - self.height)).reshape(
            bands, self.packet_rows).sum(axis=1)
        self._before = np.r_[0.0, np.cumsum(self._bands)]   # samples before each band
        self.end = bands * self.across
        self.whole = self._before[-1] <= ONE_LAUNCH_TILES * speed.tile_samples()
        self._start, self._samples = 0, 0.0

    def samples_before(self, item: int) -> float:
        """The samples of the work-items before `item`."""
        band, col = divmod(min(item, self.end), self.across)
        part = self._bands[band] * col / self.across if band < len(self._bands) else 0.0
        return float(self._before[band] + part)

    def _band_after(self, samples: float) -> int:
        """The first band at whose start `samples` more than at the tile's start are done
        (the band under way counted done from half of its samples on)."""
        goal = self.samples_before(self._start) + samples
        return int(np.searchsorted(self._before[1:] - self._bands / 2, goal, side="right"))

    def items_of(self, rows: slice) -> tuple[int, int]:
        """The work-items [first, stop) of the bands that hold image `rows`."""
        start = rows.start // self.packet_rows * self.across
        return start, min(self.end, -(-rows.stop // self.packet_rows) * self.across)

    def pixels(self, start: int, stop: int) -> tuple[int, int]:
        """The pixels [first, last) of the row-major image that work-items [start, stop) of
        whole bands cast."""
        rows = (min(self.height, item // self.across * self.packet_rows) for item in (start,
                                                                                     stop))
        return tuple(row * self.width for row in rows)

    def launch_size(self, start: int, stop: int) -> int:
        """The work-items of a launch for tile [start, stop): rounded up to whole groups."""
        return -(-(stop - start) // self.group) * self.group

    def __iter__(self) -> Iterator[tuple[int, int]]:
        while self._start < self.end:
            if self.whole:
                stop = self.end
            else:
                least = self._start + self.min_groups * self.group
                bands = max(self._band_after(self.speed.tile_samples()),
                            -(-least // self.across))
                stop = min(self.end, bands * self.across)
            self._samples = self.samples_before(stop) - self.samples_before(self._start)
            yield self._start, stop
            self._start = stop

    def took(self, seconds: float) -> None:
        """The time of the tile just rendered: what sizes the next."""
        self.speed.learn(self._samples, seconds)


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


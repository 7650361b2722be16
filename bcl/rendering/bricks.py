"""Bricked rendering: a volume whose samples do not fit the device, or a budget
(`Renderer(..., device_memory=...)`, BCL_DEVICE_MEMORY, `bcl render --device-memory`), cut
into bricks that do, each uploaded, rendered and let go in turn, the images composited
sort-last (docs/rendering.md, "Bricks").

A brick is a box of a-cells (its core) and the samples its rays read: the core grown by
ghost layers as wide as the filter's reach, plus the distance a ray reads outside the core
(the sample before the brick's first, the gradient's offset), clamped to the volume. Every
brick's launch casts the whole frame's rays with the whole volume's samples along them
(cl/rendering/raycast.cl: the view's clip box picks the brick's samples, its index offset
where its upload starts), so the bricks split one sequence of samples per ray, and the
modes' results combine by their Mode.merge: dvr over, front to back, iso the nearest hit,
mip the maximum.

A volume streamed from its file (bcl/files/lattice_file/stream.py) is always drawn in
bricks, each at most a share of the budget (streamed_bricks): read from the file when a frame
first needs it and kept on the device, least recently used out first, within the budget, so
the frames of an orbit read the file once where the budget holds all its bricks.
"""
from __future__ import annotations

import math
import os
import threading
from collections import OrderedDict
from collections.abc import Generator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pyopencl as cl

from ..errors import DeviceError
from ..kernels.precision import stored_volume
from ..kernels.storage import SAMPLE_DTYPES, check_fits, image_layout_of, image_shape, upload
from ..lattice.volume import Volume
from ..memory import parse_bytes
from .blocks import block_cells_for, block_grid
from .skipping import SkipGrid
from .tiles import TilePlan, row_samples, run_steps

if TYPE_CHECKING:
    from ..device import Device
    from .renderer import Renderer

ENV = "BCL_DEVICE_MEMORY"
# Bricks are cut for rays that read up to this many cells (of the smallest spacing) outside
# a brick's box: step + gradient_delta, one cell at their defaults (half a spacing each). A
# frame that reads further gets bricks cut with wider ghost layers.
DEFAULT_OUTSIDE = 1.0
# A streamed volume is cut in bricks of at most this share of its budget (streamed_bricks):
# a read takes one brick's host memory, and several bricks stay on the device between frames.
STREAM_SHARE = 4


def budget_of(device_memory: int | str | None, what: str = "device_memory") -> int | None:
    """The budget given (bytes or '512MiB'; `what` names it in an error), else
    BCL_DEVICE_MEMORY's, else None."""
    if device_memory is None:
        device_memory = os.environ.get(ENV) or None
        return None if device_memory is None else parse_bytes(device_memory, ENV)
    return parse_bytes(device_memory, what)


def ghost_for(reach: int, outside: float) -> int:
    """Samples beyond a brick's core on each side: a filter of `reach` reads, at a-index r,
    samples up to `reach` past floor(r) (b one more below), and the rays read positions up to
    `outside` cells past the core (and float32 rounding a little more)."""
    return reach + 1 + math.floor(outside)


@dataclass(frozen=True)
class Brick:
    """One brick: per axis (x, y, z), its core, the a-index box [lo, hi] whose samples its
    launch takes, and `data`, the samples uploaded, [lo, hi)."""

    core: tuple[tuple[int, int], ...]
    data: tuple[tuple[int, int], ...]


def cuts(cells: int, parts: int) -> list[int]:
    """The a-indices that split `cells` cells into `parts` cores as equal as they can be."""
    return [round(i * cells / parts) for i in range(parts + 1)]


class BrickPlan:
    """A volume of `samples` (nx, ny, nz) per sub-lattice cut `counts` times per axis, each
    brick with `ghost` samples beyond its core (clamped to the volume)."""

    def __init__(self, samples: Sequence[int], counts: Sequence[int], ghost: int) -> None:
        self.samples, self.counts, self.ghost = tuple(samples), tuple(counts), ghost
        self.cuts = [cuts(n - 1, m) for n, m in zip(samples, counts)]
        self.bricks = [
            Brick(core, tuple((max(0, lo - ghost), min(n, hi + ghost + 1))
                              for (lo, hi), n in zip(core, samples)))
            for core in _products([list(zip(c[:-1], c[1:])) for c in self.cuts])]

    def order(self, eye_index: Sequence[float]) -> list[Brick]:
        """The bricks in an order front to back along every ray from an eye at a-index
        `eye_index` (x, y, z): along each axis a ray moves away from the eye's slab of
        bricks, so the sum of the slabs' distances from it grows along every ray."""
        def rank(brick: Brick) -> int:
            total = 0
            for (lo, _), c, e in zip(brick.core, self.cuts, eye_index):
                slab = min(max(int(np.searchsorted(c, e, side="right")) - 1, 0), len(c) - 2)
                total += abs(c.index(lo) - slab)
            return total
        return sorted(self.bricks, key=rank)


def _products(axes: list[list]) -> list[tuple]:
    """Every combination of one item per axis, x fastest."""
    return [(x, y, z) for z in axes[2] for y in axes[1] for x in axes[0]]


def device_bytes(renderer: Renderer, shape: tuple[int, int, int]) -> int:
    """Device bytes of `renderer`'s volume pieces for samples of `shape` (nz, ny, nx): the
    samples as stored and, with skipping, the grid with its distance field. DeviceError where
    the samples exceed one allocation of the device."""
    r = renderer
    planes = len(r.volume.planes)
    fmt = check_fits(r.device, shape, planes, r.filter, r.storage, r.precision, "a brick")
    if fmt is None:   # a buffer of the planes
        data = planes * math.prod(shape) * SAMPLE_DTYPES[r.precision].itemsize
    else:             # an image of the layout's texels
        nx, ny, depth, _ = image_shape(image_layout_of(r.filter), shape, planes)
        data = nx * ny * depth * fmt.itemsize
    grid = 0
    if r.skipping:
        cells = block_cells_for(r.volume.spacing, r._cells)[::-1]   # z, y, x as shape
        nb = [-(-n // c) for n, c in zip(shape, cells)]
        grid = math.prod(nb) * (2 + 1) * 4   # (min, max) and the distance, per block
    return data + grid


def bricks_for(renderer: Renderer, device_memory: int | str | None,
               devices: Sequence[Device] = ()) -> Bricks | None:
    """Bricks for `renderer`'s volume where its samples and skipping grid exceed the budget
    (`device_memory`, else BCL_DEVICE_MEMORY), or, with no budget, the device (one allocation
    or its global memory), or where `devices` (the renderer's and others) share the work:
    then at least a brick per device; None where the volume fits one device, and for a
    reconstruction that reads no samples (the analytic signal)."""
    budget = budget_of(device_memory)
    if not renderer.filter.reads_samples:
        return None
    try:
        need = device_bytes(renderer, renderer.volume.shape)
    except DeviceError:
        need = math.inf
    limit = renderer.device.limits.global_mem if budget is None else budget
    # a brick or more for every device: the fewest that are (a share of the bytes would
    # make small volumes' ghost layers cut them into many more)
    least = max(1, len(devices))
    if is_streamed(renderer.volume):   # read brick by brick, several kept between frames
        bricks = streamed_bricks(renderer, limit, least)
    elif need <= limit and least == 1:
        return None
    else:
        # a volume that fits, cut only to share it among devices: each keeps its bricks
        # between frames (together the whole volume's bytes, as a whole upload holds); one
        # over the budget: each brick uploaded, drawn and let go in turn (an LRU over the
        # same front-to-back order would let go of each brick just before it is needed)
        bricks = Bricks(renderer, limit, cache=limit if need <= limit else None, least=least)
    bricks.helpers = [renderer.alike(d, limit) for d in devices[1:]]
    return bricks


def is_streamed(volume: Volume) -> bool:
    """The volume's samples are read from its file as bricks need them (it counts its
    reads: bcl/files/lattice_file/stream.py)."""
    return getattr(volume, "reads", None) is not None


def streamed_bricks(renderer: Renderer, budget: int, least: int = 1) -> Bricks:
    """Bricks of a streamed volume (at least `least`), kept within `budget`: each of a
    STREAM_SHARE of it, unless their ghost layers make that many times more bricks than the
    budget's own (small volumes, small budgets): then bricks of the whole budget, read again
    each frame."""
    whole = Bricks(renderer, budget, cache=budget, least=least)
    try:
        shared = Bricks(renderer, budget // STREAM_SHARE, cache=budget, least=least)
    except ValueError:   # a share is below one brick
        return whole
    return shared if shared.count <= 2 * STREAM_SHARE * whole.count else whole


class Bricks:
    """A volume rendered in bricks of at most `budget` bytes of device memory each for their
    samples and skipping grids (the frame's image and transfer-function tables come on top,
    as for a whole volume), and at least `least` of them (a brick per device); with a
    `cache` of bytes, the bricks stay on the device between frames within it (least
    recently used out first), else each is let go once drawn."""

    def __init__(self, renderer: Renderer, budget: int, cache: int | None = None,
                 least: int = 1) -> None:
        self.renderer, self.budget, self.cache, self.least = renderer, budget, cache, least
        # per renderer (this one, the helpers): its bricks on the device, least recent first
        self._kept: dict[int, OrderedDict[tuple, tuple]] = {}
        self.helpers: list[Renderer] = []    # renderers on other devices sharing the bricks
        self.drawn: list[int] = []   # with helpers: the bricks each device drew last frame
        volume = renderer.volume
        self.volume = volume
        if renderer.precision == "unorm16":
            raise ValueError("bricked rendering takes precision 'float32' or 'half' (unorm16 "
                             "quantizes by the range of each upload); use one of them or a "
                             "larger device memory budget")
        self._plans: dict[int, BrickPlan] = {}
        # each brick's skipping grid, by the samples it covers (host memory:
        # about 1 / cells^3 of theirs), so a frame only uploads
        self._grids: dict[tuple, np.ndarray] = {}
        self.peak_bytes = 0          # the most the bricks' device objects held at once
        # the plan of the last frame (at first, for the default step): a too small budget
        # is an error now
        self.last = self.plan(ghost_for(renderer.filter.reach, DEFAULT_OUTSIDE))

    @property
    def count(self) -> int:
        """How many bricks the last frame was drawn in."""
        return len(self.last.bricks)

    def plan(self, ghost: int) -> BrickPlan:
        """The fewest bricks (at least `least` where the volume has the cells), cutting the
        longest cores first, each within the budget; made once per ghost width. ValueError
        naming the smallest budget when one brick of a single cell with its ghost layers
        does not fit."""
        plan = self._plans.get(ghost)
        if plan is not None:
            return plan
        samples = self.volume.shape[::-1]
        counts = [1, 1, 1]

        def worst(counts: list[int]) -> float:
            """The bytes of the largest brick (inf: beyond one allocation of the device): per
            axis the most samples a brick takes (its ghost layers clamped to the volume)."""
            shape = [max(min(n, hi + ghost + 1) - max(0, lo - ghost)
                         for lo, hi in zip(c[:-1], c[1:]))
                     for n, c in ((n, cuts(n - 1, m)) for n, m in zip(samples, counts))]
            try:
                return device_bytes(self.renderer, tuple(shape[::-1]))
            except DeviceError:
                return math.inf

        while worst(counts) > self.budget or math.prod(counts) < self.least:
            core = [-(-(n - 1) // m) for n, m in zip(samples, counts)]
            axis = int(np.argmax(core))
            if core[axis] <= 1 and worst(counts) <= self.budget:
                break   # fewer cells than `least` bricks: some devices draw none
            if core[axis] <= 1:
                least = worst([n - 1 for n in samples])
                raise ValueError(
                    f"device memory budget {self.budget} bytes is smaller than one brick with "
                    f"its ghost layers ({least} bytes for filter {self.renderer.filter.name!r}"
                    f", {ghost} samples of ghost per side); give at least {least} bytes")
            counts[axis] += 1
        plan = self._plans[ghost] = BrickPlan(samples, counts, ghost)
        return plan

    def brick_volume(self, brick: Brick) -> Volume:
        """The samples of `brick` as a volume of their own, placed where they are."""
        v = self.volume
        (x0, x1), (y0, y1), (z0, z1) = brick.data
        planes = [np.ascontiguousarray(p[z0:z1, y0:y1, x0:x1]) for p in v.planes]
        origin = [o + h * lo for o, h, (lo, _) in zip(v.origin, v.spacing, brick.data)]
        return type(v)(*planes, spacing=v.spacing, origin=origin,
                       coefficients_for=v.coefficients_for)

    def frame_steps(self, view: np.ndarray, settings: dict[str, Any], return_depth: bool
                    ) -> Generator[None, None, np.ndarray | tuple[np.ndarray, np.ndarray]]:
        """The frame of `view` brick by brick, front to back, one step per tile; each
        brick's samples uploaded, drawn and released before the next is uploaded. With
        helpers (renderers on other devices), every device draws its share of the bricks at
        once, in threads, in one step. What cannot be drawn in bricks is a ValueError now,
        before the first step (as Renderer.frame_steps checks its arguments)."""
        r, volume = self.renderer, self.volume
        if r.mode.merge == "max" and settings.get("tf") is not None:
            raise ValueError(f"mode {r.mode.name!r} through a transfer function cannot be "
                             f"drawn in bricks (the maximum of colours is not the colour of "
                             f"the maximum); give a window, or a larger device memory budget")
        outside = (settings["step"] + settings["gradient_delta"]) / min(volume.spacing)
        plan = self.last = self.plan(ghost_for(r.filter.reach, outside))
        eye = [float(view["eye"][0][i]) / h for i, h in enumerate(volume.spacing)]
        return self._steps(plan.order(eye), view, settings, return_depth)

    def _steps(self, order: list[Brick], view: np.ndarray, settings: dict[str, Any],
               return_depth: bool
               ) -> Generator[None, None, np.ndarray | tuple[np.ndarray, np.ndarray]]:
        """The bricks of `order` drawn and merged: frame_steps' steps."""
        r = self.renderer
        merge = MERGES[r.mode.merge]
        acc = merge_start(int(view["height"][0]), int(view["width"][0]))
        if self.helpers:
            for rows, rgba, depth in self._draw_on_every_device(order, view, settings):
                merge((acc[0][rows], acc[1][rows]), rgba, depth, settings, r)
        else:
            kernel, tables = r._frame_program(settings)
            for i, brick in enumerate(order):
                if i:
                    yield
                rows, rgba, depth = yield from self._draw(r, brick, kernel, view, tables)
                merge((acc[0][rows], acc[1][rows]), rgba, depth, settings, r)
        return acc if return_depth else acc[0]

    def _draw(self, r: Renderer, brick: Brick, kernel: cl.Kernel, view: np.ndarray,
              tables: tuple) -> Generator[None, None, tuple[slice, np.ndarray, np.ndarray]]:
        """`brick` drawn by renderer `r` (this one or a helper) into a frame of its own, one
        step per tile: (rows, rgba, depth), the rows of the image its box covers (only
        their rays are launched) and their pixels."""
        volume = self.volume
        lo = np.asarray(volume.origin, dtype=np.float64)
        ctx, mf = r.device.context, cl.mem_flags
        bview = view.copy()
        corner = [[o + h * c[k] for o, h, c in zip(volume.origin, volume.spacing, brick.core)]
                  for k in (0, 1)]
        bview["clip_lo"] = _float4(np.asarray(corner[0]) - lo)
        bview["clip_hi"] = _float4(np.asarray(corner[1]) - lo)
        bview["index_offset"] = _float4([d[0] for d in brick.data])
        samples, grid = self._on_device(r, brick)
        if grid is not None:
            bview["block_count"] = _float4(grid.count)
        width = int(view["width"][0])
        view_buf = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=bview)
        outputs, buffers = r._frame_outputs(width, int(view["height"][0]))
        queue = r.queue or r.device.queue
        blocks = r._blocks if grid is None else grid.blocks
        dist = r._distances(queue, grid, kernel, samples.args, bview, view_buf, tables)
        args = (*samples.args, view_buf, blocks, dist, *tables, *buffers)
        tiles = TilePlan(row_samples(bview), width, r.packet, r.device.local_size or 64, r.speed,
                         r.device.cl_device.max_compute_units)
        rows = screen_rows(bview, np.asarray(corner[0]) - lo, np.asarray(corner[1]) - lo)
        # the brick's device objects go with this call, before the next brick is uploaded
        rgba, depth = yield from r._launch(queue, kernel, args,
                                           Band(tiles, rows), outputs, True)
        return rows, rgba[rows], depth[rows]

    def _on_device(self, r: Renderer, brick: Brick) -> tuple[Any, SkipGrid | None]:
        """`brick` on renderer `r`'s device: its samples and its skipping grid (None
        without skipping). With a
        cache, a brick kept from an earlier frame, or one uploaded after letting go of the
        least recently used until it fits."""
        kept = self._kept.setdefault(id(r), OrderedDict())
        if brick.data in kept:
            kept.move_to_end(brick.data)
            return kept[brick.data][1:3]
        part = self.brick_volume(brick)
        size = device_bytes(r, part.shape)
        if self.cache is not None:
            while kept and sum(k[3] for k in kept.values()) + size > self.cache:
                kept.popitem(last=False)
        samples = upload(part, r.filter, r.storage, r.device, r.precision)
        skip = None
        if r.skipping:
            grid = self._grids.get(brick.data)
            if grid is None:
                grid = self._grids[brick.data] = block_grid(
                    stored_volume(part, r.precision), r.filter.reach, r._cells,
                    r.filter.overshoot)
            skip = SkipGrid(r.device, grid)
        held = samples.mem.size + (skip.nbytes if skip is not None else 0)
        if self.cache is not None:
            kept[brick.data] = (part, samples, skip, held)
            held = sum(k[3] for k in kept.values())
        self.peak_bytes = max(self.peak_bytes, held)
        return samples, skip

    def _draw_on_every_device(self, order: list[Brick], view: np.ndarray,
                              settings: dict[str, Any]) -> list[tuple]:
        """Every brick of `order` drawn, brick j of the plan by device j mod the devices
        (this renderer's, then the helpers'), each device in a thread of its own; their
        images in `order`. The share follows the plan, not the view, so a device keeps
        drawing, and keeping, the same bricks as the camera turns. A device that fails fails
        the frame, naming it."""
        renderers = [self.renderer, *self.helpers]
        owner = {b.data: j % len(renderers) for j, b in enumerate(self.last.bricks)}
        images: list = [None] * len(order)
        failed: list[tuple[Renderer, BaseException]] = []

        def work(k: int, r: Renderer) -> None:
            try:
                kernel, tables = r._frame_program(settings)
                for i in (i for i, b in enumerate(order) if owner[b.data] == k):
                    images[i] = run_steps(self._draw(r, order[i], kernel, view, tables))
            except Exception as exc:   # reported below, with the device
                failed.append((r, exc))

        threads = [threading.Thread(target=work, args=(k, r), daemon=True)
                   for k, r in enumerate(renderers)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        if failed:
            r, exc = failed[0]
            raise DeviceError(f"rendering bricks on {r.device.name} failed: {exc}") from exc
        self.drawn = [sum(owner[b.data] == k for b in order) for k in range(len(renderers))]
        return images


def screen_rows(view: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> slice:
    """The image rows whose rays can cross the box [lo, hi] (the view's frame): those of its
    corners' projections, a row more each side for rounding; every row where a corner is
    not in front of the eye."""
    def field(name: str) -> np.ndarray:
        return view[name].view(np.float32).reshape(-1)[:3].astype(np.float64)

    eye, forward, up = field("eye"), field("forward"), field("up")
    height, tan_half = int(view["height"][0]), float(view["tan_half_fov"][0])
    corners = np.array([[(lo, hi)[(k >> a) & 1][a] for a in range(3)] for k in range(8)])
    d = corners - eye
    z = d @ forward
    if np.any(z <= 1e-6 * np.linalg.norm(d, axis=1)):
        return slice(0, height)
    y = (d @ up) / z / tan_half
    row = (1.0 - y) * height / 2 - 0.5
    return slice(max(0, math.floor(row.min()) - 1), min(height, math.ceil(row.max()) + 2))


class Band:
    """The tiles of `plan` (a whole frame's TilePlan) within the work-items that cast the
    rays of image `rows` (whole bands of packet rows, as the plan's tiles)."""

    def __init__(self, plan: TilePlan, rows: slice) -> None:
        self.plan = plan
        self.first, self.end = plan.items_of(rows)
        self.launch_size, self.pixels = plan.launch_size, plan.pixels

    def __iter__(self):
        for start, stop in self.plan:
            if start >= self.end:
                break
            if stop > self.first:
                yield max(start, self.first), min(stop, self.end)

    def took(self, seconds: float) -> None:
        self.plan.took(seconds)


def _float4(values) -> np.ndarray:
    v = np.zeros(4, np.float32)
    v[:len(values)] = values
    return v.view(cl.cltypes.float4)[0]


def merge_start(height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    """An empty frame: transparent black at depth inf."""
    return (np.zeros((height, width, 4), np.float32),
            np.full((height, width), np.inf, np.float32))


def merge_over(acc, rgba, depth, settings, renderer) -> None:
    """dvr: the brick behind, premultiplied, under what is in front (front to back); none of
    it where the rays in front already stopped (early ray termination)."""
    front, front_depth = acc
    a = front[..., 3:]
    keep = 1.0 - a
    if renderer.early_termination:
        keep = np.where(a >= settings["termination_opacity"], np.float32(0), keep)
    front += keep * rgba
    first = np.isinf(front_depth) & (keep[..., 0] > 0)
    front_depth[first] = depth[first]


def merge_nearest(acc, rgba, depth, settings, renderer) -> None:
    """iso: the nearer hit (a tie to the brick in front)."""
    front, front_depth = acc
    near = depth < front_depth
    front[near] = rgba[near]
    front_depth[near] = depth[near]


def merge_max(acc, rgba, depth, settings, renderer) -> None:
    """mip through a window: the brighter maximum (the window's grey grows with the value);
    a tie to the brick in front, whose maximum was reached first."""
    front, front_depth = acc
    key = np.where(np.isinf(depth), -1.0, rgba[..., 0])
    front_key = np.where(np.isinf(front_depth), -1.0, front[..., 0])
    more = key > front_key
    front[more] = rgba[more]
    front_depth[more] = depth[more]


MERGES = {"over": merge_over, "nearest": merge_nearest, "max": merge_max}

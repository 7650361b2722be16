"""Ray casting of CC, BCC and FCC volumes with any filter in any mode: iso-surfaces, direct volume
rendering, maximum intensity projection (cl/rendering/raycast.cl and a mode's piece).

`Renderer` compiles once and renders many frames (reikna's compile-then-call): it builds the
program, uploads the volume, reads the data range and builds the empty-space skipping grid
when made; `frame` only packs the camera and the mode's settings and launches, a big frame
in tiles (bcl/rendering/tiles.py) that a caller can stop between. `render` is the one-call
wrapper.
"""
from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Generator, Sequence
from typing import Any

import numpy as np
import pyopencl as cl

from ..device import Device, resolve
from ..filters.registry import FILTERS, Filter, default_filter, get_filter, reconstructed_range
from ..filters.sampling import aligned_empty
from ..kernels.precision import check_precision, precision_defines, stored_volume
from ..kernels.programs import get_kernel
from ..kernels.storage import resolve_storage, upload
from ..kernels.structs import c_struct
from ..lattice.volume import Volume
from .analytic import Analytic
from .blocks import (
    BLOCK_CELLS,
    PACKET_BLOCK_CELLS,
    ROUNDING,
    block_cells_for,
    block_grid,
)
from .bricks import bricks_for
from .camera import Camera
from .modes import Mode, check_settings, get_mode, gradient_kind
from .settings import reference_step, transfer_function
from .shading import Shading
from .skipping import SkipGrid
from .tiles import Speed, TilePlan, packet_shape, ready, row_samples, run_steps
from .transfer import TransferFunction
from .view import VIEW_DTYPE, view_struct

MAX_STEPS_PER_RAY = 100_000
SKELETON = "rendering/raycast.cl"


def render_filter(volume: Volume, name: str | Filter | None) -> Filter | Analytic:
    """The filter to render with: a name (with parameters, 'cwb-cubic:lam=0.5'), a Filter,
    'analytic', or by default the lattice's (bcl.filters.registry.default_filter). Every
    lattice renders: the box is the first coset's, the skipping grid covers every coset."""
    if name is None:
        name = default_filter(volume.lattice)
    if name == Analytic.name:
        return Analytic.of(volume)
    if isinstance(name, str) and name.split(":")[0] not in FILTERS:
        raise ValueError(f"unknown filter {name!r}; valid filters: "
                         f"{', '.join([*FILTERS, Analytic.name])}")
    f = get_filter(name)
    f.check_volume(volume)
    return f


def _size(size: Sequence[int]) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise ValueError(f"size must be (width, height), got {size!r}") from None
    if w < 1 or h < 1 or (w, h) != tuple(size):
        raise ValueError(f"size must be two positive integers (width, height), got {size!r}")
    return w, h


def _devices(device: Device | None, devices: Sequence[Device] | None) -> list[Device]:
    """The devices a renderer draws on: `devices` (the first is the renderer's own), or
    `device` (default: the default device); not both."""
    if devices is None:
        return [resolve(device)]
    if device is not None:
        raise ValueError("give device or devices, not both")
    devices = list(devices)
    if not devices or not all(isinstance(d, Device) for d in devices):
        raise ValueError(f"devices must be a non-empty list of bcl.Device, got {devices!r}")
    if len(set(map(id, devices))) < len(devices):
        raise ValueError("devices lists a device twice")
    return devices


def _placeholder(dev: Device) -> cl.Buffer:
    """A 16-byte buffer for a kernel argument the build does not read."""
    return cl.Buffer(dev.context, cl.mem_flags.READ_ONLY, 16)


class Renderer:
    """A volume ready to render with one filter in one mode on one device: program built,
    samples uploaded, data range and skipping grid known. Cheap to call `frame` on
    repeatedly (viewer, report). `mode` is 'iso', 'dvr' or 'mip' (docs/rendering.md);
    `skipping` jumps blocks that cannot change the image (the image is the same without;
    None: for dvr and iso, not mip; see below); `block_cells`, the
    skipping grid's block side in a-cells (fewer along thick slices: blocks.block_cells_for;
    default: BLOCK_CELLS for one ray per work-item, PACKET_BLOCK_CELLS for packets), is there
    for benchmarks and tests; `precision` is how the
    samples are stored on the device: 'float32', 'unorm16' or 'half' (bcl/kernels/precision.py;
    the analytic signal has none); `device_memory` (bytes or '512MiB'; default
    BCL_DEVICE_MEMORY) is a budget for the volume's device objects: a volume beyond it, or
    beyond the device, is drawn in bricks (`bricks`, bcl/rendering/bricks.py; else None);
    `devices` (instead of `device`) share the bricks of every frame, each drawing its own at
    once."""

    def __init__(self, volume: Volume, filter: str | Filter | None = None, *,
                 mode: str | Mode = "iso", device: Device | None = None,
                 storage: str | None = None, early_termination: bool = True,
                 skipping: bool | None = None, block_cells: int | None = None,
                 precision: str = "float32", device_memory: int | str | None = None,
                 devices: Sequence[Device] | None = None) -> None:
        self.filter = render_filter(volume, filter)
        self.mode = get_mode(mode)
        self.volume = volume
        devices = _devices(device, devices)
        self.device = dev = devices[0]
        self.precision = check_precision(precision)
        self._volume_args = (_placeholder(dev), np.zeros(4, np.int32))
        if not self.filter.reads_samples:
            self.storage, self.precision = "buffer", "float32"
        else:
            self.storage = resolve_storage(storage, dev)
        self._tf_image = self.mode.uses_tf and self.storage == "image"
        # Rays per work-item (cl/rendering/raycast.cl): the SIMD width where the ray caster's
        # loops vectorize (buffers on PoCL CPUs); else one, since lanes that march in lockstep
        # past their ray's end only cost time in scalar code (measured: image frames at half
        # the speed with 16 rays per work-item: PoCL's image sampler is a call, as are the
        # analytic signal's sin and cos).
        vectorized = self.storage == "buffer" and self.filter.reads_samples
        self.rays = (dev.simd_width or 1) if vectorized else 1
        self.packet = packet_shape(self.rays)   # the (columns, rows) of pixels it casts
        # Skipping by default for dvr and iso (Mode.skips_by_default), not for mip: its test
        # depends on each ray's maximum so far, so each ray tests its own block at every block
        # it enters, which costs more than it saves on a volume without empty space
        # (docs/performance.md, "Skipping in packets: per-lane jumps on a distance field":
        # 512^2, ML's mip 0.45x in packets and 0.81x with one ray per work-item; the stent's
        # 0.76x and 1.42x; dvr and iso 1.27-4.3x). The analytic signal has no samples to bound
        # a block by: it marches every step.
        if skipping is None:
            skipping = self.mode.skips_by_default
        self.skipping = bool(skipping) and self.filter.reads_samples
        self._blocks, self._block_shape = _placeholder(dev), (0, 0, 0)
        self._cells = ((BLOCK_CELLS if self.rays == 1 else PACKET_BLOCK_CELLS)
                       if block_cells is None else block_cells)   # block_grid checks it
        self.early_termination = early_termination
        self._storage_asked = storage
        self.bricks = bricks_for(self, device_memory, devices)   # None: uploaded whole
        if self.bricks is None and self.filter.reads_samples:
            self._volume_args = upload(volume, self.filter, self.storage, dev,
                                       self.precision).args
        self._skip_grid: SkipGrid | None = None
        if self.skipping and self.bricks is None:
            grid = block_grid(stored_volume(volume, self.precision), self.filter.reach,
                              self._cells, self.filter.overshoot)   # the values the device reads
            self._skip_grid = SkipGrid(dev, grid)
            self._blocks, self._block_shape = self._skip_grid.blocks, self._skip_grid.count
        self._defines = (*self.mode.defines, f"BCL_RAYS={self.rays}",
                         f"BCL_PACKET_COLS={self.packet[0]}",
                         *precision_defines(self.precision),
                         *(() if early_termination else ("BCL_NO_EARLY_EXIT",)),
                         *(("BCL_SKIP",) if self.skipping else ()),
                         *(("BCL_TF_IMAGE",) if self._tf_image else ()))
        self._kernels: dict[tuple[bool, bool, str], cl.Kernel] = {}
        # build now (errors show here): the variant a frame with the defaults uses
        self._kernel(False, False, gradient_kind(None, self.filter))
        # what the filter can reconstruct: the samples' range, widened where its weights
        # can be negative (Filter.overshoot)
        self.value_range: tuple[float, float] = reconstructed_range(volume.value_range,
                                                                    self.filter.overshoot)
        self._outputs: dict[tuple[int, int], tuple[cl.Buffer, cl.Buffer]] = {}
        self._tf: tuple[TransferFunction, float | None, cl.MemoryObject, cl.Buffer] | None = None
        # without a transfer function (iso, mip through a window): a placeholder of its type
        self._no_tf = self._tf_memory(TransferFunction(np.zeros((2, 4)), (0, 1)))
        self._tf = None
        self._no_pre = _placeholder(dev)
        self._pre: tuple[TransferFunction, float, cl.Buffer] | None = None
        # The queue frames run on (None: the device's); a benchmark sets one with profiling
        # enabled and reads the kernel's own time from last_event, the last frame's launch
        # (of a frame in tiles, its last tile's).
        self.queue: cl.CommandQueue | None = None
        self.last_event: cl.Event | None = None
        self.speed = Speed()   # what sizes the tiles of big frames, learnt from each launch
        self._launched: set[int] = set()   # the programs launched once (compiled by PoCL)

    def alike(self, device: Device, device_memory: int) -> Renderer:
        """This renderer's volume, filter, mode and build on another device, in bricks of at
        most `device_memory` bytes (a helper drawing some of this one's bricks)."""
        return Renderer(self.volume, self.filter, mode=self.mode, device=device,
                        storage=self._storage_asked, early_termination=self.early_termination,
                        skipping=self.skipping, block_cells=self._cells,
                        precision=self.precision, device_memory=device_memory)

    def __repr__(self) -> str:
        label = getattr(self.filter, "label", self.filter.name)
        return (f"bcl.Renderer({self.volume!r}, {label!r}, {self.mode.name}, {self.storage}, "
                f"{self.device.name!r})")

    def _kernel(self, shade: bool, preintegrated: bool, gradient: str) -> cl.Kernel:
        """The ray caster for this frame's variant: dvr's per-sample shading and
        pre-integration and the kind of gradient (`Mode.gradient_defines`) are build-time
        choices (BCL_SHADE, BCL_PREINTEGRATED, BCL_EXACT_GRADIENT), so the loops that
        vectorize carry no code a frame does not run; each variant is built once."""
        key = (shade, preintegrated, gradient)
        kernel = self._kernels.get(key)
        if kernel is None:
            defines = (*self._defines, *(("BCL_SHADE",) if shade else ()),
                       *(("BCL_PREINTEGRATED",) if preintegrated else ()),
                       *self.mode.gradient_defines(gradient, shade, self.filter))
            kernel = self._kernels[key] = get_kernel(
                self.device, self.filter, self.storage, "bcl_render", skeleton=SKELETON,
                defines=defines, generated=(c_struct(self.device, "bcl_view", VIEW_DTYPE),),
                pieces=self.mode.pieces)
        return kernel

    def _tf_memory(self, tf: TransferFunction | None,
                   ratio: float | None = None) -> tuple[cl.MemoryObject, cl.Buffer]:
        """The table (its opacities corrected for steps of `ratio` reference steps: dvr;
        None: as given, mip) and its next-opaque index on the device; uploaded once per
        transfer function and ratio (the last one is kept)."""
        if tf is None:
            return self._no_tf
        if self._tf is None or self._tf[0] is not tf or self._tf[1] != ratio:
            ctx, mf = self.device.context, cl.mem_flags
            rgba = np.ascontiguousarray(tf.table if ratio is None else tf.for_step(ratio))
            if self._tf_image:
                fmt = cl.ImageFormat(cl.channel_order.RGBA, cl.channel_type.FLOAT)
                table = cl.create_image(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, fmt,
                                        shape=(len(tf),), hostbuf=rgba)
            else:
                table = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=rgba)
            nxt = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=tf.next_opaque())
            self._tf = (tf, ratio, table, nxt)
        return self._tf[2], self._tf[3]

    def _pre_memory(self, tf: TransferFunction | None, ratio: float) -> cl.Buffer:
        """The pre-integrated table for segments of `ratio` reference steps on the device;
        made once per transfer function and ratio (the last one is kept)."""
        if tf is None:
            return self._no_pre
        if self._pre is None or self._pre[0] is not tf or self._pre[1] != ratio:
            table = tf.preintegrated(ratio)
            self.device.check_buffer(table.nbytes, "a pre-integrated transfer function")
            mem = cl.Buffer(self.device.context, cl.mem_flags.READ_ONLY |
                            cl.mem_flags.COPY_HOST_PTR, hostbuf=table)
            self._pre = (tf, ratio, mem)
        return self._pre[2]

    def _view(self, camera: Camera, width: int, height: int,
              settings: dict[str, Any]) -> np.ndarray:
        """The packed view struct of one frame: the camera, the image, the volume's place
        and the skipping grid, then the mode's checked settings into their fields."""
        # Every position is made relative to the volume's origin here, in float64, before
        # the kernel's float32 (a volume far from 0 would otherwise lose its sub-sample
        # positions); the kernel then sees a zero origin. Depths are unchanged. A
        # reconstruction evaluated at world positions (the analytic signal) keeps the
        # world's frame.
        f, r, u = camera.basis()
        world = self.filter.world_positions
        o = np.zeros(3) if world else np.asarray(self.volume.origin, dtype=np.float64)
        lo, hi = (np.array(b, dtype=np.float64) - o for b in zip(*self.volume.bounds))
        return view_struct(
            self.mode, settings, self.volume,
            eye=np.asarray(camera.eye, dtype=np.float64) - o, forward=f, right=r, up=u,
            box_lo=lo, box_hi=hi, clip_lo=lo, clip_hi=hi,
            origin=self.volume.origin if world else (0.0, 0.0, 0.0),
            inv_spacing=[1.0 / h for h in self.volume.spacing], index_offset=(0.0, 0.0, 0.0),
            width=width, height=height, tan_half_fov=math.tan(math.radians(camera.fov) / 2),
            aspect=width / height, block_count=self._block_shape,
            block_cells=block_cells_for(self.volume.spacing, self._cells))

    def frame(self, camera: Camera | None = None, size: Sequence[int] = (512, 512), *,
              cancel: Callable[[], bool] | None = None, **settings):
        """One frame, `frame_steps(camera, size, **settings)` rendered to its end: see there
        for the settings (keywords only) and the result. `cancel` is asked between the tiles
        of a big frame; True abandons it (bcl.rendering.tiles.FrameCancelled)."""
        return run_steps(self.frame_steps(camera, size, **settings), cancel)

    def frame_steps(
        self,
        camera: Camera | None = None,
        size: Sequence[int] = (512, 512),
        *,
        return_depth: bool = False,
        **settings: Any,
    ) -> Generator[None, None, np.ndarray | tuple[np.ndarray, np.ndarray]]:
        """One frame in steps: the arguments are checked now (ValueError), and each `next()`
        of the generator returned renders one tile, the last returning the frame (a frame
        predicted to take well under a second is one step; bcl/rendering/tiles.py): an
        (H, W, 4) float32 RGBA image, premultiplied (transparent black where
        the ray shows nothing) and, with `return_depth`, an (H, W) float32 depth (distance
        from the eye along the ray, inf on a miss). `size` is (width, height). The settings
        are the mode's (`Mode.settings`, bcl/rendering/modes.py: each one's type, range and
        default; a setting of another mode is an error), checked by `check_settings`;
        every mode takes `step`, the marching step in world units, and `gradient_delta`, the
        central-difference offset (both default half the smallest spacing); iso and shaded
        dvr take `gradient`, 'analytic' (the filter's exact gradient, the default) or
        'central' (central differences, the paper's). Settings left
        out (or None) take their defaults, some from the data (`volume.statistics`,
        docs/rendering.md, "Defaults"). Per mode:

        - iso: the surface `iso` (default: Otsu's threshold of `a`; 0.5 on Marschner-Lobb),
          alpha 1 on a hit, depth to the hit;
          `refine` adds `refine_steps` bisection steps per hit; `shading` its Blinn-Phong,
          or 'curvature': coloured by the principal curvatures at the hit (from the
          filter's exact Hessian; saturated at radii of curvature <= `curvature_scale`).
        - dvr: emission-absorption through transfer function `tf` (a TransferFunction or
          a preset's name, bcl.preset; default: the preset that fits the volume's
          modality, bcl.rendering.presets), opacity corrected for
          the step; a ray stops once `termination_opacity` opaque; `shading` (default None:
          unshaded) shades each sample with the filter's gradient in the TF's colour; depth
          to the first sample with non-zero opacity. `preintegrated` composites each
          segment from a table of the transfer function integrated between the values at
          its two ends (Engel et al. 2001; made once per transfer function and step, about
          a second in numpy): a coarser step then matches a finer one (docs/rendering.md).
        - mip: the maximum along the ray through `window` = (level, width) in data units
          (grey, alpha 1; default the 0.5th to 99.5th percentile of `a`) or through `tf`'s
          RGBA; depth to the
          first sample reaching the maximum.
        """
        volume, dev = self.volume, self.device
        width, height = _size(size)
        if min(volume.shape) < 2:
            nz, ny, nx = volume.shape
            raise ValueError(f"a {nx} x {ny} x {nz} volume spans no box along some axis; the "
                             f"ray caster needs at least 2 samples along every axis")
        camera = camera if camera is not None else Camera.framing(volume.bounds)
        if not isinstance(camera, Camera):
            raise TypeError(f"camera must be a bcl.Camera, not {type(camera).__name__}")
        mode = self.mode
        settings = check_settings(mode, settings, volume)
        if "tf" in settings:
            settings["tf"] = transfer_function(settings["tf"], volume)
        step, tf, preintegrated = settings["step"], settings.get("tf"), settings.get(
            "preintegrated", False)
        diagonal = math.dist(*zip(*volume.bounds))
        if diagonal / step > MAX_STEPS_PER_RAY:
            raise ValueError(
                f"step {step:g} would take {diagonal / step:.3g} steps across the "
                f"volume (at most {MAX_STEPS_PER_RAY}); use a larger step"
            )
        dev.check_buffer(width * height * 20, f"a {width} x {height} image")
        from ..memory import available_memory

        host = width * height * 20 * 2          # rgba + depth, and the caller's copy
        if host > available_memory():
            raise ValueError(f"a {width} x {height} image needs {host / 2**30:.1f} GiB of host "
                             f"memory, {available_memory() / 2**30:.1f} GiB is available; "
                             f"render a smaller --size")

        lo, hi = self.value_range
        empty = None
        for name in mode.empty_outside_data:
            if not lo <= settings[name] <= hi:
                empty = (f"{name}-value {settings[name]} is outside the data range "
                         f"[{lo:.6g}, {hi:.6g}]")
        if mode.composites and self._transparent(tf, preintegrated):
            empty = f"the transfer function is transparent over the data range [{lo:.6g}, {hi:.6g}]"
        if empty:
            warnings.warn(f"{empty}; the image is empty", stacklevel=3)   # frame's caller
            rgba = np.zeros((height, width, 4), dtype=np.float32)
            depth = np.full((height, width), np.inf, dtype=np.float32)
            return ready((rgba, depth) if return_depth else rgba)

        view = self._view(camera, width, height, settings)
        if self.bricks is not None:
            return self.bricks.frame_steps(view, settings, return_depth)
        kernel, tables = self._frame_program(settings)
        queue = self.queue or dev.queue
        view_buf = cl.Buffer(dev.context, cl.mem_flags.READ_ONLY | cl.mem_flags.COPY_HOST_PTR,
                             hostbuf=view)
        outputs, buffers = self._frame_outputs(width, height)
        dist = self._distances(queue, self._skip_grid, kernel, self._volume_args, view,
                               view_buf, tables)
        args = (*self._volume_args, view_buf, self._blocks, dist, *tables, *buffers)
        plan = TilePlan(row_samples(view), width, self.packet, dev.local_size or 64, self.speed,
                        dev.cl_device.max_compute_units)
        return self._launch(queue, kernel, args, plan, outputs, return_depth)

    def _frame_program(self, settings: dict[str, Any]) -> tuple[cl.Kernel, tuple]:
        """The kernel of a frame's variant and its transfer function's arguments (the table,
        its next-opaque index, the pre-integrated table) on this renderer's device."""
        tf, preintegrated = settings.get("tf"), settings.get("preintegrated", False)
        ratio = settings["step"] / reference_step(tf, self.volume) if tf is not None else None
        table, next_opaque = self._tf_memory(tf, ratio if self.mode.composites else None)
        pre = self._pre_memory(tf, ratio) if preintegrated else self._no_pre
        shade = self.mode.composites and settings["shading"] is not None
        kernel = self._kernel(shade, preintegrated,
                              gradient_kind(settings.get("gradient"), self.filter,
                                            settings.get("shading")))
        return kernel, (table, next_opaque, pre)

    def block_matters(self, **settings: Any) -> np.ndarray | None:
        """Which blocks of the skipping grid can matter to a frame with `settings` (the
        mode's own block test, on the device: bool, (nbz, nby, nbx)); every block for a
        mode that tests its blocks per ray; None without skipping or in bricks. What the
        distance field is made from (bcl/rendering/skipping.py), for tests and benchmarks."""
        if self._skip_grid is None:
            return None
        settings = check_settings(self.mode, settings, self.volume)
        if "tf" in settings:
            settings["tf"] = transfer_function(settings["tf"], self.volume)
        view = self._view(Camera.framing(self.volume.bounds), 1, 1, settings)
        kernel, tables = self._frame_program(settings)
        view_buf = cl.Buffer(self.device.context, cl.mem_flags.READ_ONLY |
                             cl.mem_flags.COPY_HOST_PTR, hostbuf=view)
        return self._skip_grid.matters(self.queue or self.device.queue, kernel,
                                       self._volume_args, view_buf, tables)

    def _distances(self, queue: cl.CommandQueue, grid: SkipGrid | None, kernel: cl.Kernel,
                   volume_args: tuple, view: np.ndarray, view_buf: cl.Buffer,
                   tables: tuple) -> cl.Buffer:
        """The distance field a frame of `kernel` reads from skipping `grid` (a placeholder
        without skipping): bcl/rendering/skipping.py."""
        if grid is None:
            return self._blocks
        return grid.distances(queue, kernel, volume_args, view, view_buf, tables)

    def _frame_outputs(self, width: int, height: int
                       ) -> tuple[tuple[np.ndarray, np.ndarray], tuple[cl.Buffer, cl.Buffer]]:
        """The arrays a frame returns (rgba, depth) and the buffers the kernel writes them
        through. The kernel writes every pixel. On host-memory devices (CPUs) it writes
        straight into the arrays (buffers over them, then a map, as bcl.sample does);
        elsewhere into device buffers kept per size, each tile's pixels read back after it
        (another frame of this size may use the buffers between two tiles)."""
        ctx, mf = self.device.context, cl.mem_flags
        rgba = aligned_empty(height * width * 4, np.float32).reshape(height, width, 4)
        depth = aligned_empty(height * width, np.float32).reshape(height, width)
        if self.device.host_memory:
            return (rgba, depth), (cl.Buffer(ctx, mf.WRITE_ONLY | mf.USE_HOST_PTR, hostbuf=rgba),
                                   cl.Buffer(ctx, mf.WRITE_ONLY | mf.USE_HOST_PTR, hostbuf=depth))
        if (width, height) not in self._outputs:
            self._outputs = {(width, height): (cl.Buffer(ctx, mf.WRITE_ONLY, rgba.nbytes),
                                               cl.Buffer(ctx, mf.WRITE_ONLY, depth.nbytes))}
        return (rgba, depth), self._outputs[(width, height)]

    def _launch(self, queue: cl.CommandQueue, kernel: cl.Kernel, args: tuple, plan: TilePlan,
                outputs: tuple[np.ndarray, np.ndarray], return_depth: bool
                ) -> Generator[None, None, np.ndarray | tuple[np.ndarray, np.ndarray]]:
        """Launch the tiles of `plan`, one per step, into `outputs` (rgba, depth; the
        buffers `args` ends with): the kernel's work-items take their pixels from
        get_global_id(0) plus their first one (the kernel's last argument, not a global
        offset: PoCL compiles one copy of a kernel for launches at offset 0 and another for
        the rest, seconds to minutes for a cubic filter), so a tile is a first work-item
        and a size; its pixels are whole rows (`TilePlan.pixels`). A program's first launch
        includes PoCL's compile: its time teaches the tiles nothing."""
        local = (self.device.local_size,) if self.device.local_size else None
        host = self.device.host_memory
        buffers = args[-2:]
        read = outputs if return_depth else outputs[:1]
        pixels = outputs[1].size
        for start, stop in plan:
            t0 = time.perf_counter()
            compiles = kernel.program.int_ptr not in self._launched
            self.last_event = kernel(queue, (plan.launch_size(start, stop),), local, *args,
                                     np.int32(start))
            if host:
                self.last_event.wait()
            else:
                first, last = plan.pixels(start, stop)
                for buf, out in zip(buffers, read):
                    band = out.reshape(pixels, -1)[first:last]
                    cl.enqueue_copy(queue, band, buf, src_offset=first * band[0].nbytes)
            if compiles:
                self._launched.add(kernel.program.int_ptr)
            else:
                plan.took(time.perf_counter() - t0)
            if stop < plan.end:
                yield
        if host:
            maps = [cl.enqueue_map_buffer(queue, buf, cl.map_flags.READ, 0, (out.size,),
                                          out.dtype, is_blocking=False)[0]
                    for buf, out in zip(buffers, outputs)]
            queue.finish()
            for m in maps:
                m.base.release(queue)
        return outputs if return_depth else outputs[0]

    def _transparent(self, tf: TransferFunction, preintegrated: bool) -> bool:
        """No value the filter can reconstruct has non-zero opacity (the samples' range,
        widened for rounding as the skipping grid; the analytic signal is not bounded by
        its samples, so there only an all-transparent table counts)."""
        if not self.filter.reads_samples:
            return tf.transparent
        lo, hi = self.value_range
        margin = ROUNDING * max(abs(lo), abs(hi))
        return tf.transparent_over(lo - margin, hi + margin, preintegrated)


def render(
    volume: Volume,
    filter: str | None = None,
    iso: float | None = None,
    camera: Camera | None = None,
    size: Sequence[int] = (512, 512),
    step: float | None = None,
    refine: bool | None = None,
    return_depth: bool = False,
    device: Device | None = None,
    storage: str | None = None,
    shading: Shading | str | None = None,
    gradient_delta: float | None = None,
    refine_steps: int | None = None,
    early_termination: bool = True,
    *,
    mode: str = "iso",
    tf: TransferFunction | str | None = None,
    window: Sequence[float] | None = None,
    termination_opacity: float | None = None,
    skipping: bool | None = None,
    preintegrated: bool | None = None,
    gradient: str | None = None,
    curvature_scale: float | None = None,
    curvature_lines: bool | None = None,
):
    """One frame of `Renderer(volume, filter, mode=mode, ...)`: see `Renderer.frame` for the
    arguments and the result. The settings left None are not given: they take the mode's
    defaults (bcl/rendering/modes.py; refine True, refine_steps 8, termination_opacity
    0.99, preintegrated False), and only the mode's own may be given.
    `early_termination=False` marches every ray to its end and
    `skipping=False` visits every block, True jumps where it can (None: where one ray runs
    per work-item, and for dvr and iso; neither changes the image).
    To render many frames of one volume, make a `Renderer` once."""
    renderer = Renderer(
        volume, filter, mode=mode, device=device, storage=storage,
        early_termination=early_termination, skipping=skipping,
    )
    settings = dict(iso=iso, step=step, refine=refine, shading=shading,
                    gradient_delta=gradient_delta, refine_steps=refine_steps, tf=tf,
                    window=window, termination_opacity=termination_opacity,
                    preintegrated=preintegrated, gradient=gradient,
                    curvature_scale=curvature_scale, curvature_lines=curvature_lines)
    return renderer.frame(camera, size, return_depth=return_depth,
                          **{k: v for k, v in settings.items() if v is not None})

"""First-hit iso-surface ray casting of BCC and CC volumes with any filter (cl/render/raycast.cl).

`Renderer` compiles once and renders many frames (reikna's compile-then-call): it builds the
program, uploads the volume and reads the data range when made; `frame` only packs the
camera and launches. `render` is the one-call wrapper.
"""
from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np
import pyopencl as cl

from ..device import Device, resolve
from ..filters.registry import FILTERS, Filter, get_filter
from ..filters.sampling import aligned_empty
from ..kernels.programs import get_kernel
from ..kernels.storage import resolve_storage, upload
from ..kernels.structs import VIEW_DTYPE, c_struct, pack
from ..lattice.volume import CCVolume, Volume
from .analytic import Analytic
from .camera import Camera
from .shading import Shading

MAX_STEPS_PER_RAY = 100_000
MAX_REFINE_STEPS = 64
SKELETON = "rendering/raycast.cl"


def render_filter(volume: Volume, name: str | Filter | None) -> Filter | Analytic:
    """The filter to render with: a name (with parameters, 'cwb-cubic:lam=0.5'), a Filter,
    'analytic', or by default box-linear (BCC) or cc-trilinear (CC)."""
    if name is None:
        name = "cc-trilinear" if isinstance(volume, CCVolume) else "box-linear"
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


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a positive length in world units, got {v}")
    return v


class Renderer:
    """A volume ready to render with one filter on one device: program built, samples
    uploaded, data range known. Cheap to call `frame` on repeatedly (viewer, report)."""

    def __init__(self, volume: Volume, filter: str | Filter | None = None, *,
                 device: Device | None = None, storage: str | None = None,
                 early_termination: bool = True) -> None:
        self.filter = render_filter(volume, filter)
        self.volume = volume
        self.device = dev = resolve(device)
        if isinstance(self.filter, Analytic):
            self.storage = "buffer"   # reads no samples: a placeholder buffer
            self._mem, self._dims = (
                cl.Buffer(dev.context, cl.mem_flags.READ_ONLY, 4),
                np.zeros(4, np.int32),
            )
        else:
            self.storage = resolve_storage(storage, dev)
            dv = upload(volume, self.filter, self.storage, dev)
            self._mem, self._dims = dv.mem, dv.dims
        # Rays per work-item (cl/rendering/raycast.cl): the SIMD width where the ray caster's
        # loops vectorize (buffers on PoCL CPUs); else one, since lanes that march in lockstep
        # past their ray's end only cost time in scalar code (measured: image frames at half
        # the speed with 16 rays per work-item: PoCL's image sampler is a call, as are the
        # analytic signal's sin and cos).
        vectorized = self.storage == "buffer" and not isinstance(self.filter, Analytic)
        self.rays = (dev.simd_width or 1) if vectorized else 1
        defines = (f"BCL_RAYS={self.rays}",)
        defines += () if early_termination else ("BCL_NO_EARLY_EXIT",)
        self._kernel = get_kernel(
            dev,
            self.filter,
            self.storage,
            "bcl_render",
            skeleton=SKELETON,
            defines=defines,
            generated=(c_struct(dev, "bcl_view", VIEW_DTYPE),),
        )
        self.value_range: tuple[float, float] = volume.value_range
        self._outputs: dict[tuple[int, int], tuple[cl.Buffer, cl.Buffer]] = {}
        # The queue frames run on (None: the device's); a benchmark sets one with profiling
        # enabled and reads the kernel's own time from last_event, the last frame's launch.
        self.queue: cl.CommandQueue | None = None
        self.last_event: cl.Event | None = None

    def __repr__(self) -> str:
        label = getattr(self.filter, "label", self.filter.name)
        return (f"bcl.Renderer({self.volume!r}, {label!r}, {self.storage}, "
                f"{self.device.name!r})")

    def _view(
        self,
        camera: Camera,
        iso: float,
        step: float,
        delta: float,
        refine_steps: int,
        width: int,
        height: int,
        shading: Shading,
    ) -> np.ndarray:
        # Every position is made relative to the volume's origin here, in float64, before
        # the kernel's float32 (a volume far from 0 would otherwise lose its sub-sample
        # positions); the kernel then sees a zero origin. Depths are unchanged. The analytic
        # signal is evaluated at world positions, so its frame stays the world's.
        f, r, u = camera.basis()
        world = isinstance(self.filter, Analytic)
        o = np.zeros(3) if world else np.asarray(self.volume.origin, dtype=np.float64)
        lo, hi = (np.array(b, dtype=np.float64) - o for b in zip(*self.volume.bounds))
        s = shading
        return pack(
            VIEW_DTYPE,
            eye=np.asarray(camera.eye, dtype=np.float64) - o,
            forward=f,
            right=r,
            up=u,
            box_lo=lo,
            box_hi=hi,
            origin=self.volume.origin if world else (0.0, 0.0, 0.0),
            inv_spacing=[1.0 / h for h in self.volume.spacing],
            march=(iso, step, delta, refine_steps),
            image=(width, height, math.tan(math.radians(camera.fov) / 2), width / height),
            material=(s.ambient, s.diffuse, s.specular, s.shininess),
            color=s.color,
        )

    def frame(
        self,
        camera: Camera | None = None,
        size: Sequence[int] = (512, 512),
        iso: float = 0.5,
        step: float | None = None,
        refine: bool = True,
        return_depth: bool = False,
        shading: Shading | None = None,
        gradient_delta: float | None = None,
        refine_steps: int = 8,
    ):
        """The iso-surface `iso`: an (H, W, 4) float32 RGBA image (alpha 0 where the ray
        misses) and, with `return_depth`, an (H, W) float32 depth (eye-to-hit distance along
        the ray, inf on a miss). `size` is (width, height); `step` the marching step in world
        units (default half the smallest spacing); `gradient_delta` the central-difference
        offset (default half the smallest spacing). `refine` adds `refine_steps` bisection
        steps per hit."""
        volume, dev = self.volume, self.device
        width, height = _size(size)
        if min(volume.shape) < 2:
            nz, ny, nx = volume.shape
            raise ValueError(f"a {nx} x {ny} x {nz} volume spans no box along some axis; the "
                             f"ray caster needs at least 2 samples along every axis")
        camera = camera if camera is not None else Camera.framing(volume.bounds)
        if not isinstance(camera, Camera):
            raise TypeError(f"camera must be a bcl.Camera, not {type(camera).__name__}")
        shading = shading or Shading()
        hmin = min(volume.spacing)
        step = _positive("step", 0.5 * hmin if step is None else step)
        delta = _positive(
            "gradient_delta", 0.5 * hmin if gradient_delta is None else gradient_delta
        )
        diagonal = math.dist(*zip(*volume.bounds))
        if diagonal / step > MAX_STEPS_PER_RAY:
            raise ValueError(
                f"step {step} would take {diagonal / step:.0f} steps across the "
                f"volume (at most {MAX_STEPS_PER_RAY}); use a larger step"
            )
        if (
            isinstance(refine_steps, bool)
            or not isinstance(refine_steps, (int, np.integer))
            or not 0 <= refine_steps <= MAX_REFINE_STEPS
        ):
            raise ValueError(
                f"refine_steps must be a whole number in [0, {MAX_REFINE_STEPS}], "
                f"got {refine_steps!r}"
            )
        iso = float(iso)
        if not math.isfinite(iso):
            raise ValueError(f"iso must be a finite number, got {iso}")
        dev.check_buffer(width * height * 20, f"a {width} x {height} image")
        from ..conversion.pipeline import available_memory

        host = width * height * 20 * 2          # rgba + depth, and the caller's copy
        if host > available_memory():
            raise ValueError(f"a {width} x {height} image needs {host / 2**30:.1f} GiB of host "
                             f"memory, {available_memory() / 2**30:.1f} GiB is available; "
                             f"render a smaller --size")

        lo, hi = self.value_range
        if not lo <= iso <= hi:
            warnings.warn(
                f"iso-value {iso} is outside the data range [{lo:.6g}, {hi:.6g}]; "
                f"the image is empty",
                stacklevel=2,
            )
            rgba = np.zeros((height, width, 4), dtype=np.float32)
            depth = np.full((height, width), np.inf, dtype=np.float32)
            return (rgba, depth) if return_depth else rgba

        view = self._view(
            camera, iso, step, delta, refine_steps if refine else 0, width, height, shading
        )
        ctx, mf = dev.context, cl.mem_flags
        queue = self.queue or dev.queue
        view_buf = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=view)
        # The kernel writes every pixel. On host-memory devices (CPUs) it writes straight into
        # the arrays returned (buffers over them, then a map, as bcl.sample does); elsewhere
        # into device buffers kept per size, read back after.
        rgba = aligned_empty(height * width * 4, np.float32).reshape(height, width, 4)
        depth = aligned_empty(height * width, np.float32).reshape(height, width)
        if dev.host_memory:
            rgba_buf = cl.Buffer(ctx, mf.WRITE_ONLY | mf.USE_HOST_PTR, hostbuf=rgba)
            depth_buf = cl.Buffer(ctx, mf.WRITE_ONLY | mf.USE_HOST_PTR, hostbuf=depth)
        else:
            if (width, height) not in self._outputs:
                self._outputs = {
                    (width, height): (
                        cl.Buffer(ctx, mf.WRITE_ONLY, rgba.nbytes),
                        cl.Buffer(ctx, mf.WRITE_ONLY, depth.nbytes),
                    )
                }
            rgba_buf, depth_buf = self._outputs[(width, height)]
        items = -(-width * height // self.rays)
        group = dev.local_size or 64
        local = (dev.local_size,) if dev.local_size else None
        self.last_event = self._kernel(queue, (-(-items // group) * group,), local, self._mem,
                                       self._dims, view_buf, rgba_buf, depth_buf)
        if dev.host_memory:
            maps = [cl.enqueue_map_buffer(queue, b, cl.map_flags.READ, 0, (a.size,), a.dtype,
                                          is_blocking=False)[0]
                    for b, a in ((rgba_buf, rgba), (depth_buf, depth))]
            queue.finish()
            for m in maps:
                m.base.release(queue)
        else:
            cl.enqueue_copy(queue, rgba, rgba_buf)
            cl.enqueue_copy(queue, depth, depth_buf)
        return (rgba, depth) if return_depth else rgba


def render(
    volume: Volume,
    filter: str | None = None,
    iso: float = 0.5,
    camera: Camera | None = None,
    size: Sequence[int] = (512, 512),
    step: float | None = None,
    refine: bool = True,
    return_depth: bool = False,
    device: Device | None = None,
    storage: str | None = None,
    shading: Shading | None = None,
    gradient_delta: float | None = None,
    refine_steps: int = 8,
    early_termination: bool = True,
):
    """One frame of `Renderer(volume, filter, ...)`: see `Renderer.frame` for the arguments
    and the result. `early_termination=False` marches every ray to its end (for testing).
    To render many frames of one volume, make a `Renderer` once."""
    renderer = Renderer(
        volume, filter, device=device, storage=storage, early_termination=early_termination
    )
    return renderer.frame(
        camera, size, iso, step, refine, return_depth, shading, gradient_delta, refine_steps
    )

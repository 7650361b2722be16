"""First-hit iso-surface ray casting of BCC and CC volumes with any filter (cl/render.cl)."""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pyopencl as cl

from .camera import Camera
from .device import Device, resolve
from .filters import ANALYTIC, FILTERS, Filter, get_filter
from .programs import get_kernel
from .sampling import check_storage
from .signals import MarschnerLobb
from .storage import check_volume_kind, upload
from .volume import BCCVolume, CCVolume

MAX_STEPS_PER_RAY = 100_000


@dataclass(frozen=True)
class Shading:
    """Blinn-Phong with a head light."""

    ambient: float = 0.15
    diffuse: float = 0.75
    specular: float = 0.35
    shininess: float = 40.0
    color: tuple[float, float, float] = (0.92, 0.78, 0.55)


def render_filter(volume: BCCVolume | CCVolume, name: str | None) -> Filter:
    """The filter to render with: `name`, 'analytic', or by default box-linear (BCC) or
    cc-trilinear (CC)."""
    if name is None:
        name = "cc-trilinear" if isinstance(volume, CCVolume) else "box-linear"
    if name == ANALYTIC.name:
        if not isinstance(volume, (BCCVolume, CCVolume)):
            raise TypeError(f"volume must be a bcl.BCCVolume or bcl.CCVolume, not {type(volume).__name__}")
        if not isinstance(volume.signal, MarschnerLobb):
            raise ValueError("filter 'analytic' needs a volume whose analytic signal the kernel knows: "
                             "one made by bcl.datasets.marschner_lobb or marschner_lobb_cc")
        return ANALYTIC
    if name not in FILTERS:
        raise ValueError(f"unknown filter {name!r}; valid filters: {', '.join([*FILTERS, 'analytic'])}")
    f = get_filter(name)
    check_volume_kind(volume, f)
    return f


def _size(size: Sequence[int]) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise ValueError(f"size must be (width, height), got {size!r}") from None
    if w < 1 or h < 1 or (w, h) != tuple(size):
        raise ValueError(f"size must be two positive integers (width, height), got {size!r}")
    return w, h


def _view(volume, camera: Camera, iso: float, step: float, delta: float, refine_steps: int,
          width: int, height: int, shading: Shading) -> np.ndarray:
    f, r, u = camera.basis()
    (x0, x1), (y0, y1), (z0, z1) = volume.bounds
    rows = [
        (*camera.eye, 0), (*f, 0), (*r, 0), (*u, 0),
        (x0, y0, z0, 0), (x1, y1, z1, 0),
        (*volume.origin, 0), (*(1.0 / h for h in volume.spacing), 0),
        (iso, step, delta, refine_steps),
        (width, height, math.tan(math.radians(camera.fov) / 2), width / height),
        (shading.ambient, shading.diffuse, shading.specular, shading.shininess),
        (*shading.color, 0),
    ]
    return np.array(rows, dtype=np.float32)


def render(volume: BCCVolume | CCVolume, filter: str | None = None, iso: float = 0.5,
           camera: Camera | None = None, size: Sequence[int] = (512, 512),
           step: float | None = None, refine: bool = True, return_depth: bool = False,
           device: Device | None = None, storage: str | None = None,
           shading: Shading | None = None, gradient_delta: float | None = None,
           refine_steps: int = 8, early_termination: bool = True):
    """Render the iso-surface `iso` of `volume`: an (H, W, 4) float32 RGBA image (alpha 0 where
    the ray misses) and, with `return_depth`, an (H, W) float32 depth (eye-to-hit distance
    along the ray, inf on a miss). `size` is (width, height); `step` the marching step in
    world units (default half the smallest spacing); `gradient_delta` the central-difference
    offset (default half the smallest spacing). `refine` adds `refine_steps` bisection steps
    per hit. `early_termination=False` marches every ray to its end (for testing)."""
    f = render_filter(volume, filter)
    dev = resolve(device)
    width, height = _size(size)
    camera = camera if camera is not None else Camera.framing(volume.bounds)
    if not isinstance(camera, Camera):
        raise TypeError(f"camera must be a bcl.Camera, not {type(camera).__name__}")
    shading = shading or Shading()
    hmin = min(volume.spacing)
    step = 0.5 * hmin if step is None else float(step)
    delta = 0.5 * hmin if gradient_delta is None else float(gradient_delta)
    for name, v in (("step", step), ("gradient_delta", delta)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive length in world units, got {v}")
    diagonal = math.dist(*zip(*volume.bounds))
    if diagonal / step > MAX_STEPS_PER_RAY:
        raise ValueError(f"step {step} would take {diagonal / step:.0f} steps across the volume "
                         f"(at most {MAX_STEPS_PER_RAY}); use a larger step")
    iso = float(iso)
    if not math.isfinite(iso):
        raise ValueError(f"iso must be a finite number, got {iso}")
    nbytes = width * height * 20
    dev.check_buffer(nbytes, f"a {width} x {height} image")

    rgba = np.zeros((height, width, 4), dtype=np.float32)
    depth = np.full((height, width), np.inf, dtype=np.float32)
    lo = min(float(volume.a.min()), float(getattr(volume, "b", volume.a).min()))
    hi = max(float(volume.a.max()), float(getattr(volume, "b", volume.a).max()))
    if not lo <= iso <= hi:
        warnings.warn(f"iso-value {iso} is outside the data range [{lo:.6g}, {hi:.6g}]; "
                      f"the image is empty", stacklevel=2)
        return (rgba, depth) if return_depth else rgba

    defines: list[str] = [] if early_termination else ["BCL_NO_EARLY_EXIT"]
    ctx, queue = dev.context, dev.queue
    mf = cl.mem_flags
    if f is ANALYTIC:
        st = "buffer"
        defines += ["BCL_SIGNAL", f"BCL_ML_FM={volume.signal.fm!r}f",
                    f"BCL_ML_ALPHA={volume.signal.alpha!r}f"]
        mem, dims = cl.Buffer(ctx, mf.READ_ONLY, 4), np.zeros(4, np.int32)
    else:
        st = check_storage(storage, dev)
        dv = upload(volume, f, st, dev)
        mem, dims = dv.mem, dv.dims
    kernel = get_kernel(dev, f, st, "bcl_render", skeleton="render.cl", defines=tuple(defines))
    view = _view(volume, camera, iso, step, delta, refine_steps if refine else 0, width, height, shading)
    view_buf = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=view)
    rgba_buf = cl.Buffer(ctx, mf.WRITE_ONLY, rgba.nbytes)
    depth_buf = cl.Buffer(ctx, mf.WRITE_ONLY, depth.nbytes)
    global_size = (-(-width // 8) * 8, -(-height // 8) * 8)
    kernel(queue, global_size, None, mem, dims, view_buf, rgba_buf, depth_buf)
    cl.enqueue_copy(queue, rgba, rgba_buf)
    cl.enqueue_copy(queue, depth, depth_buf)
    return (rgba, depth) if return_depth else rgba

"""Evaluate a filter at arbitrary world points: one kernel launch per chunk, no per-point Python.

Precision: points are world coordinates in float64 on the host; the volume's origin is
subtracted there, in float64, before the cast to float32 for the device (a volume far from 0,
say at 1e5, would otherwise lose its sub-sample positions in the cast: issue 13 item 8). The
kernel then sees points relative to the origin and a zero origin.

Border behaviour: outside its samples each sub-lattice is extended by clamping its indices
(clamp-to-edge), and the filter is applied to that extended lattice, so every point has a
finite, well-defined value.
"""
from __future__ import annotations

from typing import Any

import numpy as np
import pyopencl as cl

from ..device import Device, resolve
from ..kernels.programs import get_kernel
from ..kernels.storage import DeviceVolume, resolve_storage, upload
from ..lattice.volume import Volume
from .registry import Filter, get_filter

CHUNK = 1 << 20  # points per launch: bounds device memory to 16 MiB for any N


F32_MAX = float(np.finfo(np.float32).max)


def check_points(points: Any) -> np.ndarray:
    """(N, 3) finite float64 world points (x, y, z) within float32 range, or a clear error.
    (`run_filter` makes them relative to the volume's origin and float32.)"""
    p = np.asarray(points)
    if p.dtype == object or not (
        np.issubdtype(p.dtype, np.integer) or np.issubdtype(p.dtype, np.floating)
    ):
        raise TypeError(f"points must hold real numbers, not dtype {p.dtype}")
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(
            f"points must have shape (N, 3) holding world (x, y, z), got shape {p.shape}"
        )
    p = np.ascontiguousarray(p, dtype=np.float64)
    finite = np.isfinite(p)
    if not finite.all():
        raise ValueError("points hold NaN or inf; every point needs finite coordinates")
    big = np.abs(p) > F32_MAX
    if big.any():
        i = int(np.argwhere(big)[0][0])
        raise ValueError(f"point {i} {tuple(p[i].tolist())} is finite but outside float32 "
                         f"range (|coordinate| <= {F32_MAX:.4g}), which the device computes in")
    return p


def relative_points(points: np.ndarray, origin) -> np.ndarray:
    """float32 (N, 3) points - origin, subtracted in float64; a clear error where the
    difference leaves float32 range."""
    rel = np.asarray(points, dtype=np.float64) - np.asarray(origin, dtype=np.float64)
    if np.any(np.abs(rel) > F32_MAX):
        raise ValueError(f"points lie more than {F32_MAX:.4g} from the volume's origin "
                         f"{tuple(origin)}, outside float32 range")
    return np.ascontiguousarray(rel, dtype=np.float32)


def placement_args(volume: Volume, relative: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(origin, 1 / spacing) as cl float4 kernel arguments; with `relative` the origin is 0,
    for points already made relative to it (`relative_points`, as `run_filter` does)."""
    origin = np.array([*((0.0, 0.0, 0.0) if relative else volume.origin), 0.0], dtype=np.float32)
    inv_h = np.array([1.0 / h for h in volume.spacing] + [0.0], dtype=np.float32)
    return origin, inv_h


def launch(
    device: Device,
    kernel: cl.Kernel,
    dv: DeviceVolume,
    placement,
    pts_buf: cl.Buffer,
    out_buf: cl.Buffer,
    n: int,
    cnt_buf: cl.Buffer | None = None,
) -> cl.Event:
    """Enqueue one bcl_sample launch over n points already on the device."""
    args = [dv.mem, dv.dims, *placement, pts_buf, out_buf, np.uint32(n)]
    if cnt_buf is not None:
        args.append(cnt_buf)
    global_size = ((n + 63) // 64) * 64
    return kernel(device.queue, (global_size,), None, *args)


def run_filter(
    volume: Volume,
    points: np.ndarray,
    f: Filter,
    device: Device,
    storage: str,
    count_fetches: bool = False,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Values (and per-point fetch counts) of filter f at checked world points (float32 or
    float64), chunk by chunk, each chunk made relative to the origin in float64."""
    f.check_volume(volume)
    dv = upload(volume, f, storage, device)
    kernel = get_kernel(device, f, storage, "bcl_sample", count_fetches=count_fetches)
    ctx, queue = device.context, device.queue
    n = len(points)
    out = np.empty(n, dtype=np.float32)
    counts = np.empty(n, dtype=np.int32) if count_fetches else None
    if n == 0:
        return out, counts
    chunk = min(n, CHUNK)
    mf = cl.mem_flags
    pts_buf = cl.Buffer(ctx, mf.READ_ONLY, chunk * 12)
    out_buf = cl.Buffer(ctx, mf.WRITE_ONLY, chunk * 4)
    cnt_buf = cl.Buffer(ctx, mf.WRITE_ONLY, chunk * 4) if count_fetches else None
    placement = placement_args(volume, relative=True)
    for start in range(0, n, chunk):
        m = min(chunk, n - start)
        rel = relative_points(points[start : start + m], volume.origin)
        cl.enqueue_copy(queue, pts_buf, rel)
        launch(device, kernel, dv, placement, pts_buf, out_buf, m, cnt_buf)
        cl.enqueue_copy(queue, out[start : start + m], out_buf, is_blocking=False)
        if count_fetches:
            cl.enqueue_copy(queue, counts[start : start + m], cnt_buf, is_blocking=False)
    queue.finish()
    return out, counts


def sample(
    volume: Volume,
    points: Any,
    filter: str | Filter = "box-linear",
    device: Device | None = None,
    storage: str | None = None,
) -> np.ndarray:
    """Reconstruct `volume` with `filter` at world points `(N, 3)` (x, y, z): float32 `(N,)`.

    `filter` is a name of bcl.FILTERS, optionally with parameters ('cwb-cubic:lam=0.25'),
    or a bcl.Filter (bcl.FILTERS['cwb-cubic'].with_params(lam=0.25)).

    `storage` picks how the volume sits on the device: 'image' (image3d_t, texture
    sampling), 'buffer' (interpolation written out over global memory) or 'auto' (default:
    images on GPUs, buffers elsewhere)."""
    f = get_filter(filter)
    dev = resolve(device)
    pts = check_points(points)
    return run_filter(volume, pts, f, dev, resolve_storage(storage, dev))[0]


def count_fetches(
    volume: Volume,
    points: Any,
    filter: str | Filter,
    device: Device | None = None,
    storage: str | None = None,
) -> np.ndarray:
    """Texture lookups each evaluation performed, from a build of the filter that counts them."""
    f = get_filter(filter)
    dev = resolve(device)
    return run_filter(
        volume, check_points(points), f, dev, resolve_storage(storage, dev), count_fetches=True
    )[1]

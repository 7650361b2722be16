"""Evaluate a filter at arbitrary world points: one kernel launch per chunk, no per-point Python.

Border behaviour: outside its samples each sub-lattice is extended by clamping its indices
(clamp-to-edge), and the filter is applied to that extended lattice, so every point has a
finite, well-defined value.
"""
from __future__ import annotations

import weakref
from typing import Any

import numpy as np
import pyopencl as cl

from ..device import Device, resolve
from ..kernels.precision import check_precision, precision_defines
from ..kernels.programs import get_kernel
from ..kernels.storage import DeviceVolume, placement_args, resolve_storage, upload
from ..lattice.volume import Volume
from .registry import FILTERS, Filter, get_filter

CHUNK = 1 << 20  # points per launch through device buffers: 16 MiB of them for any N
HOST_CHUNK = 1 << 26  # points per launch where buffers are made over host memory (uint n)
ALIGN = 128  # bytes: the result arrays start on this boundary (PoCL's base address alignment)


NONFINITE = "points hold NaN or inf; every point needs finite coordinates"


F32_MAX = float(np.finfo(np.float32).max)


def check_points(points: Any, finite: bool = True) -> np.ndarray:
    """(N, 3) world points (x, y, z), or a clear error: float32 points as they are (the
    kernel subtracts the origin; their own precision is float32 anyway), anything else as
    float64, to be made relative to the origin on the host (`relative_points`), so that a
    volume far from the world origin keeps its precision. With `finite`, NaN and inf are
    refused here (bcl.sample leaves that to the kernel for float32 points, which reads them
    anyway)."""
    p = np.asarray(points)
    if p.dtype == object or not (
        np.issubdtype(p.dtype, np.integer) or np.issubdtype(p.dtype, np.floating)
    ):
        raise TypeError(f"points must hold real numbers, not dtype {p.dtype}")
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(
            f"points must have shape (N, 3) holding world (x, y, z), got shape {p.shape}"
        )
    if p.dtype == np.float32:
        p = np.ascontiguousarray(p)
        if finite and not np.all(np.isfinite(p)):
            raise ValueError(NONFINITE)
        return p
    p = np.ascontiguousarray(p, dtype=np.float64)
    for start in range(0, len(p), CHUNK):   # per chunk: no temporary the size of p
        part = p[start:start + CHUNK]
        lo, hi = (part.min(), part.max()) if len(part) else (0.0, 0.0)   # NaN: both NaN
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise ValueError(NONFINITE)
        if max(-lo, hi) > F32_MAX:   # where, looked for only then
            i = start + int(np.argwhere(np.abs(part) > F32_MAX)[0][0])
            raise ValueError(f"point {i} {tuple(p[i].tolist())} is finite but outside float32 "
                             f"range (|coordinate| <= {F32_MAX:.4g}), which the device "
                             f"computes in")
    return p


# Floats per point in bcl_sample's output, per derivative order (cl/sample.cl): the value;
# and d/dx, d/dy, d/dz; and h_xx, h_yy, h_zz, h_xy, h_xz, h_yz.
OUTPUT_WIDTH = {0: 1, 1: 4, 2: 10}


def check_derivatives(f: Filter, derivatives: Any) -> int:
    """The derivative order asked for (0, 1 or 2), or a ValueError: another value, or an order
    the filter has no exact kernel for (never a silent finite difference)."""
    if isinstance(derivatives, (bool, np.bool_)) or not isinstance(derivatives, (int, np.integer)) \
            or int(derivatives) not in OUTPUT_WIDTH:
        raise ValueError(f"derivatives must be 0 (values), 1 (and gradients) or 2 (and Hessians), "
                         f"got {derivatives!r}")
    order = int(derivatives)
    if order > f.derivatives:
        having = [n for n, g in FILTERS.items() if g.derivatives >= order]
        why = ("it is piecewise linear or trilinear: its gradient jumps across its pieces' "
               "faces, so it has no second derivatives" if f.derivatives == 1
               else "its kernel has no exact derivative")
        raise ValueError(f"filter {f.name!r} cannot give derivatives={order}: {why}; filters "
                         f"that can: {', '.join(having)}")
    return order


def relative_points(points: np.ndarray, origin) -> np.ndarray:
    """float32 (N, 3) points - origin, subtracted in float64; a clear error where the
    difference leaves float32 range."""
    rel = np.asarray(points, dtype=np.float64) - np.asarray(origin, dtype=np.float64)
    if len(rel) and max(-rel.min(), rel.max()) > F32_MAX:
        raise ValueError(f"points lie more than {F32_MAX:.4g} from the volume's origin "
                         f"{tuple(origin)}, outside float32 range")
    return np.ascontiguousarray(rel, dtype=np.float32)


def launch(
    device: Device,
    kernel: cl.Kernel,
    dv: DeviceVolume,
    placement,
    pts_buf: cl.Buffer,
    out_buf: cl.Buffer,
    n: int,
    cnt_buf: cl.Buffer | None = None,
    queue: cl.CommandQueue | None = None,
    status_buf: cl.Buffer | None = None,
) -> cl.Event:
    """Enqueue one bcl_sample launch over n points already on the device (on device.queue,
    or `queue`, e.g. one with profiling enabled). The kernel sets the int in `status_buf` to
    1 if a point is not finite (it never clears it); without one, a scratch int of the
    device's is used and the flag is not looked at."""
    if status_buf is None:
        status_buf = _scratch.get(device)
        if status_buf is None:
            status_buf = _scratch[device] = cl.Buffer(device.context, cl.mem_flags.READ_WRITE, 4)
    args = [*dv.args, *placement, pts_buf, out_buf, np.uint32(n), status_buf]
    if cnt_buf is not None:
        args.append(cnt_buf)
    local = (device.local_size,) if device.local_size else None
    return kernel(queue or device.queue, (device.work_items(n),), local, *args)


_scratch: weakref.WeakKeyDictionary[Device, cl.Buffer] = weakref.WeakKeyDictionary()


def run_filter(
    volume: Volume,
    points: np.ndarray,
    f: Filter,
    device: Device,
    storage: str,
    count_fetches: bool = False,
    precision: str = "float32",
    derivatives: int = 0,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Values (and per-point fetch counts) of filter f at points from check_points (finite or
    not: a NaN or inf raises ValueError here, found by the kernel), chunk by chunk; with
    `derivatives` (checked by check_derivatives) (n, 4) or (n, 10) rows of value and
    derivatives."""
    f.check_volume(volume)
    dv = upload(volume, f, storage, device, precision)
    order = (f"BCL_DERIVATIVES={derivatives}",) if derivatives else ()
    kernel = get_kernel(device, f, storage, "bcl_sample", count_fetches=count_fetches,
                        defines=(*precision_defines(precision), *order))
    n = len(points)
    width = OUTPUT_WIDTH[derivatives]
    out = aligned_empty(n * width, np.float32)
    out = out.reshape(n, width) if derivatives else out
    counts = aligned_empty(n, np.int32) if count_fetches else None
    if n == 0:
        return out, counts
    relative = points.dtype != np.float32
    if relative:   # float64 points: the origin subtracted here, in float64, chunk by chunk
        chunks = Chunks(points, CHUNK, lambda p: relative_points(p, volume.origin))
    else:
        chunks = Chunks(points, HOST_CHUNK if device.host_memory else CHUNK)
    # in place: the caller's own float32 points; converted chunks go through one buffer
    # (the driver kept a copy of every chunk made over host memory: 0.5 x the input)
    run = _run_in_place if device.host_memory and not chunks.converted else _run_copied
    if run(device, kernel, dv, placement_args(volume, relative), chunks, out, counts):
        raise ValueError(NONFINITE)
    return out, counts


class Chunks:
    """The points a launch takes, `size` at a time, each made float32 by `prepare` only when
    its launch comes (float64 points converted all at once held three copies of them: 7.3
    GiB for 2.3 GiB of points)."""

    def __init__(self, points: np.ndarray, size: int, prepare=None) -> None:
        self.points, self.size, self.prepare = points, size, prepare or (lambda p: p)
        self.converted = prepare is not None   # each chunk a new array (else a view)

    def __iter__(self):
        """(start, stop, float32 (stop - start, 3) points) per chunk."""
        for start in range(0, len(self.points), self.size):
            stop = min(start + self.size, len(self.points))
            yield start, stop, self.prepare(self.points[start:stop])


def aligned_empty(n: int, dtype, align: int = ALIGN) -> np.ndarray:
    """An uninitialised (n,) array whose data starts on an `align`-byte boundary (what
    OpenCL asks of host memory a buffer is made over, CL_DEVICE_MEM_BASE_ADDR_ALIGN)."""
    dtype = np.dtype(dtype)
    raw = np.empty(n * dtype.itemsize + align, np.uint8)
    skip = -raw.ctypes.data % align
    return raw[skip : skip + n * dtype.itemsize].view(dtype)


def _run_in_place(device, kernel, dv, placement, points, out, counts) -> bool:
    """Host-memory devices (CPUs): buffers made over the caller's points and over the result
    arrays (CL_MEM_USE_HOST_PTR), which such a driver reads and writes in place: no copies,
    no staging buffers. A map after the launches makes the results visible to the host, as
    OpenCL requires (on PoCL it copies nothing). True if a point was not finite."""
    ctx, queue, mf = device.context, device.queue, cl.mem_flags
    status = aligned_empty(1, np.int32)
    status[0] = 0
    status_buf = cl.Buffer(ctx, mf.READ_WRITE | mf.USE_HOST_PTR, hostbuf=status)
    bufs = [status_buf]
    for start, stop, pts in points:
        pts_buf = cl.Buffer(ctx, mf.READ_ONLY | mf.USE_HOST_PTR, hostbuf=pts)
        outs = [cl.Buffer(ctx, mf.WRITE_ONLY | mf.USE_HOST_PTR, hostbuf=a[start:stop])
                for a in (out, counts) if a is not None]
        launch(device, kernel, dv, placement, pts_buf, outs[0], stop - start, *outs[1:],
               status_buf=status_buf)
        bufs += outs
    maps = [cl.enqueue_map_buffer(queue, b, cl.map_flags.READ, 0, (b.size // 4,), np.int32,
                                  is_blocking=False)[0] for b in bufs]
    queue.finish()
    bad = bool(status[0])
    for m in maps:
        m.base.release(queue)
    return bad


def _run_copied(device, kernel, dv, placement, points, out, counts) -> bool:
    """Other devices: chunks of CHUNK points through device buffers made once per call. True
    if a point was not finite."""
    ctx, queue, mf = device.context, device.queue, cl.mem_flags
    chunk = min(len(points.points), points.size)
    status = np.zeros(1, np.int32)
    status_buf = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=status)
    pts_buf = cl.Buffer(ctx, mf.READ_ONLY, chunk * 12)
    width = out.shape[1] if out.ndim == 2 else 1   # floats per point (OUTPUT_WIDTH)
    out_buf = cl.Buffer(ctx, mf.WRITE_ONLY, chunk * 4 * width)
    cnt_buf = cl.Buffer(ctx, mf.WRITE_ONLY, chunk * 4) if counts is not None else None
    for start, stop, pts in points:
        m = stop - start
        cl.enqueue_copy(queue, pts_buf, pts)   # blocking: pts may go after
        launch(device, kernel, dv, placement, pts_buf, out_buf, m, cnt_buf, status_buf=status_buf)
        cl.enqueue_copy(queue, out[start : start + m], out_buf, is_blocking=False)
        if counts is not None:
            cl.enqueue_copy(queue, counts[start : start + m], cnt_buf, is_blocking=False)
    cl.enqueue_copy(queue, status, status_buf)   # blocking: after everything before it
    return bool(status[0])


def sample(
    volume: Volume,
    points: Any,
    filter: str | Filter = "box-linear",
    device: Device | None = None,
    storage: str | None = None,
    precision: str = "float32",
    derivatives: int = 0,
) -> np.ndarray:
    """Reconstruct `volume` with `filter` at world points `(N, 3)` (x, y, z): float32 `(N,)`.

    `derivatives=1` gives `(N, 4)`: the value, d/dx, d/dy, d/dz; `derivatives=2` gives
    `(N, 10)`: also h_xx, h_yy, h_zz, h_xy, h_xz, h_yz; in world units, from the filter's
    own exact derivative in its kernel (`bcl.FILTERS[n].derivatives`, docs/filters.md).

    `filter` is a name of bcl.FILTERS, optionally with parameters ('cwb-cubic:lam=0.25'),
    or a bcl.Filter (bcl.FILTERS['cwb-cubic'].with_params(lam=0.25)).

    `storage` picks how the volume sits on the device: 'image' (image3d_t, texture
    sampling), 'buffer' (interpolation written out over global memory) or 'auto' (default:
    images on GPUs, buffers elsewhere). `precision` is how the samples are stored there:
    'float32' (default), 'unorm16' (16 bits over the volume's range) or 'half'
    (bcl/kernels/precision.py)."""
    f = get_filter(filter)
    order = check_derivatives(f, derivatives)
    dev = resolve(device)
    pts = check_points(points, finite=False)
    return run_filter(volume, pts, f, dev, resolve_storage(storage, dev),
                      precision=check_precision(precision), derivatives=order)[0]


def count_fetches(
    volume: Volume,
    points: Any,
    filter: str | Filter,
    device: Device | None = None,
    storage: str | None = None,
    derivatives: int = 0,
) -> np.ndarray:
    """Texture lookups each evaluation performed (of the value, or with `derivatives` of the
    value and its derivatives), from a build of the filter that counts them. On buffers (the
    CPU default) a tricubic filter counts its 64 nearest reads per coset
    (`Filter.buffer_reads`), on images the paper's linear fetches."""
    f = get_filter(filter)
    order = check_derivatives(f, derivatives)
    dev = resolve(device)
    return run_filter(volume, check_points(points, finite=False), f, dev,
                      resolve_storage(storage, dev), count_fetches=True, derivatives=order)[1]

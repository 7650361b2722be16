"""Storage: how a volume sits on the device (image or buffer), which one to use, and the upload.

Image layouts (all float32, clamp-to-edge), cl/storage/image.h:
- "rg": a two-channel image (nx, ny, nz), channel x = a, channel y = b (RGBA with z, w = 0
  on devices without two-channel float images, such as PoCL);
- "rgba": a four-channel image (nx, ny, nz) of an FCC volume, channel s = coset s: one memory
  object per volume as on BCC (so the kernels' volume argument and every cache stay as they
  are), and one texture read gives a coset's trilinear fetch; the cosets share one shape, so
  no texel is padding (one image per coset would need four image arguments per kernel);
- "interleaved": a one-channel image (nx, ny, cosets x nz), slice cosets x k + s = coset s's
  slice k (BCC: slice 2k = a[k], slice 2k + 1 = b[k]);
- "cc": a one-channel image (nx, ny, nz) of the CC data.
Buffer layout (cl/storage/buffer.h): one float buffer of the cosets' planes one after another
([a, b] on BCC, [a] on CC, [c0, c1, c2, c3] on FCC), each [z][y][x].
The kernels find coset s at its offset from the lattice's descriptor (bcl.LATTICES), whose
table `storage_defines` passes to the build.
Either storage holds float32, unorm16 or half samples (bcl/kernels/precision.py).
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pyopencl as cl

from ..device import Device
from ..errors import DeviceError
from ..lattice.lattices import LATTICES
from ..lattice.volume import Volume
from .precision import check_precision, encode

STORAGES = ("image", "buffer")


@dataclass
class DeviceVolume:
    """A volume's samples on one device, as a kernel takes them."""

    mem: cl.MemoryObject
    dims: np.ndarray  # cl int4 (nx, ny, nz, 0)
    quant: np.ndarray | None = None  # cl float2 (offset, scale) of unorm16 samples

    @property
    def args(self) -> tuple:
        """The kernel arguments BCL_VOLUME_KERNEL_PARAMS stands for (cl/common.h)."""
        return (self.mem, self.dims) if self.quant is None else (self.mem, self.dims, self.quant)


def placement_args(volume: Volume, relative: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(origin, 1 / spacing) as cl float4 kernel arguments; with `relative` the origin is 0,
    for points already made relative to it (`relative_points`, as `run_filter` does)."""
    origin = np.array([*((0.0, 0.0, 0.0) if relative else volume.origin), 0.0],
                      dtype=np.float32)
    inv_h = np.array([1.0 / h for h in volume.spacing] + [0.0], dtype=np.float32)
    return origin, inv_h


def auto_storage(device: Device) -> str:
    """Images where texture units filter in hardware (GPUs); buffers elsewhere, where the
    software image sampler is several times slower (measured: docs/performance.md)."""
    return "image" if device.is_gpu else "buffer"


def resolve_storage(storage: str | None, device: Device) -> str:
    """'image' or 'buffer' for a storage argument: None or 'auto' picks per device."""
    if storage is None or storage == "auto":
        return auto_storage(device)
    if storage not in STORAGES:
        raise ValueError(f"unknown storage {storage!r}; expected 'auto' or one of {STORAGES}")
    return storage


class StoredPart(Protocol):
    """What the storage reads of a part that samples a volume (a `Filter`): the kernels
    store layouts, so they need no filter."""

    name: str
    image_layout: str   # how the image storage lays the volume out for it
    lattice: str
    fetch_kind: str


def image_layout_of(part: str | StoredPart) -> str:
    """The image layout `part` names: itself (a layout's name) or a part's `image_layout`."""
    return part if isinstance(part, str) else part.image_layout


def layout(part: str | StoredPart, storage: str) -> str:
    """The layout `part` reads in `storage`: its image layout, or 'planes' in a buffer."""
    return image_layout_of(part) if storage == "image" else "planes"


# What each image layout can serve: the lattice it holds and the fetch kinds it provides
# (cl/storage/image.h); buffers provide every fetch of every lattice.
IMAGE_LAYOUTS = {"rg": ("bcc", ("linear", "edge")), "interleaved": ("bcc", ("nearest",)),
                 "cc": ("cc", ("linear", "edge")), "rgba": ("fcc", ("linear", "edge"))}
# the layouts whose channel s holds coset s, with their channel counts
CHANNELS = {"rg": 2, "rgba": 4}


def check_pair(f: StoredPart, storage: str) -> None:
    """A ValueError with the reason unless `f` can run over `storage` (before any C build:
    a layout that lacks a fetch the filter calls would fail there as an undeclared name)."""
    if storage != "image":
        return
    if f.image_layout not in IMAGE_LAYOUTS:
        raise ValueError(f"filter {f.name!r} names image layout {f.image_layout!r}; known "
                         f"layouts: {', '.join(IMAGE_LAYOUTS)}")
    lattice, kinds = IMAGE_LAYOUTS[f.image_layout]
    if f.lattice != lattice or f.fetch_kind not in kinds:
        raise ValueError(f"filter {f.name!r} ({f.lattice}, {f.fetch_kind} fetches) cannot run "
                         f"over image layout {f.image_layout!r}, which holds a {lattice} "
                         f"volume and provides {' and '.join(kinds)} fetches only; use "
                         f"storage='buffer'")


def storage_defines(storage: str, part: object | None = None) -> tuple[str, ...]:
    """Build defines that select the storage header's fetch primitives: the storage, the
    image layout `part` (a `StoredPart`, or a program's part) reads, and its lattice's coset
    table (Lattice.c_defines). A part that reads no volume (an analytic signal: no layout,
    no lattice) gets neither."""
    if storage not in STORAGES:
        raise ValueError(f"unknown storage {storage!r}; expected one of {STORAGES}")
    out = (f"BCL_STORAGE_{storage.upper()}",)
    image_layout = getattr(part, "image_layout", None)
    if storage == "image" and image_layout is not None:
        out += (f"BCL_LAYOUT_{image_layout.upper()}",)
    lattice = getattr(part, "lattice", None)   # signals have none
    if lattice is not None:
        out += LATTICES[lattice].c_defines()
    return out


# the image channel type of each sample dtype (bcl/kernels/precision.py)
CHANNEL_TYPES = {np.dtype(np.float32): cl.channel_type.FLOAT,
                 np.dtype(np.uint16): cl.channel_type.UNORM_INT16,
                 np.dtype(np.float16): cl.channel_type.HALF_FLOAT}


SAMPLE_DTYPES = {"float32": np.dtype(np.float32), "unorm16": np.dtype(np.uint16),
                 "half": np.dtype(np.float16)}   # what each precision stores a sample as
SLAB_BYTES = 16 * 2**20   # an image is uploaded in z-slabs of about this many host bytes


def image_shape(layout: str, shape: tuple[int, ...],
                cosets: int) -> tuple[int, int, int, int]:
    """(nx, ny, depth, channels) of the image of a layout for `cosets` planes of `shape`
    (nz, ny, nx)."""
    nz, ny, nx = shape
    return nx, ny, cosets * nz if layout == "interleaved" else nz, CHANNELS.get(layout, 1)


def _layout_slab(planes: tuple[np.ndarray, ...], layout: str, z0: int, z1: int,
                 channels: int) -> np.ndarray:
    """Slices z0..z1 of the planes as the image of `layout` holds them, with `channels`
    channels (RGBA standing in for RG: padded with zeros)."""
    if layout in CHANNELS:
        slab = np.zeros((z1 - z0, *planes[0].shape[1:], channels), planes[0].dtype)
        for c, p in enumerate(planes):
            slab[..., c] = p[z0:z1]
        return slab
    if layout == "interleaved":
        return np.ascontiguousarray(np.stack([p[z0:z1] for p in planes], axis=1).reshape(
            len(planes) * (z1 - z0), *planes[0].shape[1:]))
    return np.ascontiguousarray(planes[0][z0:z1])


def check_fits(device: Device, shape: tuple[int, ...], planes: int, f: str | StoredPart,
               storage: str,
               precision: str, what: str) -> cl.ImageFormat | None:
    """Raise DeviceError unless `planes` planes of `shape` in `precision` fit `device` in
    `storage` (laid out for `f`, a layout or a part); the image format to use, None for a
    buffer. Needs only the sizes, so a caller can check before reading any samples."""
    dtype = SAMPLE_DTYPES[check_precision(precision)]
    if storage == "image":
        nx, ny, depth, channels = image_shape(image_layout_of(f), shape, planes)
        if channels == 1 and dtype == np.float16:
            check_half_images(device, what)
        return device.check_image3d(nx, ny, depth, channels, what, CHANNEL_TYPES[dtype])
    device.check_buffer(planes * math.prod(shape) * dtype.itemsize, what)
    return None


def _upload_image(device: Device, planes: tuple[np.ndarray, ...], layout: str,
                  fmt: cl.ImageFormat) -> cl.Image:
    """An image of the planes, written a z-slab at a time: the host holds one slab of the
    layout, not a whole interleaved copy of the volume."""
    nx, ny, depth, _ = image_shape(layout, planes[0].shape, len(planes))
    image = cl.create_image(device.context, cl.mem_flags.READ_ONLY, fmt, shape=(nx, ny, depth))
    per_z = nx * ny * fmt.itemsize * (depth // planes[0].shape[0])
    step = max(1, SLAB_BYTES // per_z)
    nz = planes[0].shape[0]
    for z0 in range(0, nz, step):
        z1 = min(nz, z0 + step)
        slab = _layout_slab(planes, layout, z0, z1, fmt.channel_count)
        d0, d1 = z0 * depth // nz, z1 * depth // nz
        cl.enqueue_copy(device.queue, image, slab, origin=(0, 0, d0), region=(nx, ny, d1 - d0))
    return image


def _upload_buffer(device: Device, planes: tuple[np.ndarray, ...]) -> cl.Buffer:
    """One buffer of the planes, each copied to its offset (no stacked host copy)."""
    size = sum(p.nbytes for p in planes)
    buf = cl.Buffer(device.context, cl.mem_flags.READ_ONLY, size=size)
    offset = 0
    for p in planes:
        cl.enqueue_copy(device.queue, buf, np.ascontiguousarray(p), dst_offset=offset)
        offset += p.nbytes
    return buf


# A probe of one-channel half images: PoCL 3.1 returns a wrong constant from read_imagef on
# CL_R / CL_HALF_FLOAT (four channels read right). device -> whether the probe read 1.5.
_HALF_PROBE = """__constant sampler_t s = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE |
                            CLK_FILTER_NEAREST;
__kernel void probe(__read_only image3d_t im, __global float *out) {
    out[0] = read_imagef(im, s, (int4)(0, 0, 0, 0)).x;
}"""
_half_reads: weakref.WeakKeyDictionary[Device, bool] = weakref.WeakKeyDictionary()


def check_half_images(device: Device, what: str) -> None:
    """Raise DeviceError where `device` misreads one-channel half images (probed once)."""
    if device not in _half_reads:
        mf = cl.mem_flags
        fmt = cl.ImageFormat(cl.channel_order.R, cl.channel_type.HALF_FLOAT)
        img = cl.create_image(device.context, mf.READ_ONLY | mf.COPY_HOST_PTR, fmt,
                              shape=(1, 1, 1), hostbuf=np.full((1, 1, 1), 1.5, np.float16))
        out = np.zeros(1, np.float32)
        buf = cl.Buffer(device.context, mf.WRITE_ONLY, 4)
        kernel = cl.Kernel(cl.Program(device.context, _HALF_PROBE).build(), "probe")
        kernel(device.queue, (1,), None, img, buf)
        cl.enqueue_copy(device.queue, out, buf)
        _half_reads[device] = bool(out[0] == 1.5)
    if not _half_reads[device]:
        raise DeviceError(f"{device.name} reads one-channel half-float images wrongly, needed "
                          f"for {what}; use precision='unorm16' or storage='buffer'")


# volume -> {(id(device), layout, precision): (device, DeviceVolume)}; weak, so an upload
# lives as long as its volume (volumes are read-only, so a copy never goes stale).
_uploads: weakref.WeakKeyDictionary[Volume, dict] = weakref.WeakKeyDictionary()


def upload(volume: Volume, f: str | StoredPart, storage: str, device: Device,
           precision: str = "float32") -> DeviceVolume:
    """The volume on `device`, laid out for `f` (an image layout's name, or the part, such as
    a `Filter`, that reads it) and `storage`, its samples in `precision`; made once per
    volume, layout and precision."""
    lay = layout(f, storage)
    precision = check_precision(precision)
    cache = _uploads.setdefault(volume, {})
    cached = cache.get((id(device), lay, precision))
    if cached is not None and cached[0] is device:
        return cached[1]
    nz, ny, nx = volume.shape
    dims = np.array([nx, ny, nz, 0], dtype=np.int32)
    reader = f"the {f!r} layout" if isinstance(f, str) else f"filter {f.name!r}"
    what = f"{volume!r} for {reader} in {storage} storage"
    fmt = check_fits(device, volume.shape, len(volume.planes), f, storage, precision, what)
    enc = encode(volume, precision)
    mem = (_upload_image(device, enc.planes, lay, fmt) if storage == "image"
           else _upload_buffer(device, enc.planes))
    dv = DeviceVolume(mem, dims, enc.quant(storage))
    cache[(id(device), lay, precision)] = (device, dv)
    return dv

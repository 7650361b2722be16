"""Storage: how a volume sits on the device (image or buffer), which one to use, and the upload.

Image layouts (all float32, clamp-to-edge), cl/storage/image.h:
- "rg": a two-channel image (nx, ny, nz), channel x = a, channel y = b (RGBA with z, w = 0
  on devices without two-channel float images, such as PoCL);
- "interleaved": a one-channel image (nx, ny, 2 nz), slice 2k = a[k], slice 2k + 1 = b[k];
- "cc": a one-channel image (nx, ny, nz) of the CC data.
Buffer layout (cl/storage/buffer.h): one float buffer of planes [a, b] (just [a] for CC),
each [z][y][x].
Either storage holds float32, unorm16 or half samples (bcl/kernels/precision.py).
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import pyopencl as cl

from ..device import Device
from ..errors import DeviceError
from ..filters.registry import Filter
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


def layout(f: Filter, storage: str) -> str:
    """The layout `f` reads in `storage`: its image layout, or 'planes' in a buffer."""
    return f.image_layout if storage == "image" else "planes"


# What each image layout can serve: the lattice it holds and the fetch kinds it provides
# (cl/storage/image.h); buffers provide every fetch of either lattice.
IMAGE_LAYOUTS = {"rg": ("bcc", ("linear", "edge")), "interleaved": ("bcc", ("nearest",)),
                 "cc": ("cc", ("linear", "edge"))}


def check_pair(f: Filter, storage: str) -> None:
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


def storage_defines(storage: str, image_layout: str | None = None) -> tuple[str, ...]:
    """Build defines that select the storage header's fetch primitives (and image layout)."""
    if storage not in STORAGES:
        raise ValueError(f"unknown storage {storage!r}; expected one of {STORAGES}")
    out = (f"BCL_STORAGE_{storage.upper()}",)
    if storage == "image" and image_layout is not None:
        out += (f"BCL_LAYOUT_{image_layout.upper()}",)
    return out


# the image channel type of each sample dtype (bcl/kernels/precision.py)
CHANNEL_TYPES = {np.dtype(np.float32): cl.channel_type.FLOAT,
                 np.dtype(np.uint16): cl.channel_type.UNORM_INT16,
                 np.dtype(np.float16): cl.channel_type.HALF_FLOAT}


def _layout_array(planes: tuple[np.ndarray, ...], layout: str) -> tuple[np.ndarray, int, int]:
    """(host array, channels, depth) for an image layout."""
    nz = planes[0].shape[0]
    if layout == "rg":
        return np.ascontiguousarray(np.stack(planes, axis=-1)), 2, nz
    if layout == "interleaved":
        return np.ascontiguousarray(np.stack(planes, axis=1).reshape(
            2 * nz, *planes[0].shape[1:])), 1, 2 * nz
    return planes[0], 1, nz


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


def upload(volume: Volume, f: Filter, storage: str, device: Device,
           precision: str = "float32") -> DeviceVolume:
    """The volume on `device`, laid out for filter `f` and `storage`, its samples in
    `precision`; made once per volume, layout and precision."""
    lay = layout(f, storage)
    precision = check_precision(precision)
    cache = _uploads.setdefault(volume, {})
    cached = cache.get((id(device), lay, precision))
    if cached is not None and cached[0] is device:
        return cached[1]
    nz, ny, nx = volume.shape
    dims = np.array([nx, ny, nz, 0], dtype=np.int32)
    mf = cl.mem_flags
    what = f"{volume!r} for filter {f.name!r}"
    enc = encode(volume, precision)
    if storage == "image":
        host, channels, depth = _layout_array(enc.planes, lay)
        if channels == 1 and host.dtype == np.float16:
            check_half_images(device, what)
        fmt = device.check_image3d(nx, ny, depth, channels, what, CHANNEL_TYPES[host.dtype])
        if fmt.channel_count > channels:  # RGBA standing in for RG: pad with zeros
            host = np.concatenate([host, np.zeros_like(host)], axis=-1)
        mem = cl.create_image(device.context, mf.READ_ONLY | mf.COPY_HOST_PTR, fmt,
                              shape=(nx, ny, depth), hostbuf=host)
    else:
        host = np.ascontiguousarray(np.stack(enc.planes))
        device.check_buffer(host.nbytes, what)
        mem = cl.Buffer(device.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=host)
    dv = DeviceVolume(mem, dims, enc.quant(storage))
    cache[(id(device), lay, precision)] = (device, dv)
    return dv

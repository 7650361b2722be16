"""Storage: how a volume sits on the device (image or buffer), which one to use, and the upload.

Image layouts (all float32, clamp-to-edge), cl/storage/image.h:
- "rg": a two-channel image (nx, ny, nz), channel x = a, channel y = b (RGBA with z, w = 0
  on devices without two-channel float images, such as PoCL);
- "interleaved": a one-channel image (nx, ny, 2 nz), slice 2k = a[k], slice 2k + 1 = b[k];
- "cc": a one-channel image (nx, ny, nz) of the CC data.
Buffer layout (cl/storage/buffer.h): one float buffer of planes [a, b] (just [a] for CC),
each [z][y][x].
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import pyopencl as cl

from ..device import Device
from ..filters.registry import Filter
from ..lattice.volume import Volume

STORAGES = ("image", "buffer")


@dataclass
class DeviceVolume:
    """A volume's samples on one device, as a kernel takes them."""

    mem: cl.MemoryObject
    dims: np.ndarray  # cl int4 (nx, ny, nz, 0)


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


def storage_defines(storage: str, image_layout: str | None = None) -> tuple[str, ...]:
    """Build defines that select the storage header's fetch primitives (and image layout)."""
    if storage not in STORAGES:
        raise ValueError(f"unknown storage {storage!r}; expected one of {STORAGES}")
    out = (f"BCL_STORAGE_{storage.upper()}",)
    if storage == "image" and image_layout is not None:
        out += (f"BCL_LAYOUT_{image_layout.upper()}",)
    return out


def _layout_array(volume: Volume, layout: str) -> tuple[np.ndarray, int, int]:
    """(host array, channels, depth) for an image layout."""
    nz = volume.shape[0]
    if layout == "rg":
        return np.ascontiguousarray(np.stack([volume.a, volume.b], axis=-1)), 2, nz
    if layout == "interleaved":
        return np.ascontiguousarray(np.stack([volume.a, volume.b], axis=1).reshape(
            2 * nz, *volume.shape[1:])), 1, 2 * nz
    return volume.a, 1, nz


# volume -> {(id(device), layout): (device, DeviceVolume)}; weak, so an upload lives as long
# as its volume (volumes are read-only, so a copy never goes stale).
_uploads: weakref.WeakKeyDictionary[Volume, dict] = weakref.WeakKeyDictionary()


def upload(volume: Volume, f: Filter, storage: str, device: Device) -> DeviceVolume:
    """The volume on `device`, laid out for filter `f` and `storage`; made once per volume."""
    lay = layout(f, storage)
    cache = _uploads.setdefault(volume, {})
    cached = cache.get((id(device), lay))
    if cached is not None and cached[0] is device:
        return cached[1]
    nz, ny, nx = volume.shape
    dims = np.array([nx, ny, nz, 0], dtype=np.int32)
    mf = cl.mem_flags
    what = f"{volume!r} for filter {f.name!r}"
    if storage == "image":
        host, channels, depth = _layout_array(volume, lay)
        fmt = device.check_image3d(nx, ny, depth, channels, what)
        if fmt.channel_count > channels:  # RGBA standing in for RG: pad with zeros
            host = np.concatenate([host, np.zeros_like(host)], axis=-1)
        mem = cl.create_image(device.context, mf.READ_ONLY | mf.COPY_HOST_PTR, fmt,
                              shape=(nx, ny, depth), hostbuf=host)
    else:
        host = np.ascontiguousarray(np.stack(volume.planes))
        device.check_buffer(host.nbytes, what)
        mem = cl.Buffer(device.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=host)
    dv = DeviceVolume(mem, dims)
    cache[(id(device), lay)] = (device, dv)
    return dv

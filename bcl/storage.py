"""Put a volume in device memory in the layout a filter needs; cached on the volume.

Image layouts (all float32, clamp-to-edge):
- "rg": a two-channel image (nx, ny, nz), channel x = a, channel y = b (RGBA with z, w = 0
  on devices without two-channel float images, such as PoCL);
- "interleaved": a one-channel image (nx, ny, 2 nz), slice 2k = a[k], slice 2k + 1 = b[k];
- "cc": a one-channel image (nx, ny, nz) of the CC data.
Buffer layout: one float buffer of planes [a, b] (just [a] for CC), each [z][y][x].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyopencl as cl

from .device import Device
from .filters import FILTERS, Filter
from .volume import BCCVolume, CCVolume


@dataclass
class DeviceVolume:
    mem: cl.MemoryObject
    dims: np.ndarray  # cl int4 (nx, ny, nz, 0)


def auto_storage(device: Device) -> str:
    """Images where texture units filter in hardware (GPUs); buffers elsewhere, where the
    software image sampler is several times slower (measured: docs/performance.md)."""
    return "image" if device.is_gpu else "buffer"


def check_volume_kind(volume: BCCVolume | CCVolume, f: Filter) -> None:
    if not isinstance(volume, (BCCVolume, CCVolume)):
        raise TypeError(f"volume must be a bcl.BCCVolume or bcl.CCVolume, not {type(volume).__name__}")
    if volume.lattice != f.lattice:
        want = "bcl.BCCVolume" if f.lattice == "bcc" else "bcl.CCVolume"
        fits = [n for n, g in FILTERS.items() if g.lattice == volume.lattice]
        raise ValueError(f"filter {f.name!r} needs a {want}, got a {type(volume).__name__}; "
                         f"filters for it: {', '.join(fits)}")


def _layout_array(volume: BCCVolume | CCVolume, layout: str) -> tuple[np.ndarray, int, int]:
    """(host array, channels, depth) for an image layout."""
    nz = volume.shape[0]
    if layout == "rg":
        return np.ascontiguousarray(np.stack([volume.a, volume.b], axis=-1)), 2, nz
    if layout == "interleaved":
        return np.ascontiguousarray(np.stack([volume.a, volume.b], axis=1).reshape(
            2 * nz, *volume.shape[1:])), 1, 2 * nz
    return volume.a, 1, nz


def upload(volume: BCCVolume | CCVolume, f: Filter, storage: str, device: Device) -> DeviceVolume:
    """The volume on `device`, laid out for filter `f` and `storage`; made once per volume."""
    layout = f.image_layout if storage == "image" else "planes"
    key = (id(device), layout)
    cached = volume._device_cache.get(key)
    if cached is not None and cached[0] is device:
        return cached[1]
    nz, ny, nx = volume.shape
    dims = np.array([nx, ny, nz, 0], dtype=np.int32)
    mf = cl.mem_flags
    what = f"{volume!r} for filter {f.name!r}"
    if storage == "image":
        host, channels, depth = _layout_array(volume, layout)
        fmt = device.check_image3d(nx, ny, depth, channels, what)
        if fmt.channel_count > channels:  # RGBA standing in for RG: pad with zeros
            host = np.concatenate([host, np.zeros_like(host)], axis=-1)
        mem = cl.create_image(device.context, mf.READ_ONLY | mf.COPY_HOST_PTR, fmt,
                       shape=(nx, ny, depth), hostbuf=host)
    else:
        planes = [volume.a] + ([volume.b] if isinstance(volume, BCCVolume) else [])
        host = np.ascontiguousarray(np.stack(planes))
        device.check_buffer(host.nbytes, what)
        mem = cl.Buffer(device.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=host)
    dv = DeviceVolume(mem, dims)
    volume._device_cache[key] = (device, dv)
    return dv

"""OpenCL device selection and the limits checked before any memory object is made.

The default device is created lazily, on first use, never at import time. Selection order:
an explicit `select_device(...)`, then `BCL_DEVICE`, then `PYOPENCL_CTX`, then the first GPU,
then the first device of any kind.
"""
from __future__ import annotations

import os
import shlex
from dataclasses import dataclass
from typing import Any

import pyopencl as cl

from .errors import DeviceError

_TYPES = {
    "cpu": cl.device_type.CPU,
    "gpu": cl.device_type.GPU,
    "accelerator": cl.device_type.ACCELERATOR,
}


@dataclass(frozen=True)
class Limits:
    """What a device can hold; checked before an image or buffer is created."""

    image_support: bool
    image3d_max: tuple[int, int, int]  # width, height, depth
    max_mem_alloc: int
    global_mem: int


POINTS_PER_ITEM = 64  # on PoCL CPU devices: 16-1024 were within the noise of each other
LOCAL_SIZE = 64  # work-items per work-group on PoCL CPU devices (global sizes are multiples)


def build_options_from_env() -> tuple[str, ...]:
    """The OpenCL build options in BCL_BUILD_OPTIONS (shell words, each starting with '-'),
    added to every program bcl builds: e.g. -cl-opt-disable, which makes PoCL compile a
    render program 3-5x sooner and run it ~10x slower (the test suite's setting:
    docs/devices.md, "Build options")."""
    text = os.environ.get("BCL_BUILD_OPTIONS", "")
    try:
        words = tuple(shlex.split(text))
    except ValueError as exc:
        raise DeviceError(f"BCL_BUILD_OPTIONS={text!r} is not a list of options ({exc}); "
                          f"write them as on a command line, e.g. '-cl-opt-disable'") from None
    for w in words:
        if not w.startswith("-"):
            raise DeviceError(f"BCL_BUILD_OPTIONS={text!r}: {w!r} is not an OpenCL build "
                              f"option (they start with '-', e.g. -cl-opt-disable); "
                              f"unset it for the default build")
    return words


class Device:
    """One OpenCL device with its own context, queue and program cache."""

    def __init__(self, cl_device: cl.Device) -> None:
        self.cl_device = cl_device
        self.context = cl.Context([cl_device])
        self.queue = cl.CommandQueue(self.context)
        self.kernels: dict[Any, Any] = {}  # built once: programs (kernels.programs), structs
        # Options after bcl's own in every program's build (BCL_BUILD_OPTIONS).
        self.build_options: tuple[str, ...] = build_options_from_env()
        d = cl_device
        self.limits = Limits(
            image_support=bool(d.image_support),
            image3d_max=(d.image3d_max_width, d.image3d_max_height, d.image3d_max_depth)
            if d.image_support else (0, 0, 0),
            max_mem_alloc=d.max_mem_alloc_size,
            global_mem=d.global_mem_size,
        )
        # How the kernels' loop over points runs (cl/sample.cl, cl/common.h). On PoCL's CPU
        # devices a work-item takes a run of points in a loop that PoCL's compiler turns into
        # SIMD code of simd_width lanes (measured 5-6x faster than one point per work-item:
        # docs/performance.md). Elsewhere one point per work-item: GPUs run work-items as
        # lanes, and Intel's CPU runtime vectorizes across work-items itself (its build log:
        # "16-way vectorized"); there 16 or 64 points per work-item, the SIMD pragma, a local
        # size of 64 and 16 rays per work-item in the renderer were all within the noise
        # of its own choice (docs/devices.md, "Intel's CPU runtime"), so it keeps that.
        # Plain attributes, so a benchmark can set them back to compare.
        pocl_cpu = (bool(d.type & cl.device_type.CPU)
                    and "portable computing" in d.platform.name.lower())
        self.simd_width: int | None = d.native_vector_width_float if pocl_cpu else None
        self.points_per_item: int = POINTS_PER_ITEM if pocl_cpu else 1
        # A fixed work-group size: PoCL compiles a work-group function per local size, so
        # leaving it to the driver cost ~0.16 s of compiling for every new number of points.
        self.local_size: int | None = LOCAL_SIZE if pocl_cpu else None
        # Global memory is host memory (CPUs): bcl.sample then makes buffers over the
        # caller's arrays instead of copying them (CL_MEM_USE_HOST_PTR).
        self.host_memory = bool(d.type & cl.device_type.CPU)
        # Intel's CPU runtime fills the build log of every build ("Compilation started", its
        # vectorizer's remarks), which pyopencl turns into a warning per program
        # (kernels.programs.build passes on only real ones).
        self.chatty_build_log = "intel(r) opencl" in d.platform.name.lower()

    @property
    def name(self) -> str:
        return f"{self.cl_device.platform.name.strip()} / {self.cl_device.name.strip()}"

    @property
    def is_gpu(self) -> bool:
        return bool(self.cl_device.type & cl.device_type.GPU)

    def __repr__(self) -> str:
        return f"bcl.Device({self.name!r})"

    @property
    def kernel_defines(self) -> tuple[str, ...]:
        """Build defines every program gets on this device: the SIMD width its loops over
        points ask the compiler for (cl/common.h, BCL_VECTORIZE), where there is one."""
        return (f"BCL_SIMD_WIDTH={self.simd_width}",) if self.simd_width else ()

    def work_items(self, n: int) -> int:
        """Global size for n points in cl/sample.cl: points_per_item points per work-item,
        rounded up to a multiple of 64 (the kernel shares the points out among whatever
        global size it gets)."""
        items = -(-n // self.points_per_item)
        return max(64, -(-items // 64) * 64)  # 64: a multiple of local_size

    def check_buffer(self, nbytes: int, what: str, kind: str = "buffer") -> None:
        """Raise DeviceError if an allocation (a `kind`: buffer or image) of nbytes does not
        fit."""
        lim = self.limits
        if nbytes > lim.max_mem_alloc or nbytes > lim.global_mem:
            raise DeviceError(
                f"{what} needs a {nbytes / 2**20:.1f} MiB {kind}, but {self.name} allows at most "
                f"{lim.max_mem_alloc / 2**20:.1f} MiB per allocation "
                f"({lim.global_mem / 2**20:.1f} MiB in all); use a smaller volume or another "
                f"device (bcl.select_device, BCL_DEVICE)")

    def check_image3d(self, width: int, height: int, depth: int, channels: int,
                      what: str, channel_type: int = cl.channel_type.FLOAT) -> cl.ImageFormat:
        """Raise DeviceError unless an image of this size with at least `channels` channels of
        `channel_type` (float, half or unorm16) fits; return the format to use. Two channels
        use RG, or RGBA where the device lacks RG (PoCL does), at twice the memory; four
        use RGBA."""
        lim = self.limits
        if not lim.image_support:
            raise DeviceError(
                f"{self.name} has no image support, needed for {what}; use storage='buffer' "
                f"or another device (bcl.select_device, BCL_DEVICE)")
        order = cl.channel_order
        wanted = {1: [order.R], 2: [order.RG, order.RGBA]}.get(channels, [order.RGBA])
        supported = {f.channel_order for f in cl.get_supported_image_formats(
            self.context, cl.mem_flags.READ_ONLY, cl.mem_object_type.IMAGE3D)
            if f.channel_data_type == channel_type}
        usable = [o for o in wanted if o in supported]
        if not usable:
            raise DeviceError(
                f"{self.name} cannot make {channels}-channel 3D images of "
                f"{cl.channel_type.to_string(channel_type)}, needed for {what}; use "
                f"storage='buffer', another precision or another device")
        fmt = cl.ImageFormat(usable[0], channel_type)
        mw, mh, md = lim.image3d_max
        if width > mw or height > mh or depth > md:
            raise DeviceError(
                f"{what} needs a 3D image of {width} x {height} x {depth} texels (x, y, z), but "
                f"{self.name} allows at most {mw} x {mh} x {md}; use storage='buffer', a smaller "
                f"volume or another device")
        self.check_buffer(width * height * depth * fmt.itemsize, what, "3D image")
        return fmt


def list_devices() -> list[cl.Device]:
    """Every OpenCL device of every platform, in platform order."""
    try:
        platforms = cl.get_platforms()
    except cl.Error as exc:  # no ICD loader or no platform
        raise DeviceError(f"no OpenCL platform found ({exc}); install an OpenCL driver, e.g. "
                          f"Debian's pocl-opencl-icd or PyPI's pocl-binary-distribution") from exc
    return [d for p in platforms for d in p.get_devices()]


def _matches(dev: cl.Device, name: str | None, dtype: Any) -> bool:
    if dtype is not None and not dev.type & dtype:
        return False
    if name is None:
        return True
    label = f"{dev.platform.name} / {dev.name}".lower()
    return name.lower() in label


def _find(name: str | None = None, type: str | None = None) -> cl.Device:
    dtype = None
    if type is not None:
        if type.lower() not in _TYPES:
            raise ValueError(f"unknown device type {type!r}; expected one of {sorted(_TYPES)}")
        dtype = _TYPES[type.lower()]
    devices = list_devices()
    if name is not None and ":" in name and name.replace(":", "").isdigit():
        if name.count(":") != 1 or name.startswith(":") or name.endswith(":"):
            raise DeviceError(f"device {name!r} is not PLATFORM:DEVICE indices such as 0:0; "
                              f"run 'bcl info' for the list")
        p, d = (int(x) for x in name.split(":"))
        try:
            return cl.get_platforms()[p].get_devices()[d]
        except IndexError:
            raise DeviceError(
                f"no OpenCL device {name!r} (platform:device); run 'bcl info'"
            ) from None
    found = [d for d in devices if _matches(d, name, dtype)]
    if not found:
        have = "; ".join(f"{d.platform.name.strip()} / {d.name.strip()}" for d in devices) or "none"
        raise DeviceError(
            f"no OpenCL device matches name={name!r} type={type!r}; available: {have}"
        )
    return found[0]


_default: Device | None = None


def select_device(name: str | None = None, type: str | None = None) -> Device:
    """Make the first device whose 'platform / device' label contains `name` (case-insensitive,
    or 'P:D' indices) and whose type is `type` ('cpu', 'gpu', 'accelerator') the default."""
    global _default
    _default = device_named(name, type)
    return _default


def device_named(name: str | None = None, type: str | None = None) -> Device:
    """A new bcl.Device for the first device `select_device(name, type)` would pick, leaving
    the default as it is (for a renderer's list of devices)."""
    return Device(_find(name, type))


def split_device(device: Device, n: int) -> list[Device]:
    """`n` sub-devices of `device` by device fission, its compute units shared out as evenly
    as they go (PoCL's CPU device: a core or more each): how one CPU renders as several
    devices (bcl.Renderer(devices=...)); a DeviceError where the device cannot be split so."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise ValueError(f"a device splits into a whole number >= 2 of sub-devices, got {n!r}")
    d = device.cl_device
    units, props = d.max_compute_units, d.partition_properties or []
    most = min(units, d.partition_max_sub_devices or 0)
    by_counts = cl.device_partition_property.BY_COUNTS
    if by_counts not in props or most < 2:
        raise DeviceError(f"{device.name} cannot be split into sub-devices (it has no device "
                          f"fission by counts of compute units); list devices by name or "
                          f"P:D indices instead ('bcl info')")
    if n > most:
        raise DeviceError(f"{device.name} cannot be split into {n} sub-devices: it has "
                          f"{units} compute units and makes at most {most} sub-devices; "
                          f"give split:N with N at most {most}")
    counts = [units // n + (k < units % n) for k in range(n)]
    try:
        subs = d.create_sub_devices(
            [by_counts, *counts, cl.device_partition_property.BY_COUNTS_LIST_END])
    except cl.Error as exc:
        raise DeviceError(f"{device.name} refused to split into {n} sub-devices of "
                          f"{', '.join(map(str, counts))} compute units ({exc})") from None
    return [Device(s) for s in subs]


def default_device() -> Device:
    """The current default device, created on first call (BCL_DEVICE, PYOPENCL_CTX, GPU, any)."""
    global _default
    if _default is None:
        env = os.environ.get("BCL_DEVICE")
        if env:
            _default = Device(_find(env))
        elif os.environ.get("PYOPENCL_CTX"):
            try:
                ctx = cl.create_some_context(interactive=False)
            except (RuntimeError, cl.Error, ValueError, IndexError) as exc:
                raise DeviceError(
                    f"PYOPENCL_CTX={os.environ['PYOPENCL_CTX']!r} names no OpenCL device "
                    f"({exc}); set it to PLATFORM or PLATFORM:DEVICE indices from 'bcl info', "
                    f"or unset it") from None
            _default = Device(ctx.devices[0])
        else:
            devices = list_devices()
            if not devices:
                raise DeviceError(
                    "no OpenCL device found; install an OpenCL driver, e.g. "
                    "Debian's pocl-opencl-icd or PyPI's pocl-binary-distribution"
                )
            gpus = [d for d in devices if d.type & cl.device_type.GPU]
            _default = Device((gpus or devices)[0])
    return _default


def resolve(device: Device | None) -> Device:
    """The device to use for a call: the one given, or the default."""
    if device is None:
        return default_device()
    if not isinstance(device, Device):
        raise TypeError(
            f"device must be a bcl.Device (from bcl.select_device), not {type(device).__name__}"
        )
    return device

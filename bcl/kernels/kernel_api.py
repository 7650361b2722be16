"""The device API: what a user's own OpenCL program needs to call a bcl filter.

A user's source does `#include <bcl.h>` (cl/bcl.h, shipped inside the package) and is built
with `DeviceApi.options`; `DeviceApi.arguments(volume)` gives the volume's kernel arguments
in the order cl/api.h documents (docs/kernel-api.md). bcl's own skeletons call the same
functions (cl/api.h), so the API is exercised by every sampling and rendering test.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyopencl as cl

from ..device import Device, resolve
from ..filters.registry import Filter, get_filter
from ..lattice.volume import Volume
from ..paths import shipped
from .precision import check_precision, precision_defines
from .programs import read_source
from .storage import check_pair, placement_args, resolve_storage, storage_defines, upload

HEADER = "bcl.h"


def include_dir() -> Path:
    """The folder to put on -I so that `#include <bcl.h>` finds bcl's device API; a
    FileNotFoundError naming the reinstall where the package lacks it."""
    return shipped("cl", HEADER)


def helper_defines(f: Filter) -> tuple[str, ...]:
    """BCL_USES_<HELPER> for each shared helper the filter needs (its `includes`), which
    bcl.h includes before the filter: filters/tricubic.h -> BCL_USES_TRICUBIC."""
    return tuple(f"BCL_USES_{Path(h).stem.upper()}" for h in f.includes)


def source_digest(f: Filter, storage: str) -> str:
    """A digest of the files bcl.h includes for `f` over `storage`, as a define: pyopencl's
    own binary cache (on drivers without a source cache) follows only literal #include
    lines, not bcl.h's include of the filter by its define, so a changed bcl must change
    the options to be rebuilt."""
    names = (HEADER, "api.h", "common.h", f"storage/{storage}.h", *f.includes, f.source)
    text = "\0".join(read_source(n) for n in names)
    return f"BCL_SOURCE_DIGEST=0x{hashlib.sha256(text.encode()).hexdigest()[:16]}"


@dataclass(frozen=True)
class DeviceApi:
    """One filter over one storage on one device: the build options and kernel arguments."""

    filter: Filter
    storage: str
    device: Device
    precision: str             # how the samples are stored: float32, unorm16 or half
    options: tuple[str, ...]   # -I<include_dir> and the -D defines bcl.h needs

    def arguments(self, volume: Volume) -> list:
        """The kernel arguments for `volume`, in the documented order: its memory object
        (an image or a buffer, uploaded once per volume, layout and precision), dims
        (int4), quant (float2: the unorm16 samples' offset and scale, else (0, 1)), origin
        (float4) and inv_spacing (float4)."""
        self.filter.check_volume(volume)
        dv = upload(volume, self.filter, self.storage, self.device, self.precision)
        quant = dv.quant if dv.quant is not None else np.array([0.0, 1.0], np.float32)
        return [dv.mem, dv.dims, quant, *placement_args(volume)]

    def build(self, source: str) -> cl.Program:
        """`source` (which includes <bcl.h>) built with these options on this device."""
        return cl.Program(self.device.context, source).build(options=list(self.options))


def device_api(filter: str | Filter, storage: str | None = None,
               device: Device | None = None, precision: str = "float32") -> DeviceApi:
    """The build options and argument maker for `filter` (a name of bcl.FILTERS, with
    parameters as 'cwb-cubic:lam=0.25', or a Filter) over `storage` ('image', 'buffer', or
    None/'auto': per device) on `device`, the samples stored as `precision` ('float32',
    'unorm16' or 'half': bcl/kernels/precision.py). A pair that cannot work is refused here with the
    reason (ValueError), not left to the C compiler."""
    f = get_filter(filter)
    dev = resolve(device)
    st = resolve_storage(storage, dev)
    if st == "image" and not dev.limits.image_support:
        raise ValueError(f"storage 'image' needs image support, which {dev.name!r} lacks; "
                         f"use storage='buffer'")
    check_pair(f, st)
    prec = check_precision(precision)
    defines = (*f.defines, *helper_defines(f), *storage_defines(st, f),
               *precision_defines(prec), source_digest(f, st))
    options = (f"-I{include_dir()}", *(f"-D{d}" for d in defines))
    return DeviceApi(f, st, dev, prec, options)

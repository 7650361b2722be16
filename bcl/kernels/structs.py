"""Host/C structs from one definition: a numpy dtype here, its C typedef generated from it.

`pyopencl.tools.match_dtype_to_c_struct` writes the typedef and compiles a probe on the
device to check every field's offset, so the host packing (by field name) and the kernel's
struct cannot drift apart. The typedef enters a program as a generated part.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pyopencl.cltypes as cltypes
import pyopencl.tools as cltools

from ..device import Device

VECTOR_ALIGNMENT = 16   # OpenCL C aligns a float4 (and a struct holding one) to 16 bytes


def struct_dtype(fields: Sequence[tuple[str, np.dtype]]) -> np.dtype:
    """The dtype of a C struct of `fields` (name, dtype: a scalar or a float4) in that order,
    each at its C alignment and the size rounded up to the struct's (`c_struct` checks the
    device agrees)."""
    names, formats, offsets, offset, align = [], [], [], 0, 4
    for name, dtype in fields:
        dtype = np.dtype(dtype)
        size = dtype.itemsize
        field_align = VECTOR_ALIGNMENT if size == VECTOR_ALIGNMENT else size
        offset = -(-offset // field_align) * field_align
        names.append(name)
        formats.append(dtype)
        offsets.append(offset)
        offset += size
        align = max(align, field_align)
    return np.dtype({"names": names, "formats": formats, "offsets": offsets,
                     "itemsize": -(-offset // align) * align})


def c_struct(device: Device, name: str, dtype: np.dtype) -> tuple[str, str]:
    """(name, C typedef) of `dtype` as the device lays it out, checked by a probe build;
    made once per device."""
    key = ("struct", name, dtype)
    cached = device.kernels.get(key)
    if cached is None:
        matched, decl = cltools.match_dtype_to_c_struct(device.cl_device, name, dtype,
                                                         device.context)
        if matched != dtype:
            raise RuntimeError(f"{device.name} lays out struct {name} differently from the "
                               f"host ({matched} vs {dtype})")
        cached = device.kernels[key] = (f"<generated: {name}>", decl)
    return cached


def pack(dtype: np.dtype, **fields) -> np.ndarray:
    """One struct of `dtype` with every field given by name (a missing or unknown field is an
    error, so the packing cannot silently shift); a float4 field takes up to four numbers
    (the rest 0), a scalar one a number."""
    missing = set(dtype.names) - set(fields)
    unknown = set(fields) - set(dtype.names)
    if missing or unknown:
        raise ValueError(f"struct fields missing {sorted(missing)}, unknown {sorted(unknown)}")
    out = np.zeros(1, dtype=dtype)
    for name, value in fields.items():
        if dtype[name] == cltypes.float4:
            vals = tuple(value) + (0.0,) * (4 - len(tuple(value)))
            out[name] = np.array(vals, dtype=np.float32).view(cltypes.float4)[0]
        else:
            out[name] = value
    return out

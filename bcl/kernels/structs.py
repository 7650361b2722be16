"""Host/C structs from one definition: a numpy dtype here, its C typedef generated from it.

`pyopencl.tools.match_dtype_to_c_struct` writes the typedef and compiles a probe on the
device to check every field's offset, so the host packing (by field name) and the kernel's
struct cannot drift apart. The typedef enters a program as a generated part.
"""
from __future__ import annotations

import numpy as np
import pyopencl.cltypes as cltypes
import pyopencl.tools as cltools

from ..device import Device

# The ray caster's per-frame constants (cl/rendering/raycast.cl and its pieces read them by
# these names).
VIEW_FIELDS = (
    ("eye", "camera position"), ("forward", "camera basis"), ("right", "camera basis"),
    ("up", "camera basis"),
    ("box_lo", "the box spanned by sub-lattice a (world)"), ("box_hi", "its upper corner"),
    ("origin", "world -> a-index: subtract"), ("inv_spacing", "then multiply"),
    ("march", "iso, step, gradient delta, refine steps"),
    ("image", "width, height, tan(fov / 2), width / height"),
    ("material", "ambient, diffuse, specular, shininess"), ("color", "surface rgb"),
    ("tf", "transfer function: value lo, (K - 1) / (hi - lo), K entries"),
    ("tf_opaque", "table indices at or beyond which all entries are transparent: below, above"),
    ("tf_pre", "dvr pre-integrated: entries P, (P - 1) / (K - 1)"),
    ("composite", "dvr: 1 / reference step, termination opacity, step / reference step"),
    ("window", "mip: level - width / 2, 1 / width, colour from the transfer function (0 or 1)"),
    ("blocks", "empty-space skipping: a-cells per block side, blocks along x, y, z"),
)
VIEW_DTYPE = np.dtype([(name, cltypes.float4) for name, _ in VIEW_FIELDS])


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
    error, so the packing cannot silently shift)."""
    missing = set(dtype.names) - set(fields)
    unknown = set(fields) - set(dtype.names)
    if missing or unknown:
        raise ValueError(f"struct fields missing {sorted(missing)}, unknown {sorted(unknown)}")
    out = np.zeros(1, dtype=dtype)
    for name, value in fields.items():
        vals = tuple(value) + (0.0,) * (4 - len(tuple(value)))
        out[name] = np.array(vals, dtype=np.float32).view(cltypes.float4)[0]
    return out

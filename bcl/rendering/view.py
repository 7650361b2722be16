"""The ray caster's per-frame constants, one `__constant bcl_view` (cl/rendering/raycast.cl
and its pieces read it by these names): the frame's own fields (camera, volume placement,
image, skipping grid) and the fields of every mode's settings (bcl/rendering/modes.py), one
named field each. The C typedef is generated from the dtype (bcl/kernels/structs.py); one
struct for all modes, so one layout probe per device.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..kernels.structs import VECTOR_ALIGNMENT, pack, struct_dtype
from .modes import MODES, Mode
from .settings import FLOAT, FLOAT4, INT, Field

FRAME_FIELDS = (
    Field("eye", FLOAT4, "camera position (x, y, z)"),
    Field("forward", FLOAT4, "camera basis"), Field("right", FLOAT4, "camera basis"),
    Field("up", FLOAT4, "camera basis"),
    Field("box_lo", FLOAT4, "the box spanned by sub-lattice a (world)"),
    Field("box_hi", FLOAT4, "its upper corner"),
    Field("clip_lo", FLOAT4, "the part of the box whose samples this launch takes (a brick)"),
    Field("clip_hi", FLOAT4, "its upper corner (the whole box: every sample)"),
    Field("origin", FLOAT4, "world -> a-index: subtract"),
    Field("inv_spacing", FLOAT4, "then multiply"),
    Field("index_offset", FLOAT4, "then subtract: where the uploaded samples start (a brick)"),
    Field("block_count", FLOAT4, "empty-space skipping: blocks along x, y, z"),
    Field("block_cells", FLOAT4, "empty-space skipping: a-cells per block along x, y, z"),
    Field("width", INT, "image width in pixels"), Field("height", INT, "image height"),
    Field("tan_half_fov", FLOAT, "tan(vertical field of view / 2)"),
    Field("aspect", FLOAT, "width / height"),
)


def view_fields(modes: Mapping[str, Mode] = MODES) -> tuple[Field, ...]:
    """The frame's fields and every mode's settings' (a field two modes share, such as the
    transfer function's, once), the float4s first so that no padding falls between."""
    fields: dict[str, Field] = {}
    for f in (*FRAME_FIELDS, *(f for m in modes.values() for s in m.settings
                               for f in s.fields)):
        if fields.setdefault(f.name, f) != f:
            raise ValueError(f"view field {f.name!r} is declared twice, differently")
    return tuple(sorted(fields.values(), key=lambda f: f.dtype.itemsize != VECTOR_ALIGNMENT))


VIEW_FIELDS = view_fields()
VIEW_DTYPE = struct_dtype([(f.name, f.dtype) for f in VIEW_FIELDS])


def view_struct(mode: Mode, settings: Mapping[str, Any], volume,
                **frame: Any) -> np.ndarray:
    """The packed view of one frame: `frame` (FRAME_FIELDS), then `mode`'s checked
    `settings` each into its fields; the fields of other modes' settings 0."""
    fields: dict[str, Any] = {f.name: (0.0,) * 4 if f.dtype == FLOAT4 else 0
                              for f in VIEW_FIELDS}
    fields.update(frame)
    for s in mode.settings:
        fields.update(s.fields_of(settings[s.name], settings, volume))
    return pack(VIEW_DTYPE, **fields)

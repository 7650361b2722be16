"""The `bcl` attribute of a lattice volume file (layout.py lists its keys): made by
`describe` for a write, checked field by field by `check_attrs` before a read uses any."""
from __future__ import annotations

from typing import Any

import numpy as np

from ...lattice.levels import max_levels
from ...lattice.signals import MarschnerLobb
from ...lattice.statistics import Statistics
from ...lattice.volume import MODALITIES, CCVolume
from .. import ngff
from ..jsonfile import finite_number
from ..orientation import SPACES, as_rows
from .layout import COSETS, FORMAT, VERSION, convention


def describe(lattice: str, shape, spacing, origin, source: dict | None = None,
             signal: Any = None, coefficients_for: str | None = None,
             unit: str | None = None, space: str | None = None,
             direction: Any = None, statistics: Statistics | None = None,
             modality: str | None = None) -> dict:
    """The `bcl` attribute of a volume file. `content` says whether the arrays hold samples
    or the coefficients of one filter (`coefficients_for`, a spec such as 'cwb-cubic:lam=0.25'),
    which every reader must honour. `unit` is the length unit of spacing and origin (a
    UDUNITS-2 name such as "millimeter", as NGFF axes use), or None where unknown. `space`
    and `direction` (the scan's orientation, already applied to the arrays) are written only
    when known, as are `statistics` (of `a`) and `modality`."""
    sig = None
    if isinstance(signal, MarschnerLobb):
        sig = {"name": "marschner_lobb", "fm": signal.fm, "alpha": signal.alpha}
    return {"format": FORMAT, "version": VERSION, "lattice": lattice,
            "shape": [int(n) for n in shape], "spacing": [float(h) for h in spacing],
            "origin": [float(o) for o in origin], "unit": ngff.check_unit(unit),
            "dtype": "float32",
            "convention": convention(lattice), "source": source or {}, "signal": sig,
            "content": "coefficients" if coefficients_for else "samples",
            "coefficients_for": coefficients_for,
            **({"space": space} if space is not None else {}),
            **({"direction": as_rows(direction)} if direction is not None else {}),
            **({"statistics": statistics.to_json()} if statistics is not None else {}),
            **({"modality": check_modality(modality)} if modality is not None else {})}


def check_modality(modality: str) -> str:
    """`modality` if it is one of MODALITIES, else a clear error."""
    if modality not in MODALITIES:
        raise ValueError(f"modality {modality!r} is not one of {', '.join(MODALITIES)}")
    return modality


def damaged(p, what: str) -> ValueError:
    """The error for a file that is bcl's but broken: what is wrong, and the way out."""
    return ValueError(f"{p} is damaged: {what}; convert or save it again from its source")


def check_attrs(p, attrs: dict) -> tuple[str, tuple[int, int, int]]:
    """(lattice, shape) of a volume file's bcl attribute, after checking every field `load`
    uses: lattice, shape, spacing, origin, signal, content."""
    for key in ("lattice", "shape", "spacing", "origin"):
        if key not in attrs:
            raise damaged(p, f"its bcl attribute has no {key!r}")
    lattice = attrs["lattice"]
    if lattice not in COSETS:
        known = ", ".join(repr(name) for name in COSETS)
        raise damaged(p, f"lattice {lattice!r} in its bcl attribute (bcl reads {known})")
    shape = attrs["shape"]
    if (not isinstance(shape, list) or len(shape) != 3
            or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in shape)):
        raise damaged(p, f"shape {shape!r} in its bcl attribute (need three positive whole "
                          f"numbers [nz, ny, nx])")
    for key in ("spacing", "origin"):
        v = attrs[key]
        if (not isinstance(v, list) or len(v) != 3 or not all(
                finite_number(x)
                for x in v)):
            raise damaged(p, f"{key} {v!r} in its bcl attribute (need three finite numbers "
                              f"[x, y, z])")
    try:        # the volume's own checks of spacing and origin (ranges), before any use
        CCVolume(np.zeros((1, 1, 1), np.float32), spacing=attrs["spacing"],
                 origin=attrs["origin"])
    except ValueError as exc:
        raise damaged(p, str(exc)) from None
    sig = attrs.get("signal")
    if sig is not None:
        ok = (isinstance(sig, dict) and sig.get("name") == "marschner_lobb" and all(
            finite_number(sig.get(k)) for k in ("fm", "alpha")))
        if not ok:
            raise damaged(p, f"signal {sig!r} in its bcl attribute (need null or "
                              f"{{'name': 'marschner_lobb', 'fm': number, 'alpha': number}})")
    if "space" in attrs and attrs["space"] not in SPACES:
        raise damaged(p, f"space {attrs['space']!r} in its bcl attribute (need one of "
                          f"{', '.join(SPACES)})")
    d = attrs.get("direction")
    if d is not None and (not isinstance(d, list) or len(d) != 3 or not all(
            isinstance(row, list) and len(row) == 3 and all(
                finite_number(x)
                for x in row) for row in d)):
        raise damaged(p, f"direction {d!r} in its bcl attribute (need three rows of three "
                          f"finite numbers)")
    content, coefficients_for = attrs.get("content", "samples"), attrs.get("coefficients_for")
    if content not in ("samples", "coefficients") or (content == "coefficients") != bool(
            coefficients_for):
        raise damaged(p, f"inconsistent content {content!r} / coefficients_for "
                          f"{coefficients_for!r} in its bcl attribute")
    if not isinstance(attrs.get("source", {}), dict):
        raise damaged(p, f"source {attrs.get('source')!r} in its bcl attribute (need an "
                          f"object of provenance fields)")
    if "modality" in attrs and attrs["modality"] not in MODALITIES:
        raise damaged(p, f"modality {attrs['modality']!r} in its bcl attribute (need one of "
                          f"{', '.join(MODALITIES)})")
    if "statistics" in attrs:
        try:
            Statistics.from_json(attrs["statistics"])
        except ValueError as exc:
            raise damaged(p, f"{exc} in its bcl attribute") from None
    unit = attrs.get("unit")
    if unit is not None and (not isinstance(unit, str) or not unit):
        raise damaged(p, f"unit {unit!r} in its bcl attribute (need null or a unit name such "
                          f"as 'millimeter')")
    levels = attrs.get("levels", 1)
    if (isinstance(levels, bool) or not isinstance(levels, int) or levels < 1
            or levels > max_levels(shape)
            or (levels > 1 and (lattice != "bcc" or attrs.get("version") == 1))):
        raise damaged(p, f"levels {levels!r} in its bcl attribute (need a whole number >= 1 "
                          f"whose coarsest level keeps a sample per axis, and > 1 only in a "
                          f"version-2 BCC file)")
    return lattice, tuple(shape)  # type: ignore[return-value]


"""OME-NGFF image metadata: the `ome` attribute bcl writes for each sub-lattice, and the
placement (spacing, origin, unit) read back from any OME-Zarr image, bcl's or another tool's.

A BCC volume cannot be one NGFF image: a channel axis shares one transform, so `b` would sit
half a cell out of place. Each sub-lattice is therefore its own image (version 2 of the BCC
file, docs/conversion.md). `placement` is shared by `bcl.load`'s check of those images and by
`bcl convert`'s OME-Zarr reader, so both accept and refuse the same things: one multiscales
image, space axes z, y, x (after any length-1 time or channel axes), scale and translation
only, the first dataset the finest level.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from .jsonfile import finite_number

NGFF_VERSION = "0.5"
READS = ("0.4", "0.5")          # 0.4: zarr v2, attributes at the top; 0.5: zarr v3, under "ome"
SPACE = ("z", "y", "x")
# the space units NGFF allows (UDUNITS-2 names)
UNITS = ("angstrom", "attometer", "centimeter", "decimeter", "exameter", "femtometer", "foot",
         "gigameter", "hectometer", "inch", "kilometer", "megameter", "meter", "micrometer",
         "mile", "millimeter", "nanometer", "parsec", "petameter", "picometer", "terameter",
         "yard", "yoctometer", "yottameter", "zeptometer", "zettameter")


def check_unit(unit: str | None) -> str | None:
    """`unit` if NGFF allows it as a space unit (None: unknown, left out of the axes)."""
    if unit is not None and unit not in UNITS:
        raise ValueError(f"unit {unit!r} is not an OME-NGFF space unit; use one of "
                         f"{', '.join(UNITS)}, or None where the unit is unknown")
    return unit


def image_metadata(name: str, levels: Sequence[tuple[Sequence[float], Sequence[float]]],
                   unit: str | None = None) -> dict[str, Any]:
    """The `ome` attribute of an image of one dataset per level, at paths "0", "1", ...:
    `levels` lists (spacing, origin) per level, finest first, so that sample [k, j, i] of
    level n lies at world `origin + spacing * (i, j, k)`; spacing and origin are (x, y, z),
    NGFF lists z, y, x."""
    axes = [{"name": n, "type": "space", **({"unit": unit} if unit else {})} for n in SPACE]
    datasets = [{"path": str(k), "coordinateTransformations": [
        {"type": "scale", "scale": [float(h) for h in spacing][::-1]},
        {"type": "translation", "translation": [float(o) for o in origin][::-1]}]}
        for k, (spacing, origin) in enumerate(levels)]
    return {"version": NGFF_VERSION,
            "multiscales": [{"name": name, "axes": axes, "datasets": datasets}]}


@dataclass(frozen=True)
class Placement:
    """Where an NGFF image's full-resolution samples lie: `path` of that dataset, `spacing`
    and `origin` in (x, y, z), the space `unit` (None if not given), and the index of each
    axis before the space axes (time, channel), which must have length 1."""

    path: str
    spacing: tuple[float, float, float]
    origin: tuple[float, float, float]
    unit: str | None
    extra_axes: tuple[str, ...] = ()


def _transform(transforms: Any, where: str, n: int) -> tuple[list[float], list[float]]:
    """(scale, translation) of one list of coordinateTransformations over n axes."""
    if not isinstance(transforms, list) or not transforms:
        raise ValueError(f"{where}: coordinateTransformations must be a list holding a scale")
    kinds = [t.get("type") if isinstance(t, dict) else t for t in transforms]
    unknown = [k for k in kinds if k not in ("scale", "translation")]
    if unknown:
        raise ValueError(f"{where}: coordinate transformation {unknown[0]!r} is not supported; "
                         f"bcl maps only 'scale' then 'translation' (resample the image onto "
                         f"an axis-aligned grid first)")
    if kinds not in (["scale"], ["scale", "translation"]):
        raise ValueError(f"{where}: coordinateTransformations {kinds} are not supported; bcl "
                         f"maps one 'scale', then at most one 'translation'")
    values = []
    for t, kind in zip(transforms, kinds):
        v = t.get(kind)
        if "path" in t or v is None:
            raise ValueError(f"{where}: the {kind} is stored in a file ({t.get('path')!r}); "
                             f"bcl reads only a {kind} written in the metadata")
        if (not isinstance(v, list) or len(v) != n or not all(
                finite_number(x)
                for x in v)):
            raise ValueError(f"{where}: {kind} {v!r} must be {n} finite numbers, one per axis")
        values.append([float(x) for x in v])
    return values[0], values[1] if len(values) > 1 else [0.0] * n


def _multiscale(attrs: Any, where: str) -> tuple[dict[str, Any], str]:
    """The one multiscales entry of an image's attributes and its NGFF version."""
    ome = attrs.get("ome", attrs) if isinstance(attrs, dict) else {}
    multiscales = ome.get("multiscales") if isinstance(ome, dict) else None
    if not isinstance(multiscales, list) or not multiscales:
        raise ValueError(f"{where}: not an OME-NGFF image (no 'multiscales' in its attributes)")
    if len(multiscales) != 1:
        names = ", ".join(repr(m.get("name")) for m in multiscales if isinstance(m, dict))
        raise ValueError(f"{where}: holds {len(multiscales)} multiscales images ({names}); bcl "
                         f"reads an image with one: copy the one you want into its own group")
    ms = multiscales[0]
    version = str(ome.get("version") or (ms.get("version") if isinstance(ms, dict) else None))
    if version not in READS:
        raise ValueError(f"{where}: OME-NGFF version {version!r} is not supported; bcl reads "
                         f"{' and '.join(READS)}")
    if not isinstance(ms, dict) or not isinstance(ms.get("datasets"), list) or not ms["datasets"]:
        raise ValueError(f"{where}: its multiscales entry lists no datasets")
    return ms, version


def _axes(ms: dict[str, Any], where: str) -> tuple[tuple[str, ...], str | None]:
    """(names of the axes before z, y, x; the space unit) after checking the axes."""
    axes = ms.get("axes")
    if (not isinstance(axes, list)
            or not all(isinstance(a, dict) and isinstance(a.get("name"), str) for a in axes)):
        raise ValueError(f"{where}: axes {axes!r} must be a list of {{'name', 'type'}} objects")
    names = [a["name"] for a in axes]
    space = [a for a in axes if a.get("type") == "space"]
    if [a["name"] for a in space] != list(SPACE) or names[-3:] != list(SPACE):
        raise ValueError(f"{where}: axes {names} are not supported; bcl reads a 3D image whose "
                         f"last axes are the space axes z, y, x (in that order)")
    units = {a.get("unit") for a in space}
    if len(units) != 1:
        raise ValueError(f"{where}: the space axes have different units "
                         f"({', '.join(sorted(map(str, units)))}); bcl needs one length unit")
    return tuple(names[:-3]), units.pop()


def placements(attrs: Any, where: str) -> list[Placement]:
    """The placement of every dataset (level) of the NGFF image whose group attributes are
    `attrs`, in the metadata's order, the first the finest (`where` names the image in
    errors); a ValueError names anything bcl cannot map."""
    ms, _ = _multiscale(attrs, where)
    extra, unit = _axes(ms, where)
    n = len(extra) + 3
    levels = []
    for i, ds in enumerate(ms["datasets"]):
        if not isinstance(ds, dict) or not isinstance(ds.get("path"), str):
            raise ValueError(f"{where}: dataset {i} has no 'path'")
        levels.append(_transform(ds.get("coordinateTransformations"),
                                 f"{where}, dataset {ds['path']!r}", n))
    if any(s[a] < levels[0][0][a] for s, _ in levels[1:] for a in range(n)):
        raise ValueError(f"{where}: its first dataset {ms['datasets'][0]['path']!r} is not the "
                         f"finest level (a later one has a smaller scale); bcl reads the first")
    outer = None
    if ms.get("coordinateTransformations") is not None:   # applied after the dataset's own
        outer = _transform(ms["coordinateTransformations"], where, n)
    out = []
    for ds, (scale, shift) in zip(ms["datasets"], levels):
        if outer is not None:
            scale = [s * o for s, o in zip(scale, outer[0])]
            shift = [t * o + u for t, o, u in zip(shift, outer[0], outer[1])]
        if not all(s > 0 for s in scale[-3:]):
            raise ValueError(f"{where}: scale {scale[-3:]} (z, y, x) of dataset {ds['path']!r} "
                             f"must be positive; bcl does not map flipped or collapsed axes")
        out.append(Placement(ds["path"], tuple(scale[-3:][::-1]),  # type: ignore[arg-type]
                             tuple(shift[-3:][::-1]), unit, extra))  # type: ignore[arg-type]
    return out


def placement(attrs: Any, where: str) -> Placement:
    """The full-resolution placement of the NGFF image whose group attributes are `attrs`
    (`where` names it in errors); a ValueError names anything bcl cannot map."""
    return placements(attrs, where)[0]

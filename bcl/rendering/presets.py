"""Transfer-function presets, one table for `bcl render --tf NAME`, the viewer and the widget.

Two kinds (docs/rendering.md, "Presets"):
- CT presets in Hounsfield units (air -1000, fat -100, water 0, soft tissue 20..80, contrast
  vessels 150..400, bone 300..1900), offered for a volume whose modality is "ct"; their
  opacities are per millimetre of ray (reference_step 1 world unit, scans being in mm), so
  they mean the same at every step and spacing;
- percentile presets, whose control points are fractions of the volume's robust span (its
  0.5th to 99.5th percentile of `a`, bcl.lattice.statistics), offered for every volume;
  their opacities are per default step (half the smallest spacing), as the old presets'.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

from ..lattice.statistics import Statistics
from .transfer import TransferFunction

HU = "hu"              # control points in Hounsfield units
FRACTION = "fraction"  # control points as fractions of the robust span [low, high]
PER_MM = 1.0           # the reference step of the CT presets: opacity per world unit (mm)


@dataclass(frozen=True)
class Preset:
    """A colormap over `colour_range` and opacity control points (value, opacity), both in
    `units`; `summary` says what it shows."""

    colormap: str
    colour_range: tuple[float, float]
    opacity: tuple[tuple[float, float], ...]
    units: str
    summary: str

    def spec(self, statistics: Statistics) -> dict[str, Any]:
        """The preset in the volume's data units, TransferFunction.from_dict's form (what
        snapshots and the viewer's page get)."""
        def at(f: float) -> float:
            return f if self.units == HU else statistics.low + f * (
                statistics.high - statistics.low)
        lo, hi = (at(v) for v in self.colour_range)
        if not lo < hi:   # a constant volume: any span, the table is flat anyway
            lo, hi = lo - 0.5, lo + 0.5
        points = [[at(v), a] for v, a in self.opacity]
        if any(b[0] <= a[0] for a, b in zip(points, points[1:])):
            points = [[lo + (hi - lo) * k / (len(points) - 1), a]
                      for k, (_, a) in enumerate(points)]
        return {"colormap": self.colormap, "value_range": [lo, hi], "opacity": points,
                **({"reference_step": PER_MM} if self.units == HU else {})}

    def transfer_function(self, statistics: Statistics) -> TransferFunction:
        return TransferFunction.from_dict(self.spec(statistics))


PRESETS: dict[str, Preset] = {
    # percentile presets (fractions of the robust span), for every volume
    "gray ramp": Preset("gray", (0.0, 1.0), ((0.5, 0.0), (1.0, 0.5)), FRACTION,
                        "the upper half of the values, more opaque as they rise (default)"),
    "bone ramp": Preset("bone", (0.0, 1.0), ((0.2, 0.0), (0.6, 0.15), (1.0, 0.8)), FRACTION,
                        "a steeper ramp from a fifth of the span"),
    "viridis band": Preset("viridis", (0.0, 1.0), ((0.35, 0.0), (0.5, 0.6), (0.65, 0.0)),
                           FRACTION, "a band around the middle of the span"),
    "hot linear": Preset("hot", (0.0, 1.0), ((0.0, 0.0), (1.0, 0.3)), FRACTION,
                         "every value, faintly (the volume's inside)"),
    # CT presets in Hounsfield units, opacity per mm
    "ct bone": Preset("bone", (0.0, 1500.0), ((150.0, 0.0), (400.0, 0.3), (1000.0, 0.9)), HU,
                      "bone (above 150 HU); soft tissue and air transparent (default on CT)"),
    "ct skin": Preset("pink", (-1000.0, 500.0), ((-600.0, 0.0), (-400.0, 0.9)), HU,
                      "the body's surface: everything denser than -500 HU, opaque"),
    "ct soft tissue": Preset("copper", (-200.0, 300.0),
                             ((-150.0, 0.0), (-50.0, 0.02), (100.0, 0.02), (250.0, 0.0)), HU,
                             "soft tissue and organs (-50..100 HU), faint"),
    "ct lung": Preset("Blues_r", (-1000.0, -300.0),
                      ((-900.0, 0.0), (-800.0, 0.04), (-600.0, 0.04), (-450.0, 0.0)), HU,
                      "aerated lung (-850..-500 HU); air, blankets and padding transparent"),
    "ct vessels": Preset("hot", (0.0, 1200.0), ((120.0, 0.0), (200.0, 0.6), (400.0, 0.8)), HU,
                         "contrast-filled vessels (above 150 HU) and bone"),
}
DEFAULT = {"ct": "ct bone"}        # the DVR preset by modality; others: DEFAULT_ANY
DEFAULT_ANY = "gray ramp"


def offered(modality: str | None) -> list[str]:
    """The presets that fit a volume of `modality`: the percentile ones, and on a CT the HU
    ones, its default first."""
    first = default_name(modality)
    fits = [n for n, p in PRESETS.items() if p.units == FRACTION or modality == "ct"]
    return [first, *(n for n in fits if n != first)]


def default_name(modality: str | None) -> str:
    return DEFAULT.get(modality or "", DEFAULT_ANY)


def is_preset(name: str) -> bool:
    return name in PRESETS


def is_colormap(name: str) -> bool:
    import matplotlib

    return name in matplotlib.colormaps


def unknown(name: object) -> ValueError:
    """The error for a transfer function that is none of a preset, a colormap, a file."""
    return ValueError(f"unknown transfer function {name!r}: give a preset ("
                      f"{', '.join(PRESETS)}), a matplotlib colormap (gray, bone, viridis, "
                      f"magma, ...) or a .json file")


def preset_tf(name: str, statistics: Statistics, modality: str | None,
              label: str = "the volume") -> TransferFunction:
    """Preset `name` for a volume with these statistics and modality; a CT preset on a volume
    not marked CT warns (its Hounsfield units may mean nothing there) and is still made."""
    if name not in PRESETS:
        raise unknown(name)
    preset = PRESETS[name]
    if preset.units == HU and modality != "ct":
        said = f"modality {modality}" if modality else "no modality recorded"
        warnings.warn(f"preset {name!r} is in Hounsfield units, for CT; {label} has {said} "
                      f"(bcl convert --modality ct records it); rendering it anyway",
                      stacklevel=2)
    return preset.transfer_function(statistics)


def preset(name: str, volume) -> TransferFunction:
    """Preset `name` (PRESETS) in `volume`'s units: `bcl render --tf NAME` in Python (also
    what `tf="NAME"` means to bcl.render); an unknown name is an error listing the presets
    and how to make any other table (Python takes no colormap names or files here)."""
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}: give one of {', '.join(PRESETS)}, or a "
                         f"bcl.TransferFunction (from_colormap, load)")
    return preset_tf(name, volume.statistics, volume.modality)


def default_tf(volume) -> TransferFunction:
    """The DVR transfer function of `volume` when none is given."""
    return PRESETS[default_name(volume.modality)].transfer_function(volume.statistics)


def default_opacity(statistics: Statistics) -> list[tuple[float, float]]:
    """The opacity points a colormap --tf gets when --opacity is not given: the default
    percentile preset's, in data units."""
    return [tuple(p) for p in PRESETS[DEFAULT_ANY].spec(statistics)["opacity"]]

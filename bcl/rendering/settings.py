"""A rendering mode's settings, each declared once: its name, what values it takes (type and
range), its default and the fields of the view struct (`bcl_view`) it fills. The Python API
(`Renderer.frame`), `bcl render`'s options, the viewer's messages and its snapshot files all
check a value through its `Setting` (`check_settings`), and the C struct's fields are made
from the same declarations (bcl/rendering/view.py), so none of them can disagree.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyopencl.cltypes as cltypes

from ..lattice.volume import F32_MAX
from .presets import PRESETS, preset
from .shading import Shading
from .transfer import PRE_ENTRIES, TransferFunction

FLOAT, INT, FLOAT4 = np.dtype(np.float32), np.dtype(np.int32), cltypes.float4
# a default the data choose: the volume -> the value (docs/rendering.md, "Defaults")
FromVolume = Callable[[Any], Any]
# what fills a setting's fields: (its value, every setting of the frame, the volume) -> fields
Fill = Callable[[Any, Mapping[str, Any], Any], dict[str, Any]]


class SettingTypeError(TypeError, ValueError):
    """A setting given a value of the wrong type: a TypeError, and a ValueError as every
    other refused setting (callers that catch bad input catch ValueError)."""


@dataclass(frozen=True)
class Field:
    """One named field of the view struct: its C type (from a numpy dtype) and meaning."""

    name: str
    dtype: np.dtype
    summary: str


@dataclass(frozen=True)
class Setting:
    """One setting of a mode. `default`: its value when not given, unless `from_volume`
    chooses it from the data; `fields`: the view struct's fields it fills, by `fill`
    (without one: its value into its one field); `options`: the `bcl render` options that
    set it; `shown_when`: (another setting of the mode, the value as JSON) where it changes
    the frame only with that value (curvature_scale under shading 'curvature'), so a
    control of it is shown then only."""

    name: str
    summary: str
    default: Any = None
    from_volume: FromVolume | None = None
    fields: tuple[Field, ...] = ()
    fill: Fill | None = None
    options: tuple[str, ...] = ()
    shown_when: tuple[str, Any] | None = None

    @property
    def range(self) -> str:
        """The values it takes, in words (for errors and --help)."""
        raise NotImplementedError

    def check(self, value: Any) -> Any:
        """`value` as the renderer takes it, or SettingTypeError / ValueError naming the
        setting and its range."""
        raise NotImplementedError

    def refuse(self, value: Any) -> ValueError:
        return ValueError(f"{self.name} must be {self.range}, got {value!r:.60}")

    def wrong_type(self, value: Any) -> SettingTypeError:
        return SettingTypeError(f"{self.name} must be {self.range}, not {type(value).__name__}")

    def default_for(self, volume) -> Any:
        return self.from_volume(volume) if self.from_volume else self.default

    def to_json(self) -> dict[str, Any]:
        """The declaration as plain JSON (the viewer builds its controls from it): `kind` is
        the class's name in lower case, `range` the values it takes in words, then each
        field its kind adds that JSON can hold (a Number's `low`, `high`, ...); `shown_when`
        as {setting: value} or null."""
        common = {f.name for f in dataclasses.fields(Setting)}
        own = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
               if f.name not in common}
        return {"name": self.name, "kind": type(self).__name__.lower(),
                "summary": self.summary, "range": self.range,
                "shown_when": dict([self.shown_when]) if self.shown_when else None,
                **{k: list(v) if isinstance(v, tuple) else v for k, v in own.items()
                   if isinstance(v, (bool, int, float, str, tuple, type(None)))}}

    def fields_of(self, value: Any, settings: Mapping[str, Any], volume) -> dict[str, Any]:
        if self.fill is not None:
            return self.fill(value, settings, volume)
        return {self.fields[0].name: value} if self.fields else {}


@dataclass(frozen=True)
class Number(Setting):
    """A number in [low, high] (`low_open`: low excluded); `whole`: a whole number; `bounds`:
    the range in other words than the interval."""

    low: float = -F32_MAX
    high: float = F32_MAX
    low_open: bool = False
    whole: bool = False
    bounds: str | None = None

    @property
    def range(self) -> str:
        noun = "a whole number" if self.whole else "a number"
        return self.bounds or (f"{noun} in {'(' if self.low_open else '['}{self.low:.4g}, "
                               f"{self.high:.4g}]")

    def check(self, value: Any) -> float | int:
        if isinstance(value, (bool, np.bool_)) or not isinstance(
                value, (int, float, np.integer, np.floating)):
            raise self.wrong_type(value)
        if self.whole and not isinstance(value, (int, np.integer)):
            raise self.refuse(value)
        try:
            v = int(value) if self.whole else float(value)
        except OverflowError:   # an integer beyond float's range (JSON allows any)
            raise self.refuse(value) from None
        # a whole number is finite (and math.isfinite cannot take one beyond float's range)
        if not ((self.whole or math.isfinite(v)) and
                (self.low < v if self.low_open else self.low <= v) and v <= self.high):
            raise self.refuse(value)
        return v


@dataclass(frozen=True)
class Flag(Setting):
    """True or False."""

    @property
    def range(self) -> str:
        return "True or False"

    def check(self, value: Any) -> bool:
        if not isinstance(value, (bool, np.bool_)):
            raise self.wrong_type(value)
        return bool(value)


@dataclass(frozen=True)
class Choice(Setting):
    """One of the names in `choices`."""

    choices: tuple[str, ...] = ()

    @property
    def range(self) -> str:
        return f"one of {', '.join(map(repr, self.choices))}"

    def check(self, value: Any) -> str:
        if not isinstance(value, str):
            raise self.wrong_type(value)
        if value not in self.choices:
            raise self.refuse(value)
        return value


@dataclass(frozen=True)
class Window(Setting):
    """(level, width) in data units: a finite level, a positive finite width."""

    @property
    def range(self) -> str:
        return "(level, width) in data units, a finite level and a positive width"

    def check(self, value: Any) -> tuple[float, float]:
        numbers = (int, float, np.integer, np.floating)
        pair = isinstance(value, (tuple, list, np.ndarray))
        if not pair or any(isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers)
                           for v in value) or len(value) != 2:
            error = ValueError if pair and len(value) != 2 else SettingTypeError
            raise error(f"{self.name} must be (level, width) in data units, got "
                        f"{value!r:.60}")
        try:
            level, width = (float(v) for v in value)
        except OverflowError:
            level = width = math.inf
        needs = f"{self.name} (level, width) needs a finite level and a positive width"
        if not math.isfinite(level):
            raise ValueError(f"{needs}: the level must be finite, got ({level:g}, {width:g})")
        if not (math.isfinite(width) and 0 < width <= F32_MAX):
            raise ValueError(f"{needs}: the width must be positive (at most {F32_MAX:.4g}), "
                             f"got ({level:g}, {width:g})")
        return level, width


@dataclass(frozen=True)
class Transfer(Setting):
    """A TransferFunction, or a preset's name (made in the volume's units when resolved)."""

    @property
    def range(self) -> str:
        return f"a bcl.TransferFunction or a preset's name ({', '.join(PRESETS)})"

    def check(self, value: Any) -> TransferFunction | str:
        if isinstance(value, str):
            if value not in PRESETS:
                preset(value, None)   # the error listing the presets
            return value
        if not isinstance(value, TransferFunction):
            raise SettingTypeError(f"{self.name} must be a bcl.TransferFunction or a preset's "
                                   f"name, not {type(value).__name__}")
        return value


@dataclass(frozen=True)
class Lighting(Setting):
    """A bcl.Shading (its own fields checked where it is made), or one of the names in
    `styles`: shadings that are not Blinn-Phong (iso's 'curvature')."""

    styles: tuple[str, ...] = ()

    @property
    def range(self) -> str:
        return "a bcl.Shading" + "".join(f" or {name!r}" for name in self.styles)

    def check(self, value: Any) -> Shading | str:
        if isinstance(value, str) and self.styles:
            if value not in self.styles:
                raise self.refuse(value)
            return value
        if not isinstance(value, Shading):
            raise self.wrong_type(value)
        return value


def check_settings(mode: str, settings: Sequence[Setting], given: Mapping[str, Any],
                   owners: Mapping[str, Sequence[str]]) -> dict[str, Any]:
    """Every setting `given` (None: not given, left out) checked by its declaration in
    `settings`, those of mode `mode`; a setting of other modes (`owners`: name -> the modes
    that have it) or of none is a ValueError naming it (bcl.rendering.modes.check_settings
    adds a mode's rules and the defaults)."""
    own = {s.name: s for s in settings}
    out: dict[str, Any] = {}
    for name, value in given.items():
        if name not in own:
            modes = owners.get(name)
            if modes:
                which = (f"modes {' and '.join(map(repr, modes))}" if len(modes) > 1
                         else f"mode {modes[0]!r}")
                raise ValueError(f"{name} is a setting of {which}, not of mode {mode!r}")
            raise ValueError(f"unknown setting {name!r} of mode {mode!r}; its settings: "
                             f"{', '.join(own)}")
        if value is not None:
            out[name] = own[name].check(value)
    return out


def transfer_function(value: TransferFunction | str | None, volume) -> TransferFunction | None:
    """A checked tf setting as the renderer uses it: a preset's name made in `volume`'s units."""
    return preset(value, volume) if isinstance(value, str) else value


# -- the fills of the settings that are not one value in one field ------------------------

def half_spacing(volume) -> float:
    """The default marching step and central-difference offset: half the smallest spacing."""
    return 0.5 * min(volume.spacing)


def reference_step(tf: TransferFunction, volume) -> float:
    """The step `tf`'s opacities are per (None in the table: the default step)."""
    return tf.reference_step if tf.reference_step else half_spacing(volume)


def tf_fields(tf: TransferFunction | None, settings: Mapping[str, Any],
              volume) -> dict[str, Any]:
    """The table's lookup (tf_low, tf_scale, tf_entries), its transparent ends, the
    pre-integrated table's size and dvr's compositing constants."""
    if tf is None:
        return {}
    lo, hi = tf.value_range
    first, last = tf.opaque_span()
    reference = reference_step(tf, volume)
    out = dict(tf_low=lo, tf_scale=(len(tf) - 1) / (hi - lo), tf_entries=len(tf),
               tf_clear_below=first - 1, tf_clear_above=last + 1,
               inv_reference_step=1.0 / reference, step_ratio=settings["step"] / reference)
    if settings.get("preintegrated"):
        entries = min(len(tf), PRE_ENTRIES)
        out.update(pre_entries=entries, pre_scale=(entries - 1) / (len(tf) - 1))
    return out


TF_FIELDS = (
    Field("tf_low", FLOAT, "the table's lowest value"),
    Field("tf_scale", FLOAT, "(K - 1) / (hi - lo): value -> table index"),
    Field("tf_entries", FLOAT, "K, the table's entries"),
    Field("tf_clear_below", FLOAT, "table indices at or below this are transparent"),
    Field("tf_clear_above", FLOAT, "table indices at or above this are transparent"),
    Field("pre_entries", INT, "dvr pre-integrated: the table's side P"),
    Field("pre_scale", FLOAT, "dvr pre-integrated: (P - 1) / (K - 1)"),
    Field("inv_reference_step", FLOAT, "dvr: 1 / the step the opacities are per"),
    Field("step_ratio", FLOAT, "dvr: step / that reference step"),
)


def shading_fields(shading: Shading | str | None, settings: Mapping[str, Any],
                   volume) -> dict[str, Any]:
    """Blinn-Phong's terms; a named style (curvature) is lit by the default's ambient and
    diffuse terms."""
    s = shading if isinstance(shading, Shading) else Shading()
    return dict(ambient=s.ambient, diffuse=s.diffuse, specular=s.specular,
                shininess=s.shininess, color=s.color)


SHADING_FIELDS = (
    Field("ambient", FLOAT, "Blinn-Phong: ambient"), Field("diffuse", FLOAT, "diffuse"),
    Field("specular", FLOAT, "specular"), Field("shininess", FLOAT, "shininess"),
    Field("color", FLOAT4, "the surface's rgb (iso)"),
)

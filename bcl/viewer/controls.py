"""The viewer's setting controls, made from the modes' setting declarations
(bcl/rendering/settings.py, modes.py) so that a setting declared in a mode appears on the
page and in the widget with no edit here or in the page script: the `info` message's
`settings` (one entry per setting name: its declaration's JSON, a label, the modes offering
it and its default in each for this volume), and the conversions between a setting's value
as Renderer.frame takes it and as the protocol's JSON carries it. The page knows how to draw
each kind (number, flag, window, transfer, lighting: a checkbox, or a select of its values
where it is always on or has styles); a kind it does not know gets a JSON text field, its
value checked by its declaration on the server. A setting declared `shown_when` another
has a value is shown only then.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..rendering.modes import MODES
from ..rendering.settings import Lighting, Number, Setting, Transfer
from ..rendering.shading import Shading

if TYPE_CHECKING:
    from .core import Viewer

# a Number whose declared range spans at most this gets a slider beside its field (the
# others are bounded only by float32's range)
SLIDER_SPAN = 1e6


def declarations() -> dict[str, list[tuple[str, Setting]]]:
    """Setting name -> (mode, declaration) for each mode that has it, in MODES' order; read
    from MODES on each call (a setting added to a mode is offered at once)."""
    out: dict[str, list[tuple[str, Setting]]] = {}
    for mode in MODES.values():
        for s in mode.settings:
            out.setdefault(s.name, []).append((mode.name, s))
    return out


def lighting_values(setting: Lighting) -> list[bool | str]:
    """The values a Lighting takes on the page, as JSON: false (unshaded) where the mode may
    leave it off (no default), true (Blinn-Phong, bcl.Shading()), then its styles' names
    (iso's 'curvature'). The page draws a checkbox for [false, true], else a select."""
    return [*([False] if setting.default is None else []), True, *setting.styles]


def offered(setting: Setting) -> bool:
    """Whether the viewer has a control for `setting`: every one but a Lighting with only
    one value (always shaded, by Blinn-Phong only: nothing to choose)."""
    return not (isinstance(setting, Lighting) and len(lighting_values(setting)) < 2)


def frame_value(setting: Setting, value: Any) -> Any:
    """A value a message gave (already checked, not None) as Renderer.frame takes it: a
    Lighting's true is bcl.Shading(), false none (the mode's default), a style its name."""
    if isinstance(setting, Lighting) and isinstance(value, bool):
        return Shading() if value else None
    return value


def json_value(value: Any) -> Any:
    """A setting's value as the state's JSON shows it: a Shading as true (a style, a string,
    as itself), a tuple as a list, numpy scalars as Python numbers, anything else that is
    not JSON as None."""
    if isinstance(value, Shading):
        return True
    if isinstance(value, (tuple, list)):
        return [json_value(v) for v in value]
    if isinstance(value, dict):
        return {str(k): json_value(v) for k, v in value.items()}
    if isinstance(value, np.generic):
        value = value.item()
    return value if value is None or isinstance(value, (bool, int, float, str)) else None


def _default(viewer: Viewer, setting: Setting) -> Any:
    """`setting`'s default on `viewer`'s volume, as JSON: a transfer function's is the
    viewer's starting preset (the page picks presets by name)."""
    if isinstance(setting, Transfer):
        return viewer.default_state().tf
    if isinstance(setting, Lighting):
        return setting.default is not None
    return json_value(setting.default_for(viewer.volume))


def _slider(viewer: Viewer, name: str, setting: Number, modes: list[str]) -> list | None:
    """The [low, high] a slider spans: the starting filter's data range for a setting that
    shows nothing outside it (Mode.empty_outside_data: iso; a frame's `iso_range` follows
    the filter), else the declared range where it is short."""
    if any(name in MODES[m].empty_outside_data for m in modes):
        return list(viewer.iso_range(viewer.default_state()))
    if math.isfinite(setting.high - setting.low) and setting.high - setting.low <= SLIDER_SPAN:
        return [setting.low, setting.high]
    return None


def controls(viewer: Viewer) -> list[dict[str, Any]]:
    """The `info` message's `settings`: per setting name of the viewer's modes, in the
    modes' order, `name`, `kind`, `summary`, `range` (and a Number's `low`, `high`,
    `low_open`, `whole`) from its declaration (that of the first mode offering it),
    `label`, `modes` (those offering it), `default` (mode -> its default here) and, for a
    Number, `slider` ([low, high] or None), for a Lighting `values` (mode ->
    `lighting_values`)."""
    out = []
    for name, owners in declarations().items():
        owners = [(m, s) for m, s in owners if offered(s)]
        if not owners:
            continue
        setting = owners[0][1]
        modes = [m for m, _ in owners]
        entry = {**setting.to_json(), "label": name.replace("_", " "), "modes": modes,
                 "default": {m: _default(viewer, s) for m, s in owners}}
        if isinstance(setting, Number):
            entry["slider"] = _slider(viewer, name, setting, modes)
        if isinstance(setting, Lighting):   # per mode: iso's and dvr's differ
            entry["values"] = {m: lighting_values(s) for m, s in owners}
        out.append(entry)
    return out

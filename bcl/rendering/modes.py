"""Rendering modes: what a ray does with its samples. Each is one piece of OpenCL
(cl/rendering/modes/<name>.cl: its state, init, step, block test and finish) slotted into
the one marching skeleton (cl/rendering/raycast.cl) by the build-time define BCL_MODE, after
the shared helpers it calls, and one `Mode` here declaring its settings (`Setting`s:
bcl/rendering/settings.py), from which come their checks (`check_settings`), the view
struct's fields the piece reads, `bcl render`'s options and the viewer's messages and
snapshots (docs/architecture.md, "Adding a mode").
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from ..lattice.volume import F32_MAX
from .presets import default_tf
from .settings import (
    FLOAT,
    INT,
    SHADING_FIELDS,
    TF_FIELDS,
    Choice,
    Field,
    Flag,
    Lighting,
    Number,
    Setting,
    Transfer,
    Window,
    half_spacing,
    shading_fields,
    tf_fields,
)
from .settings import check_settings as check_declared
from .shading import Shading

RAY = "rendering/ray.h"        # the value along a ray, the gradient, the ray: every mode's
SKIP = "rendering/skip.h"      # the skeleton's walk through the skipping grid
SHADE = "rendering/shade.h"    # Blinn-Phong
CURVATURE = "rendering/curvature.h"   # iso's curvature shading (BCL_CURVATURE builds)
TF = "rendering/tf.h"          # the transfer function

MAX_REFINE_STEPS = 64
TERMINATION_OPACITY = 0.99   # dvr: a ray stops once this opaque (early ray termination)
LENGTH = dict(low=0.0, low_open=True, high=F32_MAX / 4,
              bounds=f"a positive length in world units, at most {F32_MAX / 4:.4g} "
                     f"(float32's range / 4)")

# Every mode's: the march and the skeleton's gradient.
STEP = Number("step", "the marching step in world units (default: half the smallest "
              "spacing)", from_volume=half_spacing, options=("--step",),
              fields=(Field("step", FLOAT, "the marching step, world units"),), **LENGTH)
GRADIENT_DELTA = Number(
    "gradient_delta", "the central-difference offset in world units (default: half the "
    "smallest spacing)", from_volume=half_spacing,
    fields=(Field("gradient_delta", FLOAT, "the central-difference offset, world units"),),
    **LENGTH)
COMMON = (STEP, GRADIENT_DELTA)

# What shades a mode that shades: a build-time choice (only one of the two is compiled;
# cl/rendering/ray.h), so a frame asking for the other builds (once) its own program.
GRADIENTS = ("analytic", "central")
GRADIENT = Choice(
    "gradient", "the gradient that shades: 'central' (the default), central differences "
    "offset gradient_delta (six evaluations; the paper's images), or 'analytic', the "
    "filter's exact gradient (one evaluation, which also gives the value; faster for the "
    "linear filters, slower for the cubic ones, faceted on piecewise-linear filters: "
    "docs/rendering.md, Gradients)", choices=GRADIENTS, options=("--gradient",),
    shown_when=("shading", True))   # Blinn-Phong's: curvature takes the exact one, unshaded none
EXACT_GRADIENT = ("BCL_EXACT_GRADIENT", "BCL_DERIVATIVES=1")
# iso's shading 'curvature': the filter's exact gradient and Hessian at each hit
CURVATURE_SHADING = "curvature"
CURVATURE_DEFINES = ("BCL_EXACT_GRADIENT", "BCL_CURVATURE", "BCL_DERIVATIVES=2")
CURVATURE_CELLS = 4.0   # the default curvature_scale, in cells (the smallest spacing)
CURVATURE_ONLY = ("shading", CURVATURE_SHADING)   # the curvature settings' `shown_when`


def curvature_kind(gradient: str | None, reconstruction) -> str:
    """The build of curvature shading ('curvature': the filter's exact gradient and
    Hessian), or a ValueError for a filter without second derivatives (naming the ones
    that have them) or with gradient 'central' asked for."""
    if reconstruction.derivatives < 2:
        from ..filters.registry import FILTERS

        lattice = getattr(reconstruction, "lattice", None)
        able = [n for n, f in FILTERS.items()
                if f.derivatives >= 2 and lattice in (None, f.lattice)]
        raise ValueError(f"shading 'curvature' needs a filter with second derivatives; "
                         f"filter {reconstruction.name!r} has none: use one of "
                         f"{', '.join(able)}")
    if gradient == "central":
        raise ValueError("shading 'curvature' takes the filter's exact gradient and Hessian: "
                         "leave gradient unset or give 'analytic'")
    return CURVATURE_SHADING


def gradient_kind(value: str | None, reconstruction, shading: Any = None) -> str:
    """The gradient a frame shades with: `value`, where None central differences, the
    paper's (measured, docs/rendering.md: the exact gradient of a linear filter is piecewise
    constant, 7x further from the true normal on Marschner-Lobb; a cubic filter's is the
    more accurate and 6-8x faster in shaded dvr, about even in iso: worth asking for; the
    analytic signal shades with its exact gradient either way);
    ValueError for 'analytic' with a filter that has none. With `shading` 'curvature':
    'curvature' (curvature_kind)."""
    if shading == CURVATURE_SHADING:
        return curvature_kind(value, reconstruction)
    exact = reconstruction.derivatives >= 1
    if value is None:
        return "central"
    if value == "analytic" and not exact:
        raise ValueError(f"gradient 'analytic' needs a filter with an exact gradient; filter "
                         f"{reconstruction.name!r} has none: use gradient 'central'")
    return value

TRANSFER = Transfer(
    "tf", "the transfer function: a bcl.TransferFunction or a preset's name (bcl.preset)",
    fields=TF_FIELDS, fill=tf_fields, options=("--tf", "--opacity", "--tf-range"))
SHADING = Lighting("shading", "Blinn-Phong shading", fields=SHADING_FIELDS,
                   fill=shading_fields)


def _refine_steps(value: int, settings: Mapping[str, Any], volume) -> dict[str, int]:
    return {"refine_steps": value if settings["refine"] else 0}


def _curvature_lines(value: bool, settings: Mapping[str, Any], volume) -> dict[str, int]:
    return {"curvature_lines": int(value)}


def _window(window: tuple[float, float] | None, settings: Mapping[str, Any],
            volume) -> dict[str, float]:
    level, width = window if window is not None else (0.0, 1.0)
    return dict(window_low=level - width / 2, window_scale=1.0 / width,
                window_tf=int(window is None and settings.get("tf") is not None))


ISO_SETTINGS = (
    *COMMON,
    Number("iso", "the iso-value in data units (default: Otsu's threshold of a; 0.5 on "
           "Marschner-Lobb)", from_volume=lambda volume: volume.statistics.iso,
           fields=(Field("iso", FLOAT, "the iso-value; values at or above it are inside"),),
           options=("--iso",)),
    Flag("refine", "bisect each hit, refine_steps steps", default=True,
         options=("--no-refine",)),
    Number("refine_steps", "bisection steps per hit", default=8, low=0, high=MAX_REFINE_STEPS,
           whole=True, fill=_refine_steps,
           fields=(Field("refine_steps", INT, "bisection steps per hit (0: no refinement)"),)),
    replace(SHADING, summary="Blinn-Phong shading, or 'curvature': the colour of the "
            "principal curvatures k1 >= k2 at each hit from the filter's exact Hessian (a "
            "filter with second derivatives; docs/rendering.md, Curvature shading)",
            default=Shading(), styles=(CURVATURE_SHADING,), options=("--shade",)),
    GRADIENT,
    Number("curvature_scale", "shading 'curvature': the radius of curvature in world units "
           "at and below which the colour is fully saturated (flat is grey; default: "
           f"{CURVATURE_CELLS:g} times the smallest spacing)",
           from_volume=lambda volume: CURVATURE_CELLS * min(volume.spacing),
           options=("--curvature-scale",), shown_when=CURVATURE_ONLY,
           fields=(Field("curvature_scale", FLOAT, "curvature shading: the curvedness times "
                         "this saturates at 1"),), **LENGTH),
    Flag("curvature_lines", "shading 'curvature': ridge and valley lines, black where k1 "
         "(ridge) or -k2 (valley) reaches 1.5 / curvature_scale", default=False,
         options=("--curvature-lines",), shown_when=CURVATURE_ONLY,
         fill=_curvature_lines,
         fields=(Field("curvature_lines", INT, "curvature shading: 1 draws ridge and valley "
                       "lines"),)),
)
DVR_SETTINGS = (
    *COMMON,
    replace(TRANSFER, from_volume=default_tf),
    Number("termination_opacity", "a ray stops once this opaque", default=TERMINATION_OPACITY,
           low=0.0, low_open=True, high=1.0,
           fields=(Field("termination", FLOAT, "a ray stops once this opaque"),)),
    Flag("preintegrated", "composite each segment from the pre-integrated table (a coarser "
         "step matches a finer one)", default=False, options=("--preintegrated",)),
    replace(SHADING, summary="shade each sample with the filter's gradient in the transfer "
            "function's colour (default: unshaded)", options=("--shade",)),
    replace(GRADIENT, summary=GRADIENT.summary + " (with shading)"),
)
MIP_SETTINGS = (
    *COMMON,
    Window("window", "(level, width) in data units: the grey window (default: the 0.5th to "
           "99.5th percentile of a)", from_volume=lambda volume: volume.statistics.window,
           fill=_window, options=("--window",), fields=(
               Field("window_low", FLOAT, "level - width / 2"),
               Field("window_scale", FLOAT, "1 / width"),
               Field("window_tf", INT, "1: the colour from the transfer function instead"))),
    TRANSFER,
)


@dataclass(frozen=True)
class Mode:
    """A rendering mode: its piece cl/rendering/modes/<name>.cl, the helpers it calls and its
    settings. `either`: settings of which at most one may be given (the first's default applies
    when neither is); `skips_by_default`: empty-space skipping pays on most volumes, so the
    renderer turns it on unless asked not to (docs/performance.md); `composites`: it composites
    samples front to back through its transfer function (the table's opacities corrected for the
    step, per-sample shading a build variant, BCL_SHADE, and a table transparent over the data
    an empty frame); `empty_outside_data`: settings whose value outside the data range leaves
    the frame empty (a UserWarning says so); `merge`: how the images of a volume's bricks
    combine (bcl/rendering/bricks.py: 'over' front to back, 'nearest' hit, 'max'); `shades`: its
    piece shades with the gradient (a compositing one in its shaded variant only), whose kind,
    the `gradient` setting, is then part of the build."""

    name: str
    summary: str
    helpers: tuple[str, ...]
    uses_tf: bool    # reads a transfer function (then the kernel gets its table)
    settings: tuple[Setting, ...]
    skips_by_default: bool = True
    either: tuple[str, ...] = ()
    composites: bool = False
    empty_outside_data: tuple[str, ...] = ()
    merge: str = "nearest"
    shades: bool = False

    @property
    def source(self) -> str:
        return f"rendering/modes/{self.name}.cl"

    @property
    def pieces(self) -> tuple[str, ...]:
        """What the program joins before the skeleton, in order."""
        return (RAY, SKIP, *self.helpers, self.source)

    @property
    def defines(self) -> tuple[str, ...]:
        return (f"BCL_MODE={self.name}",)

    def gradient_defines(self, kind: str, shade: bool, reconstruction) -> tuple[str, ...]:
        """The build defines of gradient `kind` (gradient_kind) for the variant shaded or not
        (`shade`, a compositing mode's BCL_SHADE): the exact gradient's where that variant
        shades; none for central differences (so 'central' builds today's program), for an
        unshaded variant (one program whatever the kind) or for the analytic signal (its
        gradient is its own exact one either way); curvature shading's ('curvature')."""
        if kind == CURVATURE_SHADING:
            return CURVATURE_DEFINES
        shaded = self.shades and (shade or not self.composites)
        exact = kind == "analytic" and reconstruction.reads_samples
        return EXACT_GRADIENT if shaded and exact else ()

    def setting(self, name: str) -> Setting:
        return next(s for s in self.settings if s.name == name)


MODES: dict[str, Mode] = {m.name: m for m in (
    Mode("iso", "first hit of an iso-surface, Blinn-Phong shaded or coloured by its "
         "curvatures", (SHADE, CURVATURE), False,
         ISO_SETTINGS, empty_outside_data=("iso",), shades=True),
    Mode("dvr", "front-to-back emission-absorption through a transfer function",
         (SHADE, TF), True, DVR_SETTINGS, composites=True, merge="over", shades=True),
    Mode("mip", "maximum intensity projection, through a window or a transfer function",
         (TF,), True, MIP_SETTINGS, skips_by_default=False, either=("window", "tf"),
         merge="max"),
)}
# setting name -> the modes that have it (to name them when another mode is given it)
OWNERS: dict[str, tuple[str, ...]] = {}
for _mode in MODES.values():
    for _s in _mode.settings:
        OWNERS[_s.name] = (*OWNERS.get(_s.name, ()), _mode.name)


def get_mode(name: str | Mode) -> Mode:
    """The mode `name` names, or a ValueError listing the valid ones."""
    if isinstance(name, Mode):
        return name
    if not isinstance(name, str) or name not in MODES:
        raise ValueError(f"unknown mode {name!r}; valid modes: {', '.join(MODES)}")
    return MODES[name]


def _asks_nothing(name: str, value: Any) -> bool:
    """Whether another mode's setting `name` given `value` asks for nothing: None, or the
    fixed default of a mode that has it (`preintegrated=False` is accepted by every mode)."""
    defaults = [MODES[m].setting(name).default for m in OWNERS.get(name, ())]
    return value is None or any(type(value) is type(d) and value == d for d in defaults)


def check_settings(mode: str | Mode, given: Mapping[str, Any], volume=None) -> dict[str, Any]:
    """`given` (setting -> value; None: not given) checked against `mode`'s declarations:
    the one check of the Python API, `bcl render`, the viewer's messages and snapshots.
    ValueError (SettingTypeError for a wrong type) naming the setting and its range, or the
    modes a setting belongs to (another mode's setting that asks for nothing, None or its
    default there, is left out). With `volume`, every setting not given takes its
    default."""
    mode = get_mode(mode)
    own = {s.name for s in mode.settings}
    asked = {name: value for name, value in given.items()
             if name in own or not _asks_nothing(name, value)}
    out = check_declared(mode.name, mode.settings, asked, OWNERS)
    chosen = [n for n in mode.either if out.get(n) is not None]
    if len(chosen) > 1:
        raise ValueError(f"mode {mode.name!r} takes {' or '.join(mode.either)}, not both")
    if volume is None:
        return out
    skip = set(mode.either) - set(chosen or mode.either[:1])
    for s in mode.settings:
        if out.get(s.name) is None and s.name not in skip:
            default = s.default_for(volume)   # from the data: checked as if given
            out[s.name] = None if default is None else s.check(default)
    return {s.name: out.get(s.name) for s in mode.settings}

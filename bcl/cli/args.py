"""Argument types and groups that several commands share, written once."""
from __future__ import annotations

import argparse
import math
import re
import sys
import warnings
from typing import NoReturn

_NUMBER = r"(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?"
# a value that starts with '-' yet is numbers, not an option: -500, -1e3, -600,1600 (a pair),
# -600:0,300:0.8 (control points), -10x-20x5 (a triple)
PHONG = "phong"   # --shade's value for Blinn-Phong (a bare --shade)
NEGATIVE_NUMBERS = re.compile(rf"^-{_NUMBER}([,:x][-+]?{_NUMBER})*$")


class Parser(argparse.ArgumentParser):
    """argparse, but a value such as `-600,1600` or `-600:0,300:0.8` is a value: plain
    argparse takes only `-600` or `-0.5` for a negative number and anything else starting
    with '-' for an option ("expected one argument"). Subparsers inherit the class."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBERS

    def error(self, message: str) -> NoReturn:
        """A usage error as bcl's one line (exit 2), not argparse's usage block above a
        `bcl render: error:` line: the options are one `--help` away."""
        self.exit(2, f"bcl: error: {message} ({self.prog} --help lists the options)\n")


def size(text: str) -> tuple[int, int]:
    """WIDTHxHEIGHT, e.g. 512x512."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"size must be WIDTHxHEIGHT, e.g. 512x512, got {text!r}") from None
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(
            f"size must be WIDTHxHEIGHT of at least 1 pixel each, got {text!r}")
    return w, h


def degrees(text: str) -> float:
    """An angle in degrees: a finite number (inf made NaN directions and four warnings)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an angle in degrees, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"an angle in degrees must be finite, got {text!r}")
    return v


def triple(text: str) -> tuple[float, float, float]:
    """X,Y,Z (or XxYxZ): three numbers."""
    try:
        vals = tuple(float(v) for v in text.replace("x", ",").split(","))
    except ValueError:
        vals = ()
    if len(vals) != 3:
        raise argparse.ArgumentTypeError(f"expected three numbers X,Y,Z, got {text!r}")
    return vals  # type: ignore[return-value]


def shape(text: str) -> tuple[int, int, int]:
    """XxYxZ: three positive integers."""
    vals = triple(text)
    if any(v != int(v) or v < 1 for v in vals):
        raise argparse.ArgumentTypeError(
            f"shape must be three positive integers XxYxZ, got {text!r}"
        )
    return tuple(int(v) for v in vals)  # type: ignore[return-value]


def pair(text: str) -> tuple[float, float]:
    """A,B: two numbers (a window's level and width, a value range's ends)."""
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != 2:
        raise argparse.ArgumentTypeError(f"expected two numbers A,B, got {text!r}")
    return vals  # type: ignore[return-value]


def control_points(text: str) -> list[tuple[float, float]]:
    """V:A,V:A,...: (value, opacity) control points, e.g. 10:0,30:0.8."""
    try:
        points = [tuple(float(v) for v in item.split(":")) for item in text.split(",")]
    except ValueError:
        points = []
    if not points or any(len(p) != 2 for p in points):
        raise argparse.ArgumentTypeError(
            f"expected VALUE:OPACITY pairs separated by commas, e.g. 10:0,30:0.8, got {text!r}")
    return points  # type: ignore[return-value]


def setting_help(mode: str, name: str, text: str) -> str:
    """An option's help: `text`, then the range from the setting's declaration (the value
    is checked by that declaration too: `Renderer.frame` checks every setting it gets)."""
    from ..rendering.modes import get_mode

    return f"{text} ({get_mode(mode).setting(name).range})"


def modes_help(width: int = 80) -> str:
    """The rendering modes and their settings, from the declarations (bcl/rendering/
    modes.py): the settings every mode has, then per mode its summary and its own settings,
    each with the `bcl render` options that set it (else: Python only, a keyword of
    `bcl.render` and `Renderer.frame`), what it is and its range. `bcl render --help`'s
    epilog."""
    import textwrap

    from ..rendering.modes import MODES

    modes = list(MODES.values())
    common = [s for s in modes[0].settings
              if all(s.name in {t.name for t in m.settings} for m in modes)]

    def listed(settings) -> list[str]:
        return [line for s in settings for line in textwrap.wrap(
            f"{s.name} ({', '.join(s.options) or 'Python only'}): {s.summary}; {s.range}",
            width, initial_indent="    ", subsequent_indent="      ", break_on_hyphens=False)]

    lines = ["settings (bcl.render and Renderer.frame take each by name; the options named "
             "set it here):", "  every mode:", *listed(common)]
    for mode in modes:
        lines += textwrap.wrap(f"--mode {mode.name}: {mode.summary}", width,
                               initial_indent="  ", subsequent_indent="    ")
        lines += listed(s for s in mode.settings if s.name not in {c.name for c in common})
    return "\n".join(lines)


def add_mode(parser: argparse.ArgumentParser) -> None:
    """--mode and its settings: --iso, --no-refine (iso), --tf, --opacity, --tf-range (dvr,
    mip), --window (mip), --shade (dvr; iso: --shade curvature), --curvature-scale (iso),
    --preintegrated (dvr), --gradient (iso, dvr);
    `mode_settings(args, volume)` reads them. Which mode an option belongs to
    (`Setting.options`) and the ranges in the help come from the modes' setting
    declarations."""
    from ..rendering.modes import CURVATURE_SHADING, MODES

    parser.add_argument("--mode", choices=list(MODES), default=None,
                        help=f"{', '.join(MODES)} (default: {next(iter(MODES))}); each mode and "
                             f"its settings are listed below")
    parser.add_argument("--iso", type=float, default=None,
                        help=setting_help("iso", "iso", "iso-value (mode iso; default: from "
                                          "the data's histogram, printed; 0.5 on "
                                          "Marschner-Lobb)"))
    parser.add_argument("--no-refine", action="store_true",
                        help="mode iso: no bisection of hits (as in the paper)")
    parser.add_argument("--tf", default=None,
                        help="transfer function (modes dvr, mip): a preset (ct bone, ct skin, "
                             "ct soft tissue, ct lung, ct vessels in HU; gray ramp, bone ramp, "
                             "viridis band, hot linear in percentiles), a matplotlib colormap "
                             "name or a JSON file (dvr default: ct bone on a CT, else gray "
                             "ramp; docs/rendering.md)")
    parser.add_argument("--opacity", type=control_points, default=None,
                        help="opacity control points VALUE:OPACITY,... in data units for a "
                             "colormap --tf (default: gray ramp's, 0 at the middle of the "
                             "0.5..99.5th percentiles, 0.5 at the 99.5th)")
    parser.add_argument("--tf-range", type=pair, default=None,
                        help="LO,HI: the value range a colormap --tf spans (default: that of "
                             "the opacity points)")
    parser.add_argument("--window", type=pair, default=None,
                        help=setting_help("mip", "window", "LEVEL,WIDTH: the grey window of "
                                          "mode mip (default: the 0.5th to 99.5th percentile "
                                          "of the data)"))
    parser.add_argument("--shade", nargs="?", const=PHONG, default=None,
                        choices=(PHONG, CURVATURE_SHADING),
                        help="mode dvr: --shade (or --shade phong), Blinn-Phong shading with "
                             "the filter's gradient; mode iso: --shade curvature, the colour "
                             "of the surface's principal curvatures (a filter with second "
                             "derivatives: bspline-cubic, box-quintic, cc-tricubic, ...), or "
                             "phong, the default")
    parser.add_argument("--curvature-scale", type=float, default=None,
                        help=setting_help("iso", "curvature_scale", "mode iso with --shade "
                                          "curvature: the radius of curvature at and below "
                                          "which the colour is saturated (default: 4 times "
                                          "the smallest spacing)"))
    parser.add_argument("--curvature-lines", action="store_true",
                        help="mode iso with --shade curvature: ridge and valley lines, black "
                             "where the surface bends more sharply than 1.5 / "
                             "--curvature-scale")
    parser.add_argument("--preintegrated", action="store_true",
                        help="mode dvr: pre-integrated transfer function (a coarser step "
                             "matches a finer one)")
    parser.add_argument("--gradient", default=None,
                        help=setting_help("iso", "gradient", "what shades (mode iso; dvr with "
                                          "--shade): central, central differences (the "
                                          "default, the paper's), or analytic, the filter's "
                                          "exact gradient"))


def mode_settings(args: argparse.Namespace, volume) -> dict:
    """The frame settings --mode and its options ask for (Renderer.frame keywords); settings
    of another mode are an error."""
    from ..rendering.modes import CURVATURE_SHADING, get_mode
    from ..rendering.presets import (
        default_name,
        default_opacity,
        is_colormap,
        is_preset,
        preset_tf,
        unknown,
    )
    from ..rendering.shading import Shading
    from ..rendering.transfer import TransferFunction, fit_to_data

    mode = get_mode(args.mode or "iso")
    given = {"--iso": args.iso is not None, "--no-refine": args.no_refine,
             "--tf": args.tf is not None, "--opacity": args.opacity is not None,
             "--tf-range": args.tf_range is not None, "--window": args.window is not None,
             "--shade": args.shade is not None, "--preintegrated": args.preintegrated,
             "--gradient": args.gradient is not None,
             "--curvature-scale": args.curvature_scale is not None,
             "--curvature-lines": args.curvature_lines}
    allowed = {option for s in mode.settings for option in s.options}
    wrong = [name for name, on in given.items() if on and name not in allowed]
    if wrong:
        raise ValueError(f"{', '.join(wrong)} do{'es' if len(wrong) == 1 else ''} not apply "
                         f"to --mode {mode.name}")
    # checked now, by its declaration, before a program is built for the frame
    gradient = {} if args.gradient is None else {
        "gradient": mode.setting("gradient").check(args.gradient)}
    if args.shade == CURVATURE_SHADING and mode.name != "iso":
        raise ValueError(f"--shade {CURVATURE_SHADING} applies to --mode iso only")
    if mode.name == "iso":
        # checked now, by its declaration, before a program is built for the frame
        scale = {} if args.curvature_scale is None else {
            "curvature_scale": mode.setting("curvature_scale").check(args.curvature_scale)}
        shading = {"shading": CURVATURE_SHADING} if args.shade == CURVATURE_SHADING else {}
        lines = {"curvature_lines": True} if args.curvature_lines else {}
        return dict(iso=volume.statistics.iso if args.iso is None else args.iso,
                    refine=not args.no_refine, **gradient, **shading, **scale, **lines)
    settings: dict = dict(gradient)
    if args.shade:
        settings["shading"] = Shading()
    if args.preintegrated:
        settings["preintegrated"] = True
    name = args.tf or (default_name(volume.modality) if mode.name == "dvr" else None)
    if name is None:
        if args.opacity is not None or args.tf_range is not None:
            raise ValueError("--opacity and --tf-range shape a colormap --tf; name one")
        settings["window"] = args.window
        return settings
    if name.lower().endswith(".json"):
        if args.opacity is not None or args.tf_range is not None:
            raise ValueError("--opacity and --tf-range go with a colormap name, not a file")
        settings["tf"] = TransferFunction.load(name)
        why = fit_to_data(settings["tf"].value_range, volume.statistics.value_range)
        if why:
            warnings.warn(f"transfer function {name}: {why}", stacklevel=2)
        return settings
    if is_preset(name):
        if args.opacity is not None or args.tf_range is not None:
            raise ValueError(f"--opacity and --tf-range go with a colormap name, not the "
                             f"preset {name!r} (it sets both)")
        settings["tf"] = preset_tf(name, volume.statistics, volume.modality)
        return settings
    if not is_colormap(name):
        raise unknown(name)
    points = args.opacity or default_opacity(volume.statistics)
    settings["tf"] = TransferFunction.from_colormap(name, points, args.tf_range)
    return settings


def add_either(parser: argparse.ArgumentParser, on: str, off: str, dest: str,
               help: str) -> None:
    """Two exclusive flags for one yes / no / unset (None: decide later) option."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(on, dest=dest, action="store_true", default=None, help=help)
    group.add_argument(off, dest=dest, action="store_false", help=f"the opposite of {on}")


def add_progress(parser: argparse.ArgumentParser) -> None:
    """--progress / --no-progress; `show_progress(args)` reads it."""
    add_either(parser, "--progress", "--no-progress", "progress",
               "show a progress bar (default: when stderr is a terminal)")


def show_progress(args: argparse.Namespace) -> bool:
    return args.progress if args.progress is not None else sys.stderr.isatty()


def add_storage(parser: argparse.ArgumentParser) -> None:
    """--storage auto|image|buffer."""
    from ..kernels.storage import STORAGES

    parser.add_argument(
        "--storage",
        choices=["auto", *STORAGES],
        default="auto",
        help="how the volume sits on the device: auto (images on GPUs, buffers "
        "elsewhere), image or buffer (auto)",
    )


def add_precision(parser: argparse.ArgumentParser) -> None:
    """--precision float32|unorm16|half."""
    from ..kernels.precision import PRECISIONS

    parser.add_argument(
        "--precision", choices=PRECISIONS, default="float32",
        help="how samples are stored on the device: float32, unorm16 (16 bits over the "
        "volume's range) or half (docs/performance.md, 16-bit samples) (float32)")


def add_device(parser: argparse.ArgumentParser) -> None:
    """--device NAME (a 'platform / device' substring or P:D indices)."""
    parser.add_argument(
        "--device",
        help="device name substring or P:D indices "
        "(default: BCL_DEVICE, PYOPENCL_CTX, the first GPU, any)",
    )


def device(args: argparse.Namespace):
    """The device --device names, or the default device."""
    from ..device import default_device, select_device

    return select_device(args.device) if getattr(args, "device", None) else default_device()


SPLIT = re.compile(r"split:(\d+)")   # --devices split:N


def add_devices(parser: argparse.ArgumentParser) -> None:
    """--devices SPEC: several devices sharing every frame's bricks (docs/rendering.md)."""
    parser.add_argument(
        "--devices", metavar="SPEC",
        help="draw each frame's bricks on several devices at once: a comma-separated list "
        "of what --device takes (0:0,1:0), or split:N for N sub-devices of the default "
        "device by device fission (BCL_DEVICE picks it); not with --device")


def devices(args: argparse.Namespace) -> list | None:
    """The devices --devices names (each a new bcl.Device, the default left alone), or None
    without it; a ValueError or DeviceError naming the entry that is not one."""
    from ..device import default_device, device_named, split_device
    from ..errors import DeviceError

    spec = getattr(args, "devices", None)
    if spec is None:
        return None
    if getattr(args, "device", None):
        raise ValueError(f"--device {args.device} and --devices {spec}: give one (--devices "
                         f"lists every device, e.g. --devices {args.device},NAME)")
    split = SPLIT.fullmatch(spec.strip())
    names = [n.strip() for n in spec.split(",")]
    if not split and (len(names) < 2 or not all(names)):
        raise ValueError(f"--devices {spec!r}: give two or more devices, comma-separated "
                         f"names or P:D indices as --device takes (e.g. 0:0,1:0), or split:N")
    try:
        if split:
            return split_device(default_device(), int(split[1]))
        found = [device_named(n) for n in names]
    except (DeviceError, ValueError) as exc:
        raise type(exc)(f"--devices {spec}: {exc}") from None
    for k, d in enumerate(found):
        twice = [names[j] for j in range(k) if found[j].cl_device == d.cl_device]
        if twice:
            raise ValueError(f"--devices {spec}: {twice[0]} and {names[k]} are the same "
                             f"device ({d.name}); give each device once, or split:N to "
                             f"split one")
    return found


def add_level(parser: argparse.ArgumentParser, verb: str, auto: bool = False) -> None:
    """--level K: a pyramid level of the BCC file given (bcl convert --levels); with `auto`,
    also --level auto, the default (None): the level a frame's voxels need."""
    if not auto:
        parser.add_argument("--level", type=int, default=0, metavar="K",
                            help=f"{verb} level K of the file's pyramid (bcl convert --levels; "
                                 f"0: full resolution)")
        return
    parser.add_argument("--level", type=level_or_auto, default=None, metavar="K|auto",
                        help=f"{verb} level K of the file's pyramid (bcl convert --levels; 0: "
                             f"full resolution), or auto (the default for a file with a "
                             f"pyramid): the coarsest whose voxel covers at most a pixel "
                             f"where the volume comes nearest the eye (docs/rendering.md, "
                             f"Levels)")


def level_or_auto(text: str) -> int | str:
    """A --level value: a whole number, or 'auto'."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a level (a whole number such as "
                                         f"0, or auto)") from None


def add_modality(parser: argparse.ArgumentParser, where: str) -> None:
    """--modality ct|mr|other: what the scan is (ct offers the presets in Hounsfield units)."""
    from ..lattice.volume import MODALITIES

    parser.add_argument("--modality", choices=list(MODALITIES),
                        help=f"what the scan is, {where}: ct picks the presets in Hounsfield "
                             f"units (default: DICOM's Modality; else unknown)")


def level_without_file() -> ValueError:
    """The error for --level with no BCC file given."""
    return ValueError("--level reads a pyramid level of a BCC file; give one (bcl convert "
                      "--levels N makes it)")

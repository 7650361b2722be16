"""`bcl render`: a volume (or the embedded Marschner-Lobb) to an image file."""
from __future__ import annotations

import argparse
import math
import sys

from . import args as shared

FLOAT_FORMATS = (".exr", ".tif", ".tiff")   # image formats that keep float32 depth
# what a --camera file sets: these options may not be given beside it
CAMERA_SETS = ("--filter", "--mode", "--iso", "--tf", "--opacity", "--tf-range", "--window",
               "--shade", "--curvature-scale", "--curvature-lines", "--preintegrated",
               "--gradient", "--no-refine", "--size", "--step", "--azimuth", "--elevation",
               "--distance", "--fov", "--view", "--zoom")
DEFAULT_FOV = 30.0   # the framing's field of view: --fov and --zoom then zoom from it


def add_parser(sub) -> None:
    from ..rendering.views import VIEWS

    p = sub.add_parser("render", help="render an iso-surface, a direct volume rendering or a "
                                      "maximum intensity projection to an image file",
                       epilog=shared.modes_help(),
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("volume", nargs="?", help="a BCC volume file (default: Marschner-Lobb 64^3 x 2)")
    p.add_argument("--filter", default=None,
                   help="any of bcl.FILTERS for the volume's lattice (box-linear, the default "
                        "for BCC, box-nearest, bspline-linear, dc-linear, bspline-cubic, "
                        "cwb-cubic:lam=0.25, box-quintic, ...; cc-trilinear, the default for "
                        "CC; fcc-trilinear, the default for FCC, fcc-tricubic, fcc-cwb-cubic, "
                        "...), or analytic "
                        "for Marschner-Lobb")
    shared.add_level(p, "render", auto=True)
    shared.add_mode(p)
    p.add_argument("--size", type=shared.size, default=None, help="WIDTHxHEIGHT (512x512)")
    p.add_argument("--camera", metavar="FILE.json",
                   help="the camera, filter, mode, settings, step and size of a `bcl view` "
                        "snapshot's JSON: reproduces its frame (no option they set may be given)")
    p.add_argument(
        "--out", default="frame.png", help="output image (frame.png); format from the extension"
    )
    p.add_argument(
        "--depth",
        help="also write the depth map (eye to the hit, the first visible sample or the "
        "maximum; inf where nothing shows), e.g. depth.exr",
    )
    p.add_argument("--azimuth", type=shared.degrees, default=None,
                   help="degrees from +x towards +y (30)")
    p.add_argument("--elevation", type=shared.degrees, default=None,
                   help="degrees above the x-y plane (20)")
    p.add_argument(
        "--distance", type=float, default=None, help="eye to volume centre (default: fits the box)"
    )
    p.add_argument("--fov", type=float, default=None,
                   help="vertical field of view in degrees (30); the camera stays where the "
                        "30-degree framing puts it, so a smaller fov zooms in")
    p.add_argument("--view", choices=list(VIEWS), default=None,
                   help="look from the patient's side: anterior (facing the patient), "
                        "posterior, left, right, superior, inferior; from the file's recorded "
                        "LPS/RAS space (instead of --azimuth/--elevation)")
    p.add_argument("--zoom", type=float, default=None, metavar="F",
                   help="magnify the framed view F times (2: twice as large; default 1)")
    p.add_argument("--step", type=float, default=None,
                   help=shared.setting_help("iso", "step", "marching step in world units "
                                            "(half a voxel)"))
    shared.add_either(p, "--skipping", "--no-skipping", "skipping",
                      "empty-space skipping on or off (the image is the same; default: on "
                      "for dvr and iso, off for mip, docs/rendering.md)")
    shared.add_storage(p)
    shared.add_precision(p)
    shared.add_device(p)
    shared.add_devices(p)
    p.add_argument("--device-memory", default=None, metavar="SIZE",
                   help="device memory the volume may take, e.g. 512MiB: a volume beyond it "
                        "(or beyond the device) is drawn in bricks that fit "
                        "(docs/rendering.md, Bricks; default: BCL_DEVICE_MEMORY, else the "
                        "device's)")
    p.add_argument("--orbit", type=int, default=None, metavar="N",
                   help="N frames around the volume (azimuth in even steps from --azimuth, "
                        "at --elevation) into the folder --out, frame_0000.png on, each "
                        "written whole as it finishes")
    p.add_argument("--cameras", default=None, metavar="FILE.json",
                   help="instead of --orbit: the frames of these cameras, a JSON list of "
                        '{"eye": [x, y, z], "target": [x, y, z], "up": [x, y, z], "fov": '
                        "degrees}, into the folder --out")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="with --orbit or --cameras: render the frames on this "
                        "dask.distributed scheduler's workers (tcp://HOST:8786), one "
                        "renderer per worker, the volume read once per worker from the file "
                        "(default: in this process)")
    p.add_argument("--force", action="store_true",
                   help="with --orbit or --cameras: replace the frames of an --out folder "
                        "bcl wrote")
    p.add_argument(
        "--all-filters",
        action="store_true",
        help="one labelled comparison sheet of every filter (like the paper's Figure 3): an "
             "about square grid, each tile at --size; a progress line per filter on stderr",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..files.images import check_writable, labelled_sheet, square_columns, write_image
    from ..files.outputs import check_distinct
    from ..filters.registry import filters_for
    from ..lattice import datasets
    from ..lattice.statistics import Statistics
    from ..rendering.bricks import budget_of
    from ..rendering.renderer import Renderer

    budget = budget_of(args.device_memory, "--device-memory")   # bad: an error before reading
    devices = shared.devices(args)
    if devices and args.scheduler:
        raise ValueError("--devices is for this process's renderer; with --scheduler each "
                         "worker draws on its own device (BCL_DEVICE there picks it)")
    device = devices[0] if devices else shared.device(args)
    placement = dict(devices=tuple(devices)) if devices else dict(device=device)

    if args.depth and not str(args.depth).lower().endswith(FLOAT_FORMATS):
        raise ValueError(f"--depth {args.depth}: a depth map is float (distances, inf on a "
                         f"miss), which an 8-bit format would clip; give a "
                         f"{', '.join(FLOAT_FORMATS)} file")
    if args.orbit is None and args.cameras is None:
        if args.scheduler or args.force:
            raise ValueError(f"{'--scheduler' if args.scheduler else '--force'} goes with "
                             f"--orbit N or --cameras FILE.json (frames into a folder)")
        check_distinct({"--out": args.out, "--depth": args.depth})
        for path in (args.out, args.depth):
            if path:
                check_writable(path)
    else:
        _check_orbit(args)
    replay = _replay(args) if args.camera else None
    size = (replay.get("size", (512, 512)) if replay is not None
            else args.size or (512, 512))
    args.pyramid = framed = None
    if args.volume:
        from ..files.lattice_file.read import load

        framed = _pick_level(args, replay, size)   # args.level: a number from here on

        if budget is None:   # with a budget, bricks hold what the device cannot
            _check_fits_before_loading(args, device)
            volume = load(args.volume, level=args.level)
        else:                # read brick by brick as the frames need them
            from ..files.lattice_file.stream import stream

            volume = stream(args.volume, level=args.level)
        if args.pyramid is not None and args.file_statistics:
            # the file's own defaults (level 0's), so they do not change with the level
            volume.statistics = Statistics.from_json(args.file_statistics)
    elif args.level not in (None, 0, "auto"):
        raise shared.level_without_file()
    else:
        volume = datasets.marschner_lobb(64)
    if replay is None:
        args.mode = args.mode or "iso"
        camera = framed or _camera(args, volume.bounds, volume.space, size)
        kw = dict(camera=camera, size=size, step=args.step,
                  **shared.mode_settings(args, volume))
        for line in _defaults_used(args, volume, kw):
            print(line)
    else:
        args.filter, args.mode = replay.get("filter"), replay["mode"]
        kw = dict(camera=replay["camera"], size=size, step=replay.get("step"),
                  **replay["settings"])

    def renderer(name: str | None) -> Renderer:
        return Renderer(volume, name, mode=args.mode, storage=args.storage,
                        skipping=args.skipping, precision=args.precision, device_memory=budget,
                        **placement)

    if args.orbit is not None or args.cameras is not None:
        return _orbit(args, volume, kw, budget, placement if devices else {})
    if args.all_filters:
        names = ["analytic"] if getattr(volume.signal, "fm", None) is not None else []
        names += filters_for(volume.lattice)
        frames = []
        for k, name in enumerate(names, 1):
            # each filter is its own program: its first frame builds it (seconds each)
            print(f"bcl render: {name} ({k}/{len(names)}): building and rendering",
                  file=sys.stderr, flush=True)
            frames.append((name, renderer(name).frame(**kw)))
        write_image(labelled_sheet(frames, columns=square_columns(len(frames))), args.out)
        print(f"wrote {args.out} ({', '.join(names)})")
        return 0
    drawing = renderer(args.filter)
    img, depth = drawing.frame(return_depth=True, **kw)
    if devices:
        print(f"drew {drawing.bricks.count} bricks on {len(devices)} devices "
              f"({' + '.join(map(str, drawing.bricks.drawn))}: {devices[0].name})")
    if replay is not None and "volume" in replay:
        print(f"rendered from {args.camera} (a view of {replay['volume']})")
    write_image(img, args.out)
    print(f"wrote {args.out}")
    if args.depth:
        write_image(depth, args.depth)
        print(f"wrote {args.depth}")
    return 0


def _check_orbit(args: argparse.Namespace) -> None:
    """What --orbit and --cameras refuse before anything is read: a cameras file that is
    not one (kept in args.camera_list), the options of one frame, a folder
    --out that is not free (rendering.many.check_frames_folder), a scheduler that does not
    answer (then kept in args.client)."""
    from ..rendering.many import check_frames_folder, connect, read_cameras

    if args.orbit is not None and args.cameras is not None:
        raise ValueError("give --orbit N or --cameras FILE.json, not both")
    if args.orbit is not None and args.orbit < 1:
        raise ValueError(f"--orbit {args.orbit}: give a number of frames >= 1")
    args.camera_list = read_cameras(args.cameras) if args.cameras else None
    clashing = [flag for flag, given in (("--depth", args.depth), ("--camera", args.camera),
                                         ("--view", args.view),
                                         ("--all-filters", args.all_filters)) if given]
    if clashing:
        raise ValueError(f"--orbit and --cameras place the cameras and write frames only; drop "
                         f"{', '.join(clashing)}")
    if args.out == "frame.png":
        args.out = "frames"
    check_frames_folder(args.out, args.force)
    args.client = connect(args.scheduler) if args.scheduler else None


def _orbit(args: argparse.Namespace, volume, kw: dict, budget, placement: dict) -> int:
    """`--orbit N` or `--cameras FILE.json`: the frames into the folder --out, as they
    finish, with a progress bar on stderr (`placement`: --devices, in this process)."""
    from tqdm import tqdm

    from ..rendering.many import orbit_cameras, render_many

    size = kw.pop("size")
    kw.pop("camera")
    auto = args.pyramid is not None   # each frame's level its own: the renderers read the file
    bounds = args.pyramid.bounds if auto else volume.bounds
    cameras = args.camera_list or [
        c.lens(args.fov, 1.0 if args.zoom is None else args.zoom)
        for c in orbit_cameras(bounds, args.orbit,
                               20.0 if args.elevation is None else args.elevation,
                               DEFAULT_FOV, size[0] / size[1],
                               30.0 if args.azimuth is None else args.azimuth)]
    options = dict(storage=args.storage, skipping=args.skipping, precision=args.precision,
                   device_memory=budget, **placement)
    settings = {k: v for k, v in kw.items() if v is not None}
    # on a cluster the workers read the file themselves: its path travels, not its samples
    source = args.volume if (args.client is not None or auto) and args.volume else volume
    bar = tqdm(total=len(cameras), desc="bcl render", unit="frame", file=sys.stderr,
               disable=None)
    try:
        render_many(source, cameras, client=args.client, out=args.out, force=args.force,
                    size=size, filter=args.filter, mode=args.mode,
                    level="auto" if auto else args.level or 0,
                    renderer_options=options, progress=lambda done, total: bar.update(1),
                    **settings)
    finally:
        bar.close()
        if args.client is not None:
            args.client.close()
    if auto:
        levels = [args.pyramid.level_for(c, size) for c in cameras]
        print("levels (auto, per frame): " + ", ".join(
            f"{k} for {levels.count(k)}" for k in sorted(set(levels))))
    print(f"wrote {len(cameras)} frames to {args.out}")
    return 0


def _check_fits_before_loading(args: argparse.Namespace, device) -> None:
    """Refuse, from the file's metadata alone, a volume the device cannot hold in the storage
    the render would use, before seconds and gigabytes of reading it; the error suggests a
    coarser pyramid level (or making one) and 16-bit samples."""
    from ..errors import DeviceError
    from ..files.lattice_file.metadata import check_level, open_file
    from ..filters.registry import default_filter, get_filter
    from ..kernels.storage import check_fits, resolve_storage
    from ..lattice.levels import level_shape

    f = open_file(args.volume)
    level = check_level(f, args.level)
    name = args.filter or default_filter(f.lattice)
    if args.camera or args.all_filters or name == "analytic":
        return   # the filter comes later (or reads no samples): the renderer checks then
    storage = resolve_storage(args.storage, device)
    shape = level_shape(f.shape, level)
    what = (f"{args.volume} (level {level}, {' x '.join(map(str, shape[::-1]))} x "
            f"{len(f.arrays)}, {args.precision}) in {storage} storage")
    try:
        check_fits(device, shape, len(f.arrays), get_filter(name), storage, args.precision,
                   what)
    except DeviceError as exc:
        coarser = (f"render a coarser level of its pyramid (--level {level + 1}"
                   f"{f'..{len(f.levels) - 1}' if len(f.levels) > level + 2 else ''})"
                   if level + 1 < len(f.levels) else
                   "make a pyramid (bcl convert SCAN OUT.bcc.zarr --levels 3) and render "
                   "--level 1")
        half = "" if args.precision != "float32" else "; --precision unorm16 halves it"
        raise DeviceError(f"{exc}; or {coarser}{half}; or draw it in bricks "
                          f"(--device-memory SIZE)") from None


def _defaults_used(args: argparse.Namespace, volume, kw: dict) -> list[str]:
    """What the data chose where a setting was left out (docs/rendering.md, "Defaults")."""
    from ..rendering.presets import default_name

    stats = volume.statistics
    how = {"otsu": "Otsu's threshold of the data", "signal": "the test signal's own"}
    if args.mode == "iso" and args.iso is None:
        return [f"iso {kw['iso']:.6g} ({how.get(stats.iso_method, stats.iso_method)}; "
                f"--iso sets it)"]
    if args.mode == "dvr" and args.tf is None:
        return [f"transfer function preset {default_name(volume.modality)!r} (--tf sets it)"]
    if args.mode == "mip" and args.tf is None and args.window is None:
        level, width = stats.window
        return [f"window {level:.6g},{width:.6g} (level,width: the data's 0.5th to 99.5th "
                f"percentile, {stats.low:.6g}..{stats.high:.6g}; --window sets it)"]
    return []


def _pick_level(args: argparse.Namespace, replay: dict | None, size) -> object:
    """Set args.level to the level of the file to read: --level K, level 0 of a file without
    a pyramid, else (--level auto, the default) the level the frame's camera needs
    (bcl/rendering/levels.py), printed; then that camera (framing level 0's box, so it does
    not move with the level) is returned and args.pyramid holds the file's Pyramid."""
    from ..files.lattice_file.metadata import open_file
    from ..rendering.levels import Pyramid

    if args.level not in (None, "auto"):
        return None
    f = open_file(args.volume)
    if len(f.levels) == 1:
        args.level = 0
        return None
    args.pyramid = pyramid = Pyramid.of_file(f)
    args.file_statistics = f.attrs.get("statistics")
    camera = (replay["camera"] if replay is not None
              else _camera(args, pyramid.bounds, f.attrs.get("space"), size))
    args.level = level = pyramid.level_for(camera, size)
    if args.orbit is not None or args.cameras is not None:
        return None   # each frame picks its own: _orbit says which
    pixels = pyramid.pixels(camera, size)
    where = ("the eye is inside the volume" if math.isinf(pixels) else
             f"a voxel covers {pixels * 2 ** level:.3g} pixels where the volume comes "
             f"nearest the eye")
    print(f"level {level} (of 0 to {pyramid.levels - 1}; auto: {where}; --level sets it)")
    return camera


def _camera(args: argparse.Namespace, bounds, space, size) -> object:
    """The camera of the options: `bounds` framed from the --view or --azimuth/--elevation
    direction (in the file's `space`), then --fov and --zoom."""
    from ..rendering.camera import Camera

    towards, up = _direction(args, space)
    return Camera.fit(bounds, towards, up, DEFAULT_FOV, aspect=size[0] / size[1],
                      distance=args.distance).lens(
        args.fov, 1.0 if args.zoom is None else args.zoom)


def _direction(args: argparse.Namespace, space) -> tuple:
    """(towards, up) of the camera: the named --view (in the volume's `space`), or the
    orbit's --azimuth, --elevation."""
    from ..rendering.camera import orbit_direction
    from ..rendering.views import view_direction

    if args.view is None:
        az = 30.0 if args.azimuth is None else args.azimuth
        el = 20.0 if args.elevation is None else args.elevation
        return orbit_direction(az, el), (0.0, 0.0, 1.0)
    if args.azimuth is not None or args.elevation is not None:
        raise ValueError(f"--view {args.view} sets the direction; drop --azimuth and "
                         f"--elevation")
    return view_direction(args.view, space, args.volume or "the built-in "
                          "Marschner-Lobb volume")


def _replay(args: argparse.Namespace) -> dict:
    """The checked camera file, after refusing options that would contradict it."""
    from ..viewer.snapshot import read_camera

    given = [flag for flag in CAMERA_SETS
             if getattr(args, flag[2:].replace("-", "_")) not in (None, False)]
    if given:
        raise ValueError(f"--camera {args.camera} gives the camera and the frame's settings; "
                         f"drop {', '.join(given)}")
    return read_camera(args.camera)

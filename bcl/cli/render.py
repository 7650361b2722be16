"""`bcl render`: a volume (or the embedded Marschner-Lobb) to an image file."""
from __future__ import annotations

import argparse

from . import args as shared

FLOAT_FORMATS = (".exr", ".tif", ".tiff")   # image formats that keep float32 depth
# what a --camera file sets: these options may not be given beside it
CAMERA_SETS = ("--filter", "--mode", "--iso", "--tf", "--opacity", "--tf-range", "--window",
               "--shade", "--preintegrated", "--no-refine", "--size", "--step", "--azimuth",
               "--elevation", "--distance", "--fov")


def add_parser(sub) -> None:
    p = sub.add_parser("render", help="render an iso-surface, a direct volume rendering or a "
                                      "maximum intensity projection to an image file")
    p.add_argument("volume", nargs="?", help="a BCC volume file (default: Marschner-Lobb 64^3 x 2)")
    p.add_argument("--filter", default=None,
                   help="any of bcl.FILTERS for the volume's lattice (box-linear, the default "
                        "for BCC, box-nearest, bspline-linear, dc-linear, bspline-cubic, "
                        "cwb-cubic:lam=0.25, box-quintic, ...; cc-trilinear, the default for "
                        "CC), or analytic for Marschner-Lobb")
    shared.add_level(p, "render")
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
    p.add_argument("--azimuth", type=float, default=None, help="degrees from +x towards +y (30)")
    p.add_argument("--elevation", type=float, default=None, help="degrees above the x-y plane (20)")
    p.add_argument(
        "--distance", type=float, default=None, help="eye to volume centre (default: fits the box)"
    )
    p.add_argument("--fov", type=float, default=None, help="vertical field of view in degrees (30)")
    p.add_argument(
        "--step", type=float, default=None, help="marching step in world units (half a voxel)"
    )
    p.add_argument(
        "--no-refine", action="store_true", help="mode iso: no bisection of hits (as in the paper)"
    )
    shared.add_either(p, "--skipping", "--no-skipping", "skipping",
                      "empty-space skipping on or off (the image is the same; default: on "
                      "where a work-item casts one ray, and for dvr, docs/rendering.md)")
    shared.add_storage(p)
    shared.add_precision(p)
    shared.add_device(p)
    p.add_argument(
        "--all-filters",
        action="store_true",
        help="one labelled comparison sheet of every filter (like the paper's Figure 3)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..files.images import check_writable, labelled_sheet, write_image
    from ..filters.registry import filters_for
    from ..lattice import datasets
    from ..rendering.camera import Camera
    from ..rendering.renderer import Renderer

    if args.depth and not str(args.depth).lower().endswith(FLOAT_FORMATS):
        raise ValueError(f"--depth {args.depth}: a depth map is float (distances, inf on a "
                         f"miss), which an 8-bit format would clip; give a "
                         f"{', '.join(FLOAT_FORMATS)} file")
    for path in (args.out, args.depth):
        if path:
            check_writable(path)
    replay = _replay(args) if args.camera else None
    if args.volume:
        from ..files.bccfile import load

        volume = load(args.volume, level=args.level)
    elif args.level:
        raise shared.level_without_file()
    else:
        volume = datasets.marschner_lobb(64)
    device = shared.device(args)
    if replay is None:
        args.mode = args.mode or "iso"
        az = 30.0 if args.azimuth is None else args.azimuth
        el = 20.0 if args.elevation is None else args.elevation
        fov = 30.0 if args.fov is None else args.fov
        frame = Camera.framing(volume.bounds, az, el, fov=fov)
        camera = frame if args.distance is None else Camera.orbit(frame.target, az, el,
                                                                   args.distance, fov)
        kw = dict(camera=camera, size=args.size or (512, 512), step=args.step,
                  refine=not args.no_refine, **shared.mode_settings(args, volume))
    else:
        args.filter, args.mode = replay.get("filter"), replay["mode"]
        kw = dict(camera=replay["camera"], size=replay.get("size", (512, 512)),
                  step=replay.get("step"), **replay["settings"])

    def renderer(name: str | None) -> Renderer:
        return Renderer(volume, name, mode=args.mode, device=device, storage=args.storage,
                        skipping=args.skipping, precision=args.precision)

    if args.all_filters:
        names = ["analytic"] if getattr(volume.signal, "fm", None) is not None else []
        names += filters_for(volume.lattice)
        frames = [(n, renderer(n).frame(**kw)) for n in names]
        write_image(args.out, labelled_sheet(frames))
        print(f"wrote {args.out} ({', '.join(names)})")
        return 0
    img, depth = renderer(args.filter).frame(return_depth=True, **kw)
    if replay is not None and "volume" in replay:
        print(f"rendered from {args.camera} (a view of {replay['volume']})")
    write_image(args.out, img)
    print(f"wrote {args.out}")
    if args.depth:
        write_image(args.depth, depth)
        print(f"wrote {args.depth}")
    return 0


def _replay(args: argparse.Namespace) -> dict:
    """The checked camera file, after refusing options that would contradict it."""
    from ..viewer.snapshot import read_camera

    given = [flag for flag in CAMERA_SETS
             if getattr(args, flag[2:].replace("-", "_")) not in (None, False)]
    if given:
        raise ValueError(f"--camera {args.camera} gives the camera and the frame's settings; "
                         f"drop {', '.join(given)}")
    return read_camera(args.camera)

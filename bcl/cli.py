"""The `bcl` command: `info` (devices and limits), `report` (the main job), `demo`, `render`,
`convert`."""
from __future__ import annotations

import argparse
import sys

from .errors import DeviceError


def info() -> int:
    """Print every OpenCL platform and device with the limits bcl checks."""
    import pyopencl as cl

    from .device import Device, list_devices

    devices = list_devices()
    if not devices:
        print("no OpenCL devices found")
        return 1
    for d in devices:
        lim = Device(d).limits
        print(f"{d.platform.name.strip()} ({d.platform.version.strip()})")
        print(f"  {d.name.strip()}  [{cl.device_type.to_string(d.type)}]  {d.version.strip()}")
        print(f"    image support       {lim.image_support}")
        print(f"    image3d max (x,y,z) {' x '.join(map(str, lim.image3d_max))}")
        print(f"    max alloc           {lim.max_mem_alloc / 2**20:.0f} MiB")
        print(f"    global memory       {lim.global_mem / 2**20:.0f} MiB")
        print(f"    compute units       {d.max_compute_units}")
    return 0


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must be WIDTHxHEIGHT, e.g. 512x512, got {text!r}")
    return w, h


def render(args: argparse.Namespace) -> int:
    """Render a volume (or the embedded Marschner-Lobb default) to an image file."""
    from . import datasets
    from .camera import Camera
    from .filters import FILTERS
    from .imageio import check_writable, labelled_sheet, write_image
    from .render import render as render_volume

    for path in (args.out, args.depth):
        if path:
            check_writable(path)

    if args.volume:
        from .io import load
        volume = load(args.volume)
    else:
        volume = datasets.marschner_lobb(64)
    frame = Camera.framing(volume.bounds, args.azimuth, args.elevation, fov=args.fov)
    camera = frame if args.distance is None else Camera.orbit(
        frame.target, args.azimuth, args.elevation, args.distance, args.fov)
    kw = dict(iso=args.iso, camera=camera, size=args.size, step=args.step,
              refine=not args.no_refine, storage=args.storage)
    if args.all_filters:
        names = ["analytic"] if getattr(volume.signal, "fm", None) is not None else []
        names += [n for n, f in FILTERS.items() if f.lattice == volume.lattice]
        frames = [(n, render_volume(volume, n, **kw)) for n in names]
        write_image(args.out, labelled_sheet(frames))
        print(f"wrote {args.out} ({', '.join(names)})")
        return 0
    img, depth = render_volume(volume, args.filter, return_depth=True, **kw)
    write_image(args.out, img)
    print(f"wrote {args.out}")
    if args.depth:
        write_image(args.depth, depth)
        print(f"wrote {args.depth}")
    return 0


def _triple(text: str) -> tuple[float, float, float]:
    try:
        vals = tuple(float(v) for v in text.replace("x", ",").split(","))
    except ValueError:
        vals = ()
    if len(vals) != 3:
        raise argparse.ArgumentTypeError(f"expected three numbers X,Y,Z, got {text!r}")
    return vals  # type: ignore[return-value]


def _shape(text: str) -> tuple[int, int, int]:
    vals = _triple(text)
    if any(v != int(v) or v < 1 for v in vals):
        raise argparse.ArgumentTypeError(f"shape must be three positive integers XxYxZ, got {text!r}")
    return tuple(int(v) for v in vals)  # type: ignore[return-value]


def convert(args: argparse.Namespace) -> int:
    """Convert a CC scan to a BCC file."""
    from .convert import convert as run

    client = None
    if args.scheduler:
        from distributed import Client
        client = Client(args.scheduler)
    progress = args.progress if args.progress is not None else sys.stderr.isatty()
    out = run(args.input, args.output, method=args.method, boundary=args.boundary,
              shape=args.shape, dtype=args.dtype, endian=args.endian, offset=args.offset,
              spacing=args.spacing, origin=args.origin, isotropic=args.isotropic,
              out_of_core=args.out_of_core, chunk=args.chunk, client=client, force=args.force,
              progress=progress)
    print(f"wrote {out}")
    return 0


def report(args: argparse.Namespace) -> int:
    """Measure Tables 1 and 2 and the accuracy table on one device (or each) and write DIR."""
    from pathlib import Path

    from .device import Device, default_device, list_devices, select_device
    from .report import QUICK, Settings, load_datasets, measure, parse_filters
    from .report_files import check_output_dir, write_report

    filters = parse_filters(args.filters)
    quick = QUICK if args.quick else {}
    settings = Settings(size=args.size or quick.get("size", (512, 512)),
                        frames=quick.get("frames", 5) if args.frames is None else args.frames,
                        points=args.points, storages=tuple(args.storage.split(",")), quick=args.quick)
    sets = load_datasets(args.datasets)
    out = check_output_dir(args.out)
    if args.all_devices:
        targets = [(Device(d), out / _slug(f"{d.platform.name} {d.name}")) for d in list_devices()]
    else:
        targets = [(select_device(args.device) if args.device else default_device(), out)]
    progress = args.progress if args.progress is not None else sys.stderr.isatty()
    for device, folder in targets:
        result = measure(device, sets, filters, settings, progress)
        check_output_dir(folder)
        write_report(result, folder)
        print(f"{device.name}: wrote {Path(folder) / 'report.md'}"
              + ("" if result.data["complete"] else " (interrupted: what was finished)"))
        if result.data["interrupted"]:
            return 130
    return 0


def _slug(text: str) -> str:
    return "-".join("".join(c if c.isalnum() else " " for c in text.lower()).split())[:80]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bcl", description="BCC-lattice volume reconstruction in OpenCL")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("info", help="list OpenCL platforms, devices and their limits")
    demo = sub.add_parser("demo", help="Marschner-Lobb at 64^3 x 2: each filter's error and speed")
    demo.add_argument("--n", type=int, default=64, help="samples per axis of each sub-lattice (64)")
    demo.add_argument("--points", type=int, default=1_000_000, help="random points (1,000,000)")
    demo.add_argument("--storage", choices=["auto", "image", "buffer"], default="auto")
    rep = sub.add_parser(
        "report", help="the paper's Tables 1 and 2 and an accuracy table, measured on this device",
        description="Measure texture lookups and arithmetic per evaluation (Table 1), frames per "
                    "second at the paper's settings (Table 2), errors against the analytic signal "
                    "(values, gradients, images) and the CC comparison; write report.md, "
                    "report.json, CSV files, plots and frames to DIR.")
    rep.add_argument("--datasets", default="ml,stent",
                     help="comma-separated: ml (Marschner-Lobb 64^3 x 2), stent (the CT in data/), "
                          "or PATH[:ISO] of a BCC file (ml,stent)")
    rep.add_argument("--filters", default="all", help="all, or comma-separated filter names (all)")
    rep.add_argument("--size", type=_size, default=None, help="WIDTHxHEIGHT (512x512; 128x128 with --quick)")
    rep.add_argument("--frames", type=int, default=None, help="timed frames per cell (5; 2 with --quick)")
    rep.add_argument("--points", type=int, default=1_000_000, help="random points for the accuracy (1,000,000)")
    rep.add_argument("--storage", default="auto",
                     help="auto, image, buffer or a comma-separated list, e.g. image,buffer (auto)")
    rep.add_argument("--device", help="device name substring or P:D indices (default: the default device)")
    rep.add_argument("--all-devices", action="store_true", help="report on every device, one sub-folder each")
    rep.add_argument("--out", default="bcl-report", help="output folder (bcl-report)")
    rep.add_argument("--quick", action="store_true", help="small image, few frames: under a minute on a CPU")
    rbar = rep.add_mutually_exclusive_group()
    rbar.add_argument("--progress", dest="progress", action="store_true", default=None,
                      help="show a progress bar (default: when stderr is a terminal)")
    rbar.add_argument("--no-progress", dest="progress", action="store_false")
    rend = sub.add_parser("render", help="render an iso-surface to an image file (PNG, EXR, ...)")
    rend.add_argument("volume", nargs="?", help="a BCC volume file (default: Marschner-Lobb 64^3 x 2)")
    rend.add_argument("--filter", default=None,
                      help="box-nearest, box-linear (default for BCC), bspline-linear, dc-linear, "
                           "cc-trilinear (default for CC), analytic")
    rend.add_argument("--iso", type=float, default=0.5, help="iso-value (0.5)")
    rend.add_argument("--size", type=_size, default=(512, 512), help="WIDTHxHEIGHT (512x512)")
    rend.add_argument("--out", default="frame.png", help="output image (frame.png); format from the extension")
    rend.add_argument("--depth", help="also write the depth map (eye-to-hit distance, inf on a miss), e.g. depth.exr")
    rend.add_argument("--azimuth", type=float, default=30.0, help="degrees from +x towards +y (30)")
    rend.add_argument("--elevation", type=float, default=20.0, help="degrees above the x-y plane (20)")
    rend.add_argument("--distance", type=float, default=None, help="eye to volume centre (default: fits the box)")
    rend.add_argument("--fov", type=float, default=30.0, help="vertical field of view in degrees (30)")
    rend.add_argument("--step", type=float, default=None, help="marching step in world units (half a voxel)")
    rend.add_argument("--no-refine", action="store_true", help="no bisection of hits (as in the paper)")
    rend.add_argument("--storage", choices=["auto", "image", "buffer"], default="auto")
    rend.add_argument("--all-filters", action="store_true",
                      help="one labelled comparison sheet of every filter (like the paper's Figure 3)")
    conv = sub.add_parser(
        "convert", help="convert a CC scan (raw, .dat, NRRD, NIfTI, DICOM, TIFF, .npy) to a BCC file",
        description="Bring a CC scan onto the BCC lattice by frequency-domain upsampling (a = the "
                    "scan, b = its band-limited interpolation at the cell centres) or resampling "
                    "(about 29% fewer samples), and write a BCC file (a zarr folder). The input is "
                    "never modified; OUTPUT is written under a temporary name and renamed at the end.")
    conv.add_argument("input", help="scan file or folder (DICOM series, TIFF slices)")
    conv.add_argument("output", help="BCC file to write, e.g. scan.bcc.zarr")
    conv.add_argument("--method", choices=["upsample", "resample"], default="upsample",
                      help="upsample: keep every CC sample (default); resample: sqrt(2) spacing, ~29%% fewer samples")
    conv.add_argument("--boundary", choices=["mirror", "periodic"], default="mirror",
                      help="mirror: symmetric extension, no ringing at borders (default); periodic: plain DFT")
    conv.add_argument("--shape", type=_shape, help="raw only: XxYxZ samples, x fastest")
    conv.add_argument("--dtype", help="raw only: uint8, int8, uint16, int16, uint32, int32, float32, float64")
    conv.add_argument("--endian", choices=["little", "big"], default="little", help="raw only (little)")
    conv.add_argument("--offset", type=int, default=0, help="raw only: header bytes to skip (0)")
    conv.add_argument("--spacing", type=_triple, help="X,Y,Z sample spacing, overriding the file's")
    conv.add_argument("--origin", type=_triple, help="X,Y,Z of the first sample, overriding the file's")
    conv.add_argument("--isotropic", action="store_true",
                      help="Fourier-resample to the smallest spacing on every axis first")
    mode = conv.add_mutually_exclusive_group()
    mode.add_argument("--out-of-core", dest="out_of_core", action="store_true", default=None,
                      help="chunk by chunk with dask (default: when the input does not fit comfortably)")
    mode.add_argument("--in-memory", dest="out_of_core", action="store_false")
    conv.add_argument("--chunk", type=int, default=64, help="dask chunk edge in samples (64)")
    conv.add_argument("--scheduler", help="address of a dask.distributed scheduler to run on")
    conv.add_argument("--force", action="store_true", help="replace an existing OUTPUT")
    bar = conv.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true", default=None,
                     help="show a progress bar (default: when stderr is a terminal)")
    bar.add_argument("--no-progress", dest="progress", action="store_false")
    args = parser.parse_args(argv)
    try:
        if args.command == "convert":
            return convert(args)
        if args.command == "info":
            return info()
        if args.command == "render":
            return render(args)
        if args.command == "report":
            return report(args)
        from . import demo as demo_mod
        return demo_mod.main(args.n, args.points, args.storage)
    except (DeviceError, ValueError, TypeError, OSError) as exc:
        print(f"bcl: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("bcl: interrupted; no output was left behind", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

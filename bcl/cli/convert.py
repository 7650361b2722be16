"""`bcl convert`: a CC scan to a BCC file."""
from __future__ import annotations

import argparse

from ..conversion.interpolation import INTERPOLATIONS
from . import args as shared


def add_parser(sub) -> None:
    p = sub.add_parser(
        "convert",
        help="convert a CC scan (raw, .dat, NRRD, NIfTI, DICOM, TIFF, .npy, OME-Zarr) to a "
             "BCC file",
        description="Bring a CC scan onto the BCC lattice by frequency-domain upsampling (a = the "
        "scan, b = its band-limited interpolation at the cell centres) or resampling "
        "(about 29% fewer samples), and write a BCC file (a zarr folder). The input is "
        "never modified; OUTPUT is written under a temporary name and renamed at the end.",
    )
    p.add_argument("input", help="scan file or folder (DICOM series, TIFF slices, an "
                                 "OME-Zarr image group)")
    p.add_argument("output", help="BCC file to write, e.g. scan.bcc.zarr")
    p.add_argument(
        "--method",
        choices=["upsample", "resample"],
        default="upsample",
        help="upsample: keep every CC sample (default); "
             "resample: sqrt(2) spacing, ~29%% fewer samples",
    )
    p.add_argument("--lattice", choices=["bcc", "fcc"], default="bcc",
                   help="bcc (default); fcc: an FCC file of four cosets, the scan and its "
                        "band-limited interpolation at the three face-centre offsets "
                        "(upsample, in memory, no --levels)")
    p.add_argument(
        "--boundary",
        choices=["mirror", "periodic"],
        default="mirror",
        help="mirror: symmetric extension, no ringing at borders (default); periodic: plain DFT",
    )
    p.add_argument("--interpolation", choices=list(INTERPOLATIONS), default="auto",
                   help="how b is interpolated between the samples: auto (default): "
                        "band-limited (fourier), but clamped cubic along an axis more than "
                        "twice as coarse as the finest (thick slices), where fourier rings "
                        "beyond the scan's range; fourier, cubic or linear on every axis")
    p.add_argument("--series", metavar="UID",
                   help="DICOM only: the SeriesInstanceUID to read from a folder holding "
                        "several series (the error listing them names each)")
    p.add_argument("--shape", type=shared.shape, help="raw only: XxYxZ samples, x fastest")
    p.add_argument(
        "--dtype", help="raw only: uint8, int8, uint16, int16, uint32, int32, float32, float64"
    )
    p.add_argument(
        "--endian", choices=["little", "big"], default="little", help="raw only (little)"
    )
    p.add_argument("--offset", type=int, default=0, help="raw only: header bytes to skip (0)")
    p.add_argument(
        "--spacing", type=shared.triple, help="X,Y,Z sample spacing, overriding the file's"
    )
    p.add_argument(
        "--origin", type=shared.triple, help="X,Y,Z of the first sample, overriding the file's"
    )
    p.add_argument(
        "--isotropic",
        action="store_true",
        help="Fourier-resample to the smallest spacing on every axis first",
    )
    p.add_argument("--max-size", type=float, default=1.0, metavar="GIB",
                   help="refuse an --isotropic result above GIB GiB of BCC samples (1)")
    shared.add_either(p, "--out-of-core", "--in-memory", "out_of_core",
                      "chunk by chunk with dask (default: when the input does not fit "
                      "comfortably)")
    p.add_argument("--chunk", type=int, default=64, help="dask chunk edge in samples (64)")
    p.add_argument("--scheduler", help="address of a dask.distributed scheduler to run on")
    p.add_argument(
        "--force",
        action="store_true",
        help="replace an existing OUTPUT, if it is a BCC file (never anything else)",
    )
    p.add_argument("--prefilter", metavar="FILTER",
                   help="store the coefficients for which FILTER (e.g. cwb-cubic:lam=0.25) "
                        "reproduces the samples, marked as such in the file (in memory)")
    p.add_argument("--prefilter-method", choices=["interpolating", "quasi"],
                   default="interpolating",
                   help="interpolating: exact (default); quasi: the quasi-interpolant, for "
                        "the BCC B-splines, which have no exact prefilter")
    p.add_argument("--levels", type=int, default=1, metavar="N",
                   help="also write a BCC-aware pyramid: N levels in all, each a BCC lattice "
                        "at twice the spacing of the one before (in memory; 1: none)")
    shared.add_modality(p, "recorded in the file")
    shared.add_progress(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..conversion.pipeline import convert

    client = None
    if args.scheduler:
        from distributed import Client

        client = Client(args.scheduler)
    out = convert(
        args.input,
        args.output,
        method=args.method,
        boundary=args.boundary,
        shape=args.shape,
        dtype=args.dtype,
        endian=args.endian,
        offset=args.offset,
        spacing=args.spacing,
        origin=args.origin,
        isotropic=args.isotropic,
        max_size=args.max_size,
        out_of_core=args.out_of_core,
        chunk=args.chunk,
        client=client,
        force=args.force,
        progress=shared.show_progress(args),
        prefilter=args.prefilter,
        prefilter_method=args.prefilter_method,
        series=args.series,
        levels=args.levels,
        modality=args.modality,
        interpolation=args.interpolation,
        lattice=args.lattice,
        say=lambda line: print(f"bcl convert: {line}", flush=True),
    )
    print(f"wrote {out}")
    return 0

"""`bcl info`: every OpenCL platform and device with the limits bcl checks; or, given a BCC
file, what it holds (lattice, shape, placement, content, pyramid levels, provenance), and
with --check whether every chunk of every level decodes and matches its recorded CRC-32."""
from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    p = sub.add_parser("info", help="list OpenCL devices and their limits, or describe (and "
                                    "--check) a BCC file",
                       description="Without FILE: every OpenCL platform and device with the "
                                   "limits bcl checks. With FILE: what the BCC file holds.")
    p.add_argument("file", nargs="?", help="a BCC volume file to describe")
    p.add_argument("--check", action="store_true",
                   help="with FILE: read every chunk of every level and compare the recorded "
                        "CRC-32s (exit 2 naming the first damaged array)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.file:
        return describe_file(args.file, args.check)
    if args.check:
        raise ValueError("--check verifies a BCC file; give one (bcl info FILE --check)")
    return list_devices()


def describe_file(path: str, check: bool) -> int:
    """Print the file's metadata, checked as bcl.load checks it; with `check`, every level's
    every chunk and checksum too (lattice_file.read.read_slabs)."""
    from ..files.lattice_file.layout import level_key
    from ..files.lattice_file.metadata import open_file
    from ..files.lattice_file.read import read_slabs
    from ..lattice.levels import level_spacing

    f = open_file(path)
    a = f.attrs
    print(f"{f.path}: bcl volume file, version {f.version}, {f.lattice.upper()} lattice")
    print(f"  shape (x, y, z)     {' x '.join(map(str, f.shape[::-1]))} per sub-lattice "
          f"({', '.join(f.arrays)})")
    unit = f" {a['unit']}" if a.get("unit") else ""
    print(f"  spacing (x, y, z)   {', '.join(f'{h:g}' for h in a['spacing'])}{unit}")
    print(f"  origin (x, y, z)    {', '.join(f'{o:g}' for o in a['origin'])}{unit}")
    content = (f"coefficients for {a['coefficients_for']}" if a.get("coefficients_for")
               else "samples")
    print(f"  content             {content}")
    if a.get("space"):
        print(f"  scanner space       {a['space']}")
    print(f"  modality            {a.get('modality') or 'unknown (bcl convert --modality)'}")
    stats, said = stored_statistics(f)
    lo, hi = stats.value_range
    hu = " HU" if a.get("modality") == "ct" else ""   # a CT's values are Hounsfield units
    first = next(iter(f.arrays))   # the statistics are its first coset's (a, or c0)
    print(f"  values of {first:<9} {lo:.6g} .. {hi:.6g}{hu}; 0.5th / 99.5th percentile "
          f"{stats.low:.6g} / {stats.high:.6g}{hu}{said}")
    print(f"  default iso         {stats.iso:.6g}{hu} ({stats.iso_method})")
    for k, level in enumerate(f.levels if len(f.levels) > 1 else ()):   # a pyramid
        shape = next(iter(level.values())).shape
        spacing = ", ".join(f"{h:g}" for h in level_spacing(a["spacing"], k))
        print(f"  level {k}             {' x '.join(map(str, shape[::-1]))}, spacing {spacing}")
    source = a.get("source") or {}
    if source:
        print(f"  source              {', '.join(f'{k}={v}' for k, v in source.items())}")
    sums = a.get("checksums") or {}
    if check:
        arrays = 0
        for k, level in enumerate(f.levels):
            for name in level:
                for _ in read_slabs(f, name, k):   # raises on a bad chunk or checksum
                    pass
                arrays += 1
        checked = sum(1 for k, level in enumerate(f.levels) for name in level
                      if level_key(name, k) in sums)
        sums_said = (f"{checked} CRC-32s recorded, all match" if checked else
                     "no CRC-32s recorded (bcl upgrade adds them to a version-1 file)")
        print(f"  check               {arrays} arrays read, every chunk decodes; {sums_said}")
    else:
        print(f"  checksums           {len(sums)} recorded (bcl info FILE --check verifies "
              f"them)")
    return 0


def stored_statistics(f) -> tuple:
    """(the file's statistics of its first coset, `a` or `c0`, as bcl.load takes them; a
    note where they were computed now, not stored)."""
    from ..lattice.statistics import KNOWN_ISO, Statistics, compute

    if "statistics" in f.attrs:
        return Statistics.from_json(f.attrs["statistics"]), ""
    known = KNOWN_ISO if f.attrs.get("signal") else None
    first = next(iter(f.arrays.values()))
    return compute(first, known), " (not stored: computed now, as bcl.load does)"


def list_devices() -> int:
    import pyopencl as cl

    from ..device import Device
    from ..device import list_devices as found

    devices = found()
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

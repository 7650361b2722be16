"""The `bcl` command: `bcl info` (devices and limits), `bcl demo` (the main job)."""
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bcl", description="BCC-lattice volume reconstruction in OpenCL")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("info", help="list OpenCL platforms, devices and their limits")
    demo = sub.add_parser("demo", help="Marschner-Lobb at 64^3 x 2: each filter's error and speed")
    demo.add_argument("--n", type=int, default=64, help="samples per axis of each sub-lattice (64)")
    demo.add_argument("--points", type=int, default=1_000_000, help="random points (1,000,000)")
    demo.add_argument("--storage", choices=["auto", "image", "buffer"], default="auto")
    args = parser.parse_args(argv)
    try:
        if args.command == "info":
            return info()
        from . import demo as demo_mod
        return demo_mod.main(args.n, args.points, args.storage)
    except (DeviceError, ValueError, TypeError) as exc:
        print(f"bcl: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

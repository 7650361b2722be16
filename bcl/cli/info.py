"""`bcl info`: every OpenCL platform and device with the limits bcl checks."""
from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    p = sub.add_parser("info", help="list OpenCL platforms, devices and their limits")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import pyopencl as cl

    from ..device import Device, list_devices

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

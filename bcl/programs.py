"""Assemble and build OpenCL programs: one program per filter, storage and option set.

A program's source is common.h + storage_<storage>.h + the filter + a skeleton, joined here
(no #include, so the build does not depend on include paths or on pyopencl's cache tracking
them). One program per filter also avoids a PoCL crash when one kernel picks between two
samplers at run time (BCC-NOTES).
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import pyopencl as cl

from .device import Device
from .filters import Filter
from .paths import shipped

STORAGES = ("image", "buffer")


def kernel_dir() -> Path:
    """Where the .cl sources are (bcl/cl when installed, the checkout's cl/ otherwise)."""
    return shipped("cl", "common.h")


@lru_cache(maxsize=None)
def read_source(name: str) -> str:
    return (kernel_dir() / name).read_text()


def build_options(f: Filter, storage: str, count_fetches: bool = False,
                  defines: tuple[str, ...] = ()) -> list[str]:
    opts = [f"-DBCL_FILTER={f.function}", f"-DBCL_STORAGE_{storage.upper()}"]
    opts += [f"-D{d}" for d in defines]
    if storage == "image" and f.image_layout != "none":
        opts.append(f"-DBCL_LAYOUT_{f.image_layout.upper()}")
    if f.function == "fetch_only":
        opts.append(f"-DBCL_FETCH_ONLY_N={f.fetches}")
        if f.fetch_kind in ("nearest", "edge"):
            opts.append(f"-DBCL_FETCH_ONLY_{f.fetch_kind.upper()}")
        elif f.lattice == "cc":
            opts.append("-DBCL_FETCH_ONLY_SINGLE")
    if count_fetches:
        opts.append("-DBCL_COUNT_FETCHES")
    return opts


def program_source(f: Filter, storage: str, skeleton: str) -> str:
    if storage not in STORAGES:
        raise ValueError(f"unknown storage {storage!r}; expected one of {STORAGES}")
    parts = ("common.h", f"storage_{storage}.h", f.source, skeleton)
    return "\n".join(f"/* ---- {p} ---- */\n{read_source(p)}" for p in parts)


def get_kernel(device: Device, f: Filter, storage: str, kernel: str,
               skeleton: str = "sample.cl", count_fetches: bool = False,
               defines: tuple[str, ...] = ()) -> cl.Kernel:
    """Kernel `kernel` of the program for (f, storage, skeleton, defines), built once per
    device. `defines` are extra NAME or NAME=VALUE build-time defines."""
    key = (f, storage, skeleton, count_fetches, defines, kernel)
    k = device.kernels.get(key)
    if k is None:
        src = program_source(f, storage, skeleton)
        opts = build_options(f, storage, count_fetches, defines)
        prog = cl.Program(device.context, src).build(options=opts)
        k = device.kernels[key] = cl.Kernel(prog, kernel)
    return k

"""Assemble and build OpenCL programs: one program per filter, storage, skeleton and option set.

A program's source is cl/common.h + cl/storage/<storage>.h + the filter's shared helpers
(Filter.includes) + the filter (or analytic signal) + cl/api.h (the device API the
skeletons call, as a user's kernel gets it from bcl.h: kernel_api.py) + any generated parts
(host/C structs)
+ the skeleton's pieces (a rendering mode's helpers and its piece, cl/rendering/modes/)
+ a skeleton (cl/sample.cl, cl/rendering/raycast.cl), joined here (no #include, so the build
does not depend on include paths or on pyopencl's cache tracking them). Each part starts
with `#line 1 "<file>"`, so a compiler message names the real file and line. One program per
filter also avoids a PoCL crash when one kernel picks between two samplers at run time
(docs/architecture.md).
"""
from __future__ import annotations

import warnings
from functools import cache
from pathlib import Path
from typing import Protocol

import pyopencl as cl

from ..device import Device
from ..errors import DeviceError
from ..paths import shipped
from .storage import storage_defines


class KernelPart(Protocol):
    """What a program needs from the function the skeleton calls: a filter or a signal."""

    name: str
    image_layout: str | None  # the image layout it reads (None: it reads no volume)
    includes: tuple[str, ...]  # shared helpers joined before its source

    @property
    def source(self) -> str: ...

    @property
    def defines(self) -> tuple[str, ...]: ...


def kernel_dir() -> Path:
    """Where the .cl sources are (bcl/cl when installed, the checkout's cl/ otherwise)."""
    return shipped("cl", "common.h")


@cache
def read_source(name: str) -> str:
    """The text of cl/<name>."""
    return (kernel_dir() / name).read_text()


def build_options(part: KernelPart, storage: str, count_fetches: bool = False,
                  defines: tuple[str, ...] = ()) -> list[str]:
    """-D options: the part's own defines, the storage's, then the caller's."""
    opts = [*part.defines, *storage_defines(storage, part), *defines]
    if count_fetches:
        opts.append("BCL_COUNT_FETCHES")
    return [f"-D{d}" for d in opts]


def program_source(part: KernelPart, storage: str, skeleton: str,
                   generated: tuple[tuple[str, str], ...] = (),
                   pieces: tuple[str, ...] = ()) -> str:
    """The whole program text: each file (or generated (name, text) part) after a #line.
    `pieces` (relative to cl/) come after the generated parts, just before the skeleton."""
    storage_defines(storage)  # validates the storage name
    names = ("common.h", f"storage/{storage}.h", *part.includes, part.source, "api.h")
    files = [(p, read_source(p)) for p in names]
    parts = [*files, *generated, *((p, read_source(p)) for p in pieces),
             (skeleton, read_source(skeleton))]
    return "\n".join(f'#line 1 "{name}"\n{text}' for name, text in parts)


def get_kernel(device: Device, part: KernelPart, storage: str, kernel: str,
               skeleton: str = "sample.cl", count_fetches: bool = False,
               defines: tuple[str, ...] = (),
               generated: tuple[tuple[str, str], ...] = (),
               pieces: tuple[str, ...] = ()) -> cl.Kernel:
    """Kernel `kernel` of the program for (part, storage, skeleton, defines, generated parts,
    pieces), the program built once per device, the kernel made for this caller (cheap:
    PoCL keeps a launch's compiled work-group function per program). A cl.Kernel holds the
    arguments set on it until it is launched, so two threads that set and launch one kernel
    at once launch each other's arguments, or crash PoCL (`PTHREAD ERROR in
    can_run_command()`): a caller keeps its own, as a Renderer does per variant. `defines`
    are extra NAME or NAME=VALUE build-time defines, after the device's own
    (Device.kernel_defines); `pieces` the skeleton's pieces (cl/ files joined before it)."""
    defines = (*device.kernel_defines, *defines)
    key = (part, storage, skeleton, count_fetches, defines, generated, pieces)
    program = device.kernels.get(key)
    if program is None:
        src = program_source(part, storage, skeleton, generated, pieces)
        opts = build_options(part, storage, count_fetches, defines)
        program = device.kernels[key] = build(device, src, opts)
    return cl.Kernel(program, kernel)


def build(device: Device, src: str, options: list[str]) -> cl.Program:
    """The built program, with the device's extra options (BCL_BUILD_OPTIONS) last.
    pyopencl warns of every non-empty build log; Intel's CPU runtime logs progress and
    vectorizer remarks on every build and every reload from pyopencl's cache
    (Device.chatty_build_log), so there its warning is passed on only where the log has a
    warning or an error in it. Other drivers' warnings pass unchanged."""
    options = [*options, *device.build_options]
    if not device.chatty_build_log:
        return _build(device, src, options)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        prog = _build(device, src, options)
    log = prog.get_build_info(device.cl_device, cl.program_build_info.LOG).lower()
    real = "warning:" in log or "error:" in log
    for w in caught:
        if real or not issubclass(w.category, cl.CompilerWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return prog


def _build(device: Device, src: str, options: list[str]) -> cl.Program:
    """cl.Program(...).build, with options the driver refuses named as BCL_BUILD_OPTIONS's."""
    try:
        return cl.Program(device.context, src).build(options=options)
    except cl.Error as exc:
        refused = getattr(exc, "code", None) == cl.status_code.INVALID_BUILD_OPTIONS
        if device.build_options and refused:
            raise DeviceError(f"{device.name} refuses the build options "
                              f"BCL_BUILD_OPTIONS={' '.join(device.build_options)!r}; "
                              f"fix or unset BCL_BUILD_OPTIONS") from None
        raise

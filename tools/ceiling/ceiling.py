"""The CPU ceiling for bcl's filters: ceiling.c (the filters' math in plain C, OpenMP + SIMD)
built with the system C compiler and called through ctypes.

Why a separate native build: bench_sample reports bcl's OpenCL kernels against a fetch-only
bound on the same runtime; this gives the other yardstick, what a straightforward vectorized
native loop reaches on the same CPU with no OpenCL runtime in between.

Only numpy is needed; volumes are anything with .a (and .b for BCC), .shape (nz, ny, nx),
.origin and .spacing, as bcl.BCCVolume / bcl.CCVolume have.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

SOURCE = Path(__file__).resolve().with_name("ceiling.c")
FILTERS = ("box-nearest", "box-linear", "bspline-linear", "dc-linear", "cc-trilinear",
           "bspline-cubic", "cwb-linear", "cwb-cubic")  # cwb-*: at lambda = 1 (bcl's default)
BASE_FLAGS = ["-O3", "-march=native", "-fopenmp", "-shared", "-fPIC"]

_f32p = ctypes.POINTER(ctypes.c_float)
_ARGTYPES = [_f32p, ctypes.c_int, ctypes.c_int, ctypes.c_int, _f32p, ctypes.c_long,
             _f32p, _f32p, _f32p]


def _compiler() -> str:
    for cand in (os.environ.get("CC"), "cc", "gcc"):
        if cand and shutil.which(cand):
            return shutil.which(cand)
    raise RuntimeError("no C compiler found (tried $CC, cc, gcc); install gcc to build the ceiling")


def build(fast_math: bool) -> ctypes.CDLL:
    """Compile ceiling.c (cached by compiler, flags and source hash under the temp dir; the
    library is written under a temporary name and renamed into place, so concurrent builds
    never load a half-written file) and load it. Raises RuntimeError with the compiler's
    output if compiling fails, or if the library came out without OpenMP."""
    cc = _compiler()
    flags = BASE_FLAGS + (["-ffast-math"] if fast_math else [])
    src = SOURCE.read_bytes()
    key = hashlib.sha256(b"\0".join([cc.encode(), " ".join(flags).encode(), src])).hexdigest()[:16]
    cache = Path(tempfile.gettempdir()) / f"bcl-ceiling-{os.getuid()}"
    cache.mkdir(parents=True, exist_ok=True)
    lib_path = cache / f"ceiling-{key}.so"
    if not lib_path.exists():
        fd, tmp = tempfile.mkstemp(suffix=".so", dir=cache)
        os.close(fd)
        try:
            proc = subprocess.run([cc, *flags, str(SOURCE), "-o", tmp, "-lm"],
                                  capture_output=True, text=True, check=False)
            if proc.returncode != 0:
                raise RuntimeError(f"building the ceiling failed ({cc} {' '.join(flags)}; "
                                   f"OpenMP and -march=native are required):\n"
                                   f"{proc.stdout}{proc.stderr}")
            os.replace(tmp, lib_path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    lib = ctypes.CDLL(str(lib_path))
    lib.ceiling_threads.restype = ctypes.c_int
    if lib.ceiling_threads() <= 0:
        raise RuntimeError(f"{cc} built the ceiling without OpenMP (_OPENMP undefined)")
    for name in FILTERS:
        fn = getattr(lib, "ceiling_" + name.replace("-", "_"))
        fn.argtypes, fn.restype = _ARGTYPES, None
    return lib


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(_f32p)


def planes(volume, name: str) -> np.ndarray:
    """The float32 array the C filter `name` reads: planes [a, b], or [a] for cc-trilinear.
    Made once per volume by callers that run many filters (prepare's `vol`)."""
    if name == "cc-trilinear":
        return np.ascontiguousarray(volume.a, np.float32)
    b = getattr(volume, "b", None)
    if b is None:
        raise ValueError(f"{name} needs a BCC volume (with .b)")
    return np.ascontiguousarray(np.stack([volume.a, b]), np.float32)


def _prepare(lib, name: str, volume, points, vol: np.ndarray | None = None):
    """The C function and its arguments (arrays kept alive in the tuple), so rate() can time
    the call alone."""
    fn = getattr(lib, "ceiling_" + name.replace("-", "_"))
    vol = planes(volume, name) if vol is None else vol
    nz, ny, nx = volume.shape
    pts = np.ascontiguousarray(points, np.float32)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must be (N, 3), got {pts.shape}")
    origin = np.asarray(volume.origin, np.float32)
    inv_h = np.array([1.0 / h for h in volume.spacing], np.float32)  # as bcl's placement_args
    out = np.empty(len(pts), np.float32)
    args = (_ptr(vol), nx, ny, nz, _ptr(pts), len(pts), _ptr(origin), _ptr(inv_h), _ptr(out))
    return fn, args, (vol, pts, origin, inv_h), out


def prepare(lib, name: str, volume, points, vol: np.ndarray | None = None):
    """(call, out): call() evaluates filter `name` at the points once, into out (float32
    (N,)), with every conversion done beforehand, so that a benchmark can time call() alone
    and interleave it with others. `vol`: planes(volume, name), if already made."""
    fn, args, keep, out = _prepare(lib, name, volume, points, vol)

    def call(fn=fn, args=args, keep=keep):
        fn(*args)
    return call, out


def evaluate(lib, name: str, volume, points) -> np.ndarray:
    """Filter `name` of `volume` at (N, 3) world points (x, y, z): float32 (N,)."""
    fn, args, _keep, out = _prepare(lib, name, volume, points)
    fn(*args)
    return out


def rate(lib, name: str, volume, points, repeats: int = 5) -> float:
    """Million samples per second: median of `repeats` timed calls after one warm-up (the C
    call only; array conversion is done once beforehand)."""
    fn, args, _keep, _out = _prepare(lib, name, volume, points)
    fn(*args)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(*args)
        times.append(time.perf_counter() - t0)
    return len(points) / statistics.median(times) / 1e6

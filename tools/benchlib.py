"""What the benchmarks share: one timing helper (bcl's own median), the environment every
result names, and one writer of JSON plus its markdown table."""
from __future__ import annotations

import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Hashable
from pathlib import Path

import numpy as np

from bcl.files.atomic import write_text
from bcl.report.timing import median_seconds

RESULTS = Path(__file__).resolve().parent.parent / "docs" / "results"


def rate(run: Callable[[], object], n: int, repeats: int) -> float:
    """Million items per second: n over the median time of `repeats` runs after a warm-up."""
    return n / median_seconds(run, repeats) / 1e6


def interleaved_rates(runs: dict[Hashable, Callable[[], object]], repeats: int) -> dict:
    """Per run: (calls per second, and what the run returns per second): 1 / the medians of
    `repeats` timed calls, and of the seconds each call returned (e.g. a kernel's own time
    from profiling events; None where a run returns none), after one warm-up. The runs are
    taken in turn (round-robin), so that the noise of a shared machine falls on all of them
    alike and their ratios hold within one call of this."""
    if repeats < 1:
        raise ValueError(f"repeats must be at least 1, got {repeats}")
    for run in runs.values():
        run()
    times: dict[Hashable, list[float]] = {key: [] for key in runs}
    inner: dict[Hashable, list] = {key: [] for key in runs}
    for _ in range(repeats):
        for key, run in runs.items():
            t0 = time.perf_counter()
            got = run()
            times[key].append(time.perf_counter() - t0)
            inner[key].append(got)
    return {key: (1.0 / statistics.median(t),
                  1.0 / statistics.median(inner[key])
                  if all(isinstance(v, float) for v in inner[key]) else None)
            for key, t in times.items()}


# Short driver names for result files, by platform name; others get the platform's first word.
DRIVERS = {"portable computing language": "pocl", "intel(r) opencl": "intel"}


def driver_slug(device) -> str:
    """'pocl', 'intel', ...: the driver of a bcl.Device, for result file names."""
    platform_name = device.cl_device.platform.name.strip().lower()
    for key, slug in DRIVERS.items():
        if key in platform_name:
            return slug
    return "".join(c for c in platform_name.split()[0] if c.isalnum()) or "device"


def add_device_option(ap) -> None:
    """--device NAME[,NAME...]: which drivers a benchmark runs on, one after the other in one
    run, each writing its own file (suffix: the driver); without it, the default device."""
    ap.add_argument("--device", default=None,
                    help="comma-separated 'platform / device' substrings or P:D (bcl info); "
                         "each writes OUT with _DRIVER before the suffix (bench_sample_intel)")


def bench_devices(spec: str | None, out: str | os.PathLike) -> list[tuple[object, Path]]:
    """(device, output path) per device named in --device; the default device and `out`
    itself without one."""
    import bcl

    if not spec:
        return [(bcl.default_device(), Path(out))]
    out = Path(out)
    targets = []
    for name in (s.strip() for s in spec.split(",") if s.strip()):
        device = bcl.select_device(name)
        targets.append((device, out.with_name(f"{out.stem}_{driver_slug(device)}{out.suffix}")))
    return targets


def environment(device=None) -> dict:
    """The machine (and OpenCL device) a result was measured on."""
    env = {"host": platform.platform(), "python": sys.version.split()[0],
           "numpy": np.__version__, "cpu_count": os.cpu_count()}
    if device is not None:
        import pyopencl as cl

        d = device.cl_device
        env.update(device=device.name, device_version=d.version.strip(),
                   driver_version=d.driver_version, compute_units=d.max_compute_units,
                   pyopencl=cl.VERSION_TEXT)
    return env


def write_results(out: str | os.PathLike, result: dict, markdown: str) -> None:
    """out (JSON) and out with .md (the table), each written atomically."""
    out = Path(out)
    write_text(out, json.dumps(result, indent=1))
    write_text(out.with_suffix(".md"), markdown)
    print(f"wrote {out} and {out.with_suffix('.md')}")

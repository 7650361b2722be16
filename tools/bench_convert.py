#!/usr/bin/env python3
"""Benchmark CC-to-BCC conversion: seconds and peak memory for synthetic n^3 volumes.

Cases, each in a fresh process so that its peak resident memory (VmHWM) is its own:
- numpy-fft3d: the plain baseline, b = irfftn(rfftn(a) * half-sample phase) with numpy.fft
  (float64, periodic), compute only;
- half-shift: bcl's in-memory computation (float32 FFTs line by line in slabs, mirror),
  compute only;
- convert-memory / convert-dask: the whole tool, .npy in, BCC file out (read, compute, compress,
  write), in memory and chunk by chunk with dask (threads).
Peak memory: VmHWM (all resident memory, including the page cache of a memory-mapped input)
and the peak of anonymous memory (sampled), also as the increase over the process after
imports and loading the input; the goal is that increase <= 3x the output (a + b as float32)
in memory mode, and in dask mode a whole-process anonymous peak below the size of the input.
Writes JSON (default docs/results/bench_convert.json) and a markdown table beside it.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CASES = ("numpy-fft3d", "half-shift", "convert-memory", "convert-dask")


def rss_kib(field: str) -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return 0


class AnonPeak:
    """Peak anonymous resident memory, sampled every 10 ms in a thread. VmHWM also counts the
    page-cache pages of memory-mapped input, which the kernel can reclaim at will; anonymous
    memory is what the process really needs."""

    def __init__(self) -> None:
        import threading

        self.peak = rss_kib("RssAnon")
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.poll, daemon=True)
        self.thread.start()

    def poll(self) -> None:
        while not self.stop.wait(0.01):
            self.peak = max(self.peak, rss_kib("RssAnon"))

    def result(self) -> int:
        self.stop.set()
        self.thread.join()
        return max(self.peak, rss_kib("RssAnon"))


def child(case: str, path: str, out: str) -> dict:
    import dask.array  # noqa: F401 - imported before the baseline, like bcl's own modules
    import numpy as np
    import zarr  # noqa: F401

    from bcl.conversion.fourier import half_shift
    from bcl.conversion.pipeline import convert

    data = np.load(path, mmap_mode="r") if case.startswith("convert") else np.load(path)
    base = rss_kib("VmRSS")
    base_anon = rss_kib("RssAnon")
    anon = AnonPeak()
    t0 = time.perf_counter()
    if case == "numpy-fft3d":
        spec = np.fft.rfftn(data)
        for axis, n in enumerate(data.shape):
            k = np.fft.fftfreq(n) * n if axis < 2 else np.arange(n // 2 + 1)
            shape = [1, 1, 1]
            shape[axis] = -1
            phase = np.exp(1j * np.pi * k / n)
            if n % 2 == 0:
                phase[n // 2] = 0.0  # the Nyquist term of a real signal
            spec *= phase.reshape(shape)
        np.fft.irfftn(spec, s=data.shape)
    elif case == "half-shift":
        half_shift(data, "mirror")
    else:
        convert(path, out, out_of_core=(case == "convert-dask"), force=True)
    seconds = time.perf_counter() - t0
    peak = rss_kib("VmHWM")
    peak_anon = anon.result()
    return {
        "seconds": seconds,
        "peak_mib": peak / 1024,
        "extra_mib": (peak - base) / 1024,
        "peak_anon_mib": peak_anon / 1024,
        "extra_anon_mib": (peak_anon - base_anon) / 1024,
    }


def run_case(case: str, path: Path, out: Path) -> dict:
    proc = subprocess.run(
        [sys.executable, __file__, "--child", case, str(path), str(out)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(proc.stdout.strip().splitlines()[-1])


def markdown(result: dict) -> str:
    lines = [
        f"Machine: {result['host']}, {result['cpu_count']} CPUs; median-free single runs "
        f"(each case in a fresh process).",
        "",
        "| n^3 | input MiB | output (a + b) MiB | case | seconds | peak RSS MiB "
        "| peak anonymous MiB | extra anonymous / output |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        lines.append(
            f"| {r['n']}^3 | {r['output_mib'] / 2:.0f} | {r['output_mib']:.0f} | {r['case']} | "
            f"{r['seconds']:.2f} | {r['peak_mib']:.0f} | {r['peak_anon_mib']:.0f} | "
            f"{r['extra_anon_mib'] / r['output_mib']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="128,256,512")
    ap.add_argument("--child", nargs=3, metavar=("CASE", "INPUT", "OUTPUT"), help=argparse.SUPPRESS)
    ap.add_argument(
        "--out",
        default=str(
            Path(__file__).resolve().parent.parent / "docs" / "results" / "bench_convert.json"
        ),
    )
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(*args.child)))
        return 0
    import numpy as np

    from benchlib import environment, write_results

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(s) for s in args.sizes.split(",")):
            path = Path(tmp) / f"in{n}.npy"
            rng = np.random.default_rng(n)
            np.save(path, rng.standard_normal((n, n, n), dtype=np.float32))
            output_mib = 2 * n**3 * 4 / 2**20
            for case in CASES:
                r = run_case(case, path, Path(tmp) / f"out{n}.bcc.zarr")
                rows.append({"n": n, "case": case, "output_mib": output_mib, **r})
                print(
                    f"{n}^3 {case:<15}{r['seconds']:8.2f} s  peak RSS {r['peak_mib']:7.0f} MiB  "
                    f"anonymous {r['peak_anon_mib']:7.0f} MiB  extra anonymous "
                    f"{r['extra_anon_mib'] / output_mib:.2f}x output",
                    flush=True,
                )
            path.unlink()
    result = {"benchmark": "bench_convert", **environment(), "rows": rows}
    write_results(args.out, result, markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())

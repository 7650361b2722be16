"""The main job on the embedded default: Marschner-Lobb at 64^3 x 2, each filter's error
against the analytic signal and its throughput on the current device."""
from __future__ import annotations

import time

import numpy as np

from . import datasets
from .device import Device, resolve
from .filters import FILTERS, get_filter
from .sampling import check_points, check_storage, run_filter


def interior_points(volume, n: int, seed: int = 0) -> np.ndarray:
    """n uniform random points in the box of sub-lattice a, one cell away from its faces."""
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in volume.bounds]) + np.array(volume.spacing)
    hi = np.array([b[1] for b in volume.bounds]) - np.array(volume.spacing)
    return rng.uniform(lo, hi, size=(n, 3))


def filter_accuracy(n: int = 64, points: int = 1_000_000, device: Device | None = None,
                    storage: str | None = None, repeats: int = 3) -> list[dict]:
    """One row per filter: RMS and max error against the analytic ML signal, and Msamples/s
    (median of `repeats` timed runs after one warm-up)."""
    dev = resolve(device)
    st = check_storage(storage, dev)
    bcc = datasets.marschner_lobb(n)
    # The CC reference point with about the same number of samples as the BCC volume.
    cc = datasets.marschner_lobb_cc(int(round((2 * n**3) ** (1 / 3))))
    pts64 = interior_points(bcc, points)
    truth = bcc.signal(*pts64.T)
    pts = check_points(pts64)
    rows = []
    for name in FILTERS:
        f = get_filter(name)
        vol = cc if f.lattice == "cc" else bcc
        values, _ = run_filter(vol, pts, f, dev, st)  # warm-up: build and upload
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            values, _ = run_filter(vol, pts, f, dev, st)
            times.append(time.perf_counter() - t0)
        err = values.astype(np.float64) - truth
        rows.append(dict(filter=name, volume=repr(vol), samples=vol.samples,
                         rmse=float(np.sqrt(np.mean(err**2))), max_error=float(np.abs(err).max()),
                         msamples_per_s=points / float(np.median(times)) / 1e6))
    return rows


def main(n: int = 64, points: int = 1_000_000, storage: str | None = None) -> int:
    dev = resolve(None)
    st = check_storage(storage, dev)
    print(f"bcl demo: Marschner-Lobb (fM = 6, alpha = 0.25) at {n}^3 x 2 on {dev.name}, "
          f"storage={st}, {points:,} random points")
    print(f"{'filter':<16}{'samples':>10}{'RMS error':>12}{'max error':>12}{'Msamples/s':>12}")
    for r in filter_accuracy(n, points, dev, st):
        print(f"{r['filter']:<16}{r['samples']:>10,}{r['rmse']:>12.5f}{r['max_error']:>12.5f}"
              f"{r['msamples_per_s']:>12.1f}")
    print("(time includes the host-device copies of the points and results)")
    return 0

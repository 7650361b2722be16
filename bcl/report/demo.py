"""A quick look on the embedded default: Marschner-Lobb at 64^3 x 2, each filter's error
against the analytic signal and its throughput on the current device."""
from __future__ import annotations

from ..device import Device, resolve
from ..filters.registry import FILTERS
from ..filters.sampling import check_points, run_filter
from ..kernels.storage import resolve_storage
from ..lattice import datasets
from .accuracy import interior_points, value_errors
from .timing import median_seconds


def filter_accuracy(n: int = 64, points: int = 1_000_000, device: Device | None = None,
                    storage: str | None = None, repeats: int = 3) -> list[dict]:
    """One row per filter: RMS and max error against the analytic ML signal, and Msamples/s
    (median of `repeats` timed runs after one warm-up)."""
    dev = resolve(device)
    st = resolve_storage(storage, dev)
    bcc = datasets.marschner_lobb(n)
    # CC and FCC with about the same number of samples as the BCC volume (CC: the reference)
    volumes = {lattice: datasets.marschner_lobb(datasets.edge_matching(n, lattice),
                                                lattice=lattice) for lattice in ("cc", "fcc")}
    volumes["bcc"] = bcc
    pts64 = interior_points(bcc, points)
    truth = bcc.signal(*pts64.T)
    pts = check_points(pts64)
    rows = []
    for name, f in FILTERS.items():
        vol = volumes[f.lattice]
        seconds = median_seconds(lambda v=vol, f=f: run_filter(v, pts, f, dev, st), repeats)
        values, _ = run_filter(vol, pts, f, dev, st)
        rows.append(dict(filter=name, volume=repr(vol), samples=vol.samples,
                         **value_errors(values, truth), msamples_per_s=points / seconds / 1e6))
    return rows


def main(n: int = 64, points: int = 1_000_000, storage: str | None = None) -> int:
    dev = resolve(None)
    st = resolve_storage(storage, dev)
    print(f"bcl demo: Marschner-Lobb (fM = 6, alpha = 0.25) at {n}^3 x 2 on {dev.name}, "
          f"storage={st}, {points:,} random points")
    print(f"{'filter':<16}{'samples':>10}{'RMS error':>12}{'max error':>12}{'Msamples/s':>12}")
    for r in filter_accuracy(n, points, dev, st):
        print(f"{r['filter']:<16}{r['samples']:>10,}{r['rmse']:>12.5f}{r['max_error']:>12.5f}"
              f"{r['msamples_per_s']:>12.1f}")
    print("(time includes the host-device copies of the points and results)")
    return 0

"""Error against samples: Marschner-Lobb sampled on CC, BCC and FCC at matched sample
counts, and every filter's RMS error against the signal at each count (the report's "Error
against samples on CC, BCC and FCC"; "What each lattice buys" compares them at one count).
A lattice's filters see only its own volumes; the counts match BCC's n^3 x 2
(`bcl.datasets.edge_matching`: CC n_cc^3, FCC n_fcc^3 x 4), so a filter's curve of error
against samples can be read beside every other lattice's.
"""
from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from ..device import Device
from ..filters.registry import filters_for, get_filter
from ..filters.sampling import sample
from ..lattice import datasets
from ..lattice.lattices import LATTICES
from ..lattice.volume import Volume
from .accuracy import value_errors

SWEEP_EDGES = (16, 32, 64)     # BCC samples per axis per coset: 8,192 to 524,288 samples
QUICK_SWEEP_EDGES = (16, 32)   # --quick
SWEEP_POINTS = 200_000         # random points per filter and count (RMS to about 0.5%)


def sweep_filters(filters: Sequence[str]) -> list[str]:
    """The report's filters, then every FCC filter not among them: the sweep always sets
    the three lattices side by side, whichever filters the other tables measure."""
    return [*filters, *(n for n in filters_for("fcc") if n not in filters)]


def sweep_edges(quick: bool) -> dict[str, list[int]]:
    """Per lattice, the volumes' samples per axis per coset, one per matched count."""
    bcc = QUICK_SWEEP_EDGES if quick else SWEEP_EDGES
    return {lat: [datasets.edge_matching(n, lat) for n in bcc] for lat in LATTICES}


def sweep_box(edges: dict[str, list[int]]) -> tuple[float, float]:
    """The box [lo, hi]^3 the errors are measured in: [-1, 1]^3 (where every volume's first
    coset lies) shrunk by the largest spacing of any volume, so that no filter meets the
    clamped border."""
    margin = max(2.0 / (n - 1) for ns in edges.values() for n in ns)
    return -1.0 + margin, 1.0 - margin


def sweep_points(box: tuple[float, float], count: int, seed: int) -> np.ndarray:
    """(count, 3) uniform random points in box^3, the same for every filter."""
    return np.random.default_rng(seed).uniform(*box, size=(count, 3))


@lru_cache(maxsize=8)
def _marschner_lobb(n: int, lattice: str) -> Volume:
    """One volume per edge and lattice, shared by that lattice's filters."""
    return datasets.marschner_lobb(n, lattice=lattice)


def lattice_errors(name: str, edges: dict[str, list[int]], points: np.ndarray,
                   device: Device | None = None, storage: str | None = None) -> dict:
    """Filter `name` on Marschner-Lobb at each of its lattice's edges: the edges, the sample
    counts and the RMS errors at `points` against the signal."""
    lattice = get_filter(name).lattice
    out: dict = {"lattice": lattice, "edges": [], "samples": [], "rmse": []}
    for n in edges[lattice]:
        vol = _marschner_lobb(n, lattice)
        values = sample(vol, points, name, device=device, storage=storage)
        out["edges"].append(n)
        out["samples"].append(vol.samples)
        out["rmse"].append(value_errors(values, vol.signal(*points.T))["rmse"])
    return out


def best_per_lattice(sweep: dict) -> list[str]:
    """The section's answer from its own numbers: at each matched count, the best filter of
    each lattice and its RMS error."""
    filters = sweep["filters"]
    levels = max((len(f["rmse"]) for f in filters.values()), default=0)
    lines = []
    for k in range(levels):
        best = {}
        for name, f in filters.items():
            if len(f["rmse"]) > k and (f["lattice"] not in best
                                       or f["rmse"][k] < best[f["lattice"]][1]):
                best[f["lattice"]] = (name, f["rmse"][k], f["samples"][k])
        if not best:
            continue
        order = sorted(best.items(), key=lambda item: item[1][1])
        parts = [f"{lat.upper()} {name} (RMS {e:.3g}, {s:,} samples)"
                 for lat, (name, e, s) in order]
        bcc = 2 * sweep["edges"]["bcc"][k] ** 3
        lines.append(f"- about {bcc:,} samples, the best filter of each lattice, lowest error "
                     f"first: " + "; ".join(parts) + ".")
    return lines

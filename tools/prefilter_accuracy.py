#!/usr/bin/env python3
"""What the prefilters buy: RMS error against the analytic Marschner-Lobb signal at interior
points, each BCC filter with and without its prefilter on 64^3 x 2, next to the CC filters
on 81^3 (about the same sample count), CC tricubic B-spline interpolation by scipy as the
reference point. Also: the order of convergence (n = 16, 32, 64), the quasi-interpolant's
length, and why the prefilter's border is the half-sample extension plus an iteration.

Points: uniform in the box of sub-lattice a one cell in from its faces (the report's
interior); the same points for every volume. Writes docs/results/prefilter_accuracy.json
and .md.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.ndimage import map_coordinates, spline_filter

import bcl
from bcl.filters.prefilter import QUASI_TERMS, PeriodicInverse, quasi_interpolant, solve
from bcl.filters.registry import FILTERS, filters_for, get_filter
from bcl.filters.stencil import stencil
from bcl.report.accuracy import interior_points
from benchlib import RESULTS, environment, write_results

LAMBDAS = (0.25, 0.5, 1.0)
TERMS = (1, 2, 4, 8, 16, 32)


def specs() -> list[str]:
    """Every registered BCC filter, those with a lambda at each of LAMBDAS."""
    out = []
    for name in filters_for("bcc"):
        f = FILTERS[name]
        out += [f.with_params(lam=v).spec for v in LAMBDAS] if f.params else [name]
    return out


def rms(values: np.ndarray, truth: np.ndarray) -> float:
    return float(np.sqrt(np.mean((np.asarray(values, np.float64) - truth) ** 2)))


def prefiltered(volume, spec: str):
    """(coefficient volume or None, what was done, seconds)."""
    st = stencil(get_filter(spec))
    if st.is_identity():
        return None, "none needed (interpolates)", 0.0
    method = "interpolating" if st.gain() < 1e4 else "quasi"
    start = time.perf_counter()
    c = bcl.prefilter(volume, spec, method)
    took = time.perf_counter() - start
    what = (f"exact (gain {st.gain():.3g})" if method == "interpolating"
            else f"quasi, J = {QUASI_TERMS} (gain <= {QUASI_TERMS + 1})")
    return c, what, took


def accuracy(n: int, n_cc: int, points: int) -> list[dict]:
    vol = bcl.datasets.marschner_lobb(n)
    pts = interior_points(vol, points, seed=0)
    truth = vol.signal(*pts.T)
    deep = np.all(np.abs(pts) <= 1 - 4 * vol.spacing[0], axis=1)   # 4 cells in
    rows = []
    for spec in specs():
        f = get_filter(spec)
        plain = bcl.sample(vol, pts, spec, storage="buffer")
        c, what, took = prefiltered(vol, spec)
        pre = bcl.sample(c, pts, spec, storage="buffer") if c is not None else None
        rows.append({"filter": spec, "lattice": f"BCC {n}^3 x 2", "samples": vol.samples,
                     "fetches": f.fetches, "rms": rms(plain, truth), "prefilter": what,
                     "rms_prefiltered": None if pre is None else rms(pre, truth),
                     "rms_prefiltered_4_cells_in": (None if pre is None
                                                    else rms(pre[deep], truth[deep])),
                     "prefilter_seconds": took})
    cc = bcl.datasets.marschner_lobb_cc(n_cc)
    rows.append({"filter": "cc-trilinear", "lattice": f"CC {n_cc}^3", "samples": cc.samples,
                 "fetches": 1, "rms": rms(bcl.sample(cc, pts, "cc-trilinear"), truth),
                 "prefilter": "none needed (interpolates)", "rms_prefiltered": None,
                 "rms_prefiltered_4_cells_in": None, "prefilter_seconds": 0.0})
    idx = ((pts - np.array(cc.origin)) / np.array(cc.spacing))[:, ::-1].T   # (z, y, x)
    for mode, why in (("reflect", "half-sample symmetric: exact with clamp-to-edge"),
                      ("mirror", "scipy's default, whole-sample: wrong at the faces")):
        start = time.perf_counter()
        coef = spline_filter(cc.a.astype(np.float64), order=3, mode=mode)
        took = time.perf_counter() - start
        got = map_coordinates(coef, idx, order=3, prefilter=False, mode="nearest")
        rows.append({"filter": f"cc-tricubic (scipy, {mode})", "lattice": f"CC {n_cc}^3",
                     "samples": cc.samples, "fetches": 8,
                     "rms": rms(map_coordinates(cc.a.astype(np.float64), idx, order=3,
                                                prefilter=False, mode="nearest"), truth),
                     "prefilter": f"exact ({why})", "rms_prefiltered": rms(got, truth),
                     "rms_prefiltered_4_cells_in": rms(got[deep], truth[deep]),
                     "prefilter_seconds": took})
    return rows


def convergence(points: int) -> list[dict]:
    rows = []
    for spec in specs():
        st = stencil(get_filter(spec))
        if st.is_identity():
            continue
        plain, pre = [], []
        for n in (16, 32, 64):
            vol = bcl.datasets.marschner_lobb(n)
            pts = interior_points(vol, points, seed=0)
            truth = vol.signal(*pts.T)
            plain.append(rms(bcl.sample(vol, pts, spec, storage="buffer"), truth))
            c = prefiltered(vol, spec)[0]
            pre.append(rms(bcl.sample(c, pts, spec, storage="buffer"), truth))
        rows.append({"filter": spec, "rms": plain, "rms_prefiltered": pre,
                     "order": [float(np.log2(plain[i] / plain[i + 1])) for i in range(2)],
                     "order_prefiltered": [float(np.log2(pre[i] / pre[i + 1]))
                                           for i in range(2)]})
    return rows


def quasi_terms(n: int, points: int) -> list[dict]:
    vol = bcl.datasets.marschner_lobb(n)
    pts = interior_points(vol, points, seed=0)
    truth = vol.signal(*pts.T)
    samples = [p.astype(np.float64) for p in vol.planes]
    rows = []
    for spec in ("bspline-linear", "bspline-cubic"):
        st = stencil(get_filter(spec))
        errors = []
        for terms in TERMS:
            c = bcl.BCCVolume(*quasi_interpolant(st, samples, terms), spacing=vol.spacing,
                              origin=vol.origin, coefficients_for=spec)
            errors.append(rms(bcl.sample(c, pts, spec, storage="buffer"), truth))
        rows.append({"filter": spec, "terms": list(TERMS), "rms": errors})
    return rows


def lattice_mirror(x: np.ndarray, plane: int) -> np.ndarray:
    """The BCC lattice's own mirror extension (issue 9's suggestion), period 2n - 1: about the
    a layer at the lower faces (a whole-sample, b half-sample symmetric), about the last b
    layer at the upper faces (b whole-sample, a half-sample)."""
    for axis in range(3):
        n = x.shape[axis]
        keep = np.arange(1, n) if plane == 0 else np.arange(0, n - 1)
        x = np.concatenate([x, np.flip(np.take(x, keep, axis=axis), axis)], axis=axis)
    return x


def one_shot(st, samples: list[np.ndarray], extension: str) -> list[np.ndarray]:
    """c from the periodic inverse alone, with the half-sample or the lattice extension."""
    if extension == "half":
        return PeriodicInverse(st, samples[0].shape)(samples)
    period = tuple(2 * n - 1 for n in samples[0].shape)
    return PeriodicInverse(st, samples[0].shape, lattice_mirror, period)(samples)


def border(n: int, points: int) -> list[dict]:
    vol = bcl.datasets.marschner_lobb(n)
    pts = interior_points(vol, points, seed=0)
    truth = vol.signal(*pts.T)
    samples = [p.astype(np.float64) for p in vol.planes]
    face = np.zeros(vol.shape, bool)
    face[[0, -1]] = face[:, [0, -1]] = face[:, :, [0, -1]] = True
    rows = []
    for spec in ("cwb-cubic", "cwb-cubic:lam=0.25", "cwb-linear:lam=0.25"):
        st = stencil(get_filter(spec))
        for extension in ("half", "lattice", "half + BiCGSTAB (bcl)"):
            c = (solve(st, samples) if "BiCGSTAB" in extension
                 else one_shot(st, samples, extension))
            err = [np.abs(s - k) for s, k in zip(samples, st.apply(c))]
            cv = bcl.BCCVolume(*c, spacing=vol.spacing, origin=vol.origin, coefficients_for=spec)
            rows.append({"filter": spec, "extension": extension,
                         "max_error_faces": float(max(e[face].max() for e in err)),
                         "max_error_inside": float(max(e[~face].max() for e in err)),
                         "rms": rms(bcl.sample(cv, pts, spec, storage="buffer"), truth)})
    return rows


def fmt(x) -> str:
    return "-" if x is None else f"{x:.5f}"


def markdown(result: dict) -> str:
    lines = [f"Marschner-Lobb, RMS error at {result['points']:,} interior points "
             f"(one cell in), {result['date']}, {result['environment'].get('device', '')}", "",
             "| filter | lattice | fetches | no prefilter | prefilter | prefiltered "
             "| prefiltered, 4 cells in | prefilter s |", "|---|---|---|---|---|---|---|---|"]
    for r in result["accuracy"]:
        lines.append(f"| `{r['filter']}` | {r['lattice']} | {r['fetches']} | {fmt(r['rms'])} | "
                     f"{r['prefilter']} | {fmt(r['rms_prefiltered'])} | "
                     f"{fmt(r['rms_prefiltered_4_cells_in'])} | {r['prefilter_seconds']:.2f} |")
    lines += ["", "| filter | RMS n = 16, 32, 64 | order | prefiltered | order |",
              "|---|---|---|---|---|"]
    for r in result["convergence"]:
        lines.append(f"| `{r['filter']}` | {', '.join(fmt(x) for x in r['rms'])} | "
                     f"{', '.join(f'{x:.2f}' for x in r['order'])} | "
                     f"{', '.join(fmt(x) for x in r['rms_prefiltered'])} | "
                     f"{', '.join(f'{x:.2f}' for x in r['order_prefiltered'])} |")
    lines += ["", "| quasi-interpolant, n = 64 | " + " | ".join(
        f"J = {t}" for t in TERMS) + " |", "|---|" + "---|" * len(TERMS)]
    for r in result["quasi_terms"]:
        lines.append(f"| `{r['filter']}` | " + " | ".join(fmt(x) for x in r["rms"]) + " |")
    lines += ["", "| filter | extension | max error at lattice points on the faces | inside "
              "| RMS (ML) |", "|---|---|---|---|---|"]
    for r in result["border"]:
        lines.append(f"| `{r['filter']}` | {r['extension']} | {r['max_error_faces']:.2g} | "
                     f"{r['max_error_inside']:.2g} | {fmt(r['rms'])} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=64, help="BCC sub-lattice edge (default 64)")
    ap.add_argument("--points", type=int, default=200_000)
    ap.add_argument("--out", default=str(RESULTS / "prefilter_accuracy.json"))
    args = ap.parse_args(argv)
    n_cc = bcl.datasets.cc_edge_matching(args.n)
    result = {"date": time.strftime("%Y-%m-%d"), "environment": environment(bcl.default_device()),
              "points": args.points, "accuracy": accuracy(args.n, n_cc, args.points),
              "convergence": convergence(args.points // 4),
              "quasi_terms": quasi_terms(args.n, args.points // 4),
              "border": border(args.n, args.points)}
    write_results(args.out, result, markdown(result))
    print(markdown(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

#!/usr/bin/env python3
"""Self-check and rates of the CPU ceiling (ceiling.c), built with and without -ffast-math.

Values: each filter against an independent float64 numpy/scipy reference written from the
definitions, not from the kernels (box spline as a brute-force sum of s(p) M(p - r), trilinear
by scipy, tricubic B-spline as a direct 4x4x4 sum, DC-spline by explicit dense upsampling), on
a random 7x9x11 volume with anisotropic spacing, at points inside, on ties and lattice points,
and up to 2 cells outside (clamp-to-edge). Rates: 64^3 x 2 random data (81^3 for CC, the same
sample count), 2^21 random points. Exit status 1 if any error exceeds the tolerance.

Needs numpy and scipy only (not bcl: stand-in volume objects are used).
"""
from __future__ import annotations

import argparse
import itertools
import os
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from scipy.ndimage import map_coordinates

sys.path.insert(0, str(Path(__file__).resolve().parent))
import ceiling

TOL = 2e-5


def volume(shape, spacing, origin, rng, cc=False):
    """A stand-in for bcl.BCCVolume / CCVolume with uniform [0, 1) samples."""
    a = rng.random(shape, dtype=np.float32)
    b = None if cc else rng.random(shape, dtype=np.float32)
    return SimpleNamespace(a=a, b=b, shape=tuple(shape), spacing=tuple(spacing),
                           origin=tuple(origin))


def at(arr, i, j, k):
    """arr at integer (x, y, z) indices, clamped to the array (clamp-to-edge)."""
    nz, ny, nx = arr.shape
    return arr[np.clip(k, 0, nz - 1), np.clip(j, 0, ny - 1), np.clip(i, 0, nx - 1)].astype(float)


def ref_box(a, b, r):
    """Eq. 6 summed by brute force over all a and b points within 2 cells of r."""
    base = np.floor(r).astype(int)
    total = np.zeros(len(r))
    for off in itertools.product(range(-2, 3), repeat=3):
        p = base + off
        for arr, shift in ((a, 0.0), (b, 0.5)):
            s = np.sort(np.abs(p + shift - r), axis=1)
            total += at(arr, *p.T) * np.maximum(1.0 - s[:, 2] - s[:, 1], 0.0)
    return total


def ref_trilinear(arr, p):
    return map_coordinates(arr.astype(float), p[:, ::-1].T, order=1, mode="nearest")


def beta3(x):
    x = np.abs(x)
    return np.where(x < 1, 2 / 3 - x**2 + x**3 / 2, np.where(x < 2, (2 - x) ** 3 / 6, 0.0))


def ref_tricubic(arr, p):
    """Direct 4x4x4 sum of cubic B-spline weights, clamped indices."""
    base = np.floor(p).astype(int)
    total = np.zeros(len(p))
    for off in itertools.product(range(-1, 3), repeat=3):
        j = base + off
        total += at(arr, *j.T) * np.prod(beta3(p - j), axis=1)
    return total


def ref_dc(a, b, r, pad=4):
    """Dense CC lattice of spacing h/2 over the edge-padded sub-lattices: even points a,
    all-odd points b, every mixed point the mean of its two neighbours along the axis whose
    parity differs from the other two; then scipy trilinear on it."""
    ap, bp = (np.pad(x.astype(float), pad, mode="edge") for x in (a, b))
    dense = np.zeros(tuple(2 * n for n in ap.shape))
    dense[0::2, 0::2, 0::2] = ap
    dense[1::2, 1::2, 1::2] = bp
    for par in itertools.product((0, 1), repeat=3):       # (z, y, x) parity of a dense point
        if len(set(par)) == 1:
            continue
        ax = next(i for i in range(3) if par.count(par[i]) == 1)
        sub = dense[tuple(slice(p, None, 2) for p in par)]
        full = [2 * i + p for i, p in zip(np.indices(sub.shape), par)]
        down, up = list(full), list(full)
        down[ax] = np.clip(full[ax] - 1, 0, dense.shape[ax] - 1)  # the border is padding
        up[ax] = np.clip(full[ax] + 1, 0, dense.shape[ax] - 1)
        dense[tuple(full)] = 0.5 * (dense[tuple(down)] + dense[tuple(up)])
    q = 2.0 * (r + pad)
    return map_coordinates(dense, q[:, ::-1].T, order=1, mode="nearest")


def reference(name, vol, r):
    a, b = vol.a, vol.b
    if name in ("box-nearest", "box-linear"):
        return ref_box(a, b, r)
    if name == "bspline-linear":
        return 0.5 * (ref_trilinear(a, r) + ref_trilinear(b, r - 0.5))
    if name == "cc-trilinear":
        return ref_trilinear(a, r)
    if name == "dc-linear":
        return ref_dc(a, b, r)
    if name == "bspline-cubic":
        return 0.5 * (ref_tricubic(a, r) + ref_tricubic(b, r - 0.5))
    if name in ("cwb-linear", "cwb-cubic"):     # lambda = 1
        w = 0.5 + np.cos(2 * np.pi * r).sum(axis=1) / 6
        one = ref_trilinear if name == "cwb-linear" else ref_tricubic
        return w * one(a, r) + (1 - w) * one(b, r - 0.5)
    raise KeyError(name)


def check_points(vol, rng, n=20000):
    """World points (float32) and their a-index positions (float64, from the float32 points):
    random ones up to 2 cells outside, ones snapped to 1/8 (ties, faces, edges), lattice points."""
    nz, ny, nx = vol.shape
    hi = np.array([nx, ny, nz]) + 1.0
    r = [rng.uniform(-2.0, hi, size=(n, 3)),
         np.round(rng.uniform(-1.0, hi - 1, size=(n, 3)) * 8) / 8,
         rng.integers(0, [nx, ny, nz], size=(500, 3)) + rng.integers(0, 2, size=(500, 1)) * 0.5]
    r = np.concatenate(r)
    pts = (r * vol.spacing + vol.origin).astype(np.float32)
    return pts, (pts.astype(float) - vol.origin) / vol.spacing


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1 << 21)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)

    libs = {fm: ceiling.build(fm) for fm in (False, True)}
    rng = np.random.default_rng(12)
    shape, spacing, origin = (11, 9, 7), (0.7, 1.3, 0.9), (-1.2, 0.4, 2.0)  # nx=7 ny=9 nz=11
    small = {cc: volume(shape, spacing, origin, rng, cc=cc) for cc in (False, True)}
    n = 64
    h = 2.0 / (n - 1)
    big = volume((n,) * 3, (h,) * 3, (-1.0,) * 3, rng)
    m = round((2 * n**3) ** (1 / 3))  # 81: CC with the sample count of 64^3 x 2
    big_cc = volume((m,) * 3, (2.0 / (m - 1),) * 3, (-1.0,) * 3, rng, cc=True)
    pts_rate = rng.uniform(-1.0, 1.0, size=(args.points, 3)).astype(np.float32)

    print(f"CPU: {cpu_name()}, {os.cpu_count()} logical CPUs, "
          f"{libs[False].ceiling_threads()} OpenMP threads; compiler {ceiling._compiler()}; "
          f"load average {os.getloadavg()[0]:.2f} (rates are only meaningful on an idle machine)")
    print(f"values: random {shape[2]}x{shape[1]}x{shape[0]} (x2), spacing {spacing}; "
          f"rates: {n}^3 x 2 ({m}^3 for CC), {args.points} random points, "
          f"median of {args.repeats}")
    print(f"{'filter':<16}{'max err':>10}{'fast-math':>11}{'Ms/s':>9}{'fast-math':>11}")
    ok = True
    for name in ceiling.FILTERS:
        cc = name == "cc-trilinear"
        vol = small[cc]
        pts, r = check_points(vol, rng)
        want = reference(name, vol, r)
        errs = {fm: float(np.max(np.abs(ceiling.evaluate(libs[fm], name, vol, pts) - want)))
                for fm in libs}
        ok &= all(e <= TOL for e in errs.values())
        rates = {fm: ceiling.rate(libs[fm], name, big_cc if cc else big, pts_rate, args.repeats)
                 for fm in libs}
        print(f"{name:<16}{errs[False]:10.2e}{errs[True]:11.2e}{rates[False]:9.1f}"
              f"{rates[True]:11.1f}", flush=True)
    print("all within" if ok else "FAILED: some error above", f"tolerance {TOL:g}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

"""Independent numpy/scipy references for every filter, written differently from the kernels.

All work in float64 on sub-lattices extended by clamping their indices (the documented border
behaviour), with positions `r` in a-index units, shape (N, 3), order (x, y, z).
"""
from __future__ import annotations

import itertools

import numpy as np
from scipy.ndimage import map_coordinates

# Lookups per evaluation: the paper's Table 1, and for the higher-order filters the counts of
# their constructions (8 trilinear fetches per tricubic B-spline, Sigg & Hadwiger, on each of
# the two sub-lattices; 1 per sub-lattice for the cosine-weighted trilinear one).
FETCHES = {"box-nearest": 4, "box-linear": 2, "bspline-linear": 2, "dc-linear": 6,
           "bspline-cubic": 16, "cwb-linear": 2, "cwb-cubic": 16, "cc-trilinear": 1}


def world_to_index(points, origin, spacing) -> np.ndarray:
    return (np.asarray(points, np.float64) - np.asarray(origin)) / np.asarray(spacing)


def index_to_world(r, origin, spacing) -> np.ndarray:
    return np.asarray(r, np.float64) * np.asarray(spacing) + np.asarray(origin)


def clamped(arr: np.ndarray, ijk: np.ndarray) -> np.ndarray:
    """arr at integer (i, j, k) = (x, y, z) indices, clamped to the array."""
    nz, ny, nx = arr.shape
    i = np.clip(ijk[..., 0], 0, nx - 1)
    j = np.clip(ijk[..., 1], 0, ny - 1)
    k = np.clip(ijk[..., 2], 0, nz - 1)
    return arr[k, j, i].astype(np.float64)


def box_kernel(d: np.ndarray) -> np.ndarray:
    """Eq. 6: M(d) = max(1 - x - y, 0), x >= y the two largest |d| components."""
    s = np.sort(np.abs(d), axis=-1)
    return np.maximum(1.0 - s[..., 2] - s[..., 1], 0.0)


def box_spline(a, b, r) -> np.ndarray:
    """Eq. 10 by brute force: sum of s(p) M(p - r) over every lattice point near r."""
    r = np.asarray(r, np.float64)
    total = np.zeros(len(r))
    near_a = np.floor(r).astype(np.int64)
    offsets = np.array(list(itertools.product(range(-2, 3), repeat=3)))
    for off in offsets:
        pa = near_a + off                      # a points at pa
        total += clamped(a, pa) * box_kernel(pa - r)
        total += clamped(b, pa) * box_kernel(pa + 0.5 - r)   # b[k,j,i] at (i,j,k) + 1/2
    return total


def _trilinear(arr, p) -> np.ndarray:
    """scipy trilinear interpolation at p (x, y, z) in arr's own index units, edge-clamped."""
    coords = np.asarray(p, np.float64)[:, ::-1].T
    return map_coordinates(arr.astype(np.float64), coords, order=1, mode="nearest")


def bspline(a, b, r) -> np.ndarray:
    """The mean of two scipy trilinear interpolations, one per sub-lattice."""
    r = np.asarray(r, np.float64)
    return 0.5 * (_trilinear(a, r) + _trilinear(b, r - 0.5))


def cc_trilinear(data, r) -> np.ndarray:
    return _trilinear(data, np.asarray(r, np.float64))


def dense_upsample(a, b, pad: int = 3) -> np.ndarray:
    """The DC-spline's discrete step, done explicitly: the dense CC lattice of spacing h/2 over
    the edge-padded sub-lattices, mixed-parity points the mean of their two BCC neighbours along
    the odd-one-out axis. Dense index I is at a-index I / 2 - pad."""
    ap = np.pad(a.astype(np.float64), pad, mode="edge")
    bp = np.pad(b.astype(np.float64), pad, mode="edge")
    shape = tuple(2 * n for n in ap.shape)
    dense = np.full(shape, np.nan)
    dense[0::2, 0::2, 0::2] = ap
    dense[1::2, 1::2, 1::2] = bp
    filled = dense.copy()
    for parity in itertools.product((0, 1), repeat=3):
        if len(set(parity)) == 1:
            continue
        axis = [ax for ax in range(3) if parity.count(parity[ax]) == 1][0]
        mean = 0.5 * (np.roll(dense, 1, axis) + np.roll(dense, -1, axis))
        sl = tuple(slice(p, None, 2) for p in parity)
        filled[sl] = mean[sl]
    return filled


def dc_spline(a, b, r, pad: int = 3) -> np.ndarray:
    """Dense upsampling, then scipy trilinear interpolation on the dense lattice."""
    dense = dense_upsample(a, b, pad)
    q = 2.0 * (np.asarray(r, np.float64) + pad)
    return map_coordinates(dense, q[:, ::-1].T, order=1, mode="nearest")


def beta3(x) -> np.ndarray:
    """The centred cubic B-spline kernel, from its piecewise definition."""
    x = np.abs(x)
    return np.where(x < 1, 2 / 3 - x**2 + x**3 / 2, np.where(x < 2, (2 - x) ** 3 / 6, 0.0))


def tricubic(arr, q) -> np.ndarray:
    """Tricubic B-spline of one sub-lattice at q (its own index units): the direct sum over
    the 64 neighbours floor(q) + (-1..2)^3 of beta3(q - n) times the clamped sample at n (no
    8-fetch trick, no weight polynomials)."""
    q = np.asarray(q, np.float64)
    base = np.floor(q).astype(np.int64)
    out = np.zeros(len(q))
    for off in itertools.product(range(-1, 3), repeat=3):
        n = base + off
        out += np.prod(beta3(q - n), axis=1) * clamped(arr, n)
    return out


def bspline_cubic(a, b, r) -> np.ndarray:
    """The mean of the two sub-lattices' tricubic B-splines (b at its own index r - 1/2)."""
    r = np.asarray(r, np.float64)
    return 0.5 * (tricubic(a, r) + tricubic(b, r - 0.5))


def cosine_weight(r, lam: float = 1.0) -> np.ndarray:
    """Csebfalvi's W = 1/2 + (lambda/6) sum cos(2 pi r_i), r in a-index units."""
    return 0.5 + lam / 6 * np.cos(2 * np.pi * np.asarray(r, np.float64)).sum(axis=1)


def cwb(a, b, r, cubic: bool, lam: float = 1.0) -> np.ndarray:
    """W F_a + (1 - W) F_b, F trilinear (scipy) or tricubic (the direct sum above)."""
    r = np.asarray(r, np.float64)
    fa, fb = ((tricubic(a, r), tricubic(b, r - 0.5)) if cubic
              else (_trilinear(a, r), _trilinear(b, r - 0.5)))
    w = cosine_weight(r, lam)
    return w * fa + (1 - w) * fb


def reference(name: str, volume, r) -> np.ndarray:
    """The reference of filter `name` ('cwb-cubic:lam=0.5' style parameters allowed)."""
    name, _, params = name.partition(":")
    lam = float(params.partition("=")[2]) if params else 1.0
    if name in ("box-nearest", "box-linear"):
        return box_spline(volume.a, volume.b, r)
    if name == "bspline-linear":
        return bspline(volume.a, volume.b, r)
    if name == "bspline-cubic":
        return bspline_cubic(volume.a, volume.b, r)
    if name in ("cwb-linear", "cwb-cubic"):
        return cwb(volume.a, volume.b, r, cubic=name == "cwb-cubic", lam=lam)
    if name == "dc-linear":
        return dc_spline(volume.a, volume.b, r)
    if name == "cc-trilinear":
        return cc_trilinear(volume.a, r)
    raise KeyError(name)

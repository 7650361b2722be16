"""Independent numpy/scipy references for every filter, written differently from the kernels.

All work in float64 on sub-lattices extended by clamping their indices (the documented border
behaviour), with positions `r` in a-index units, shape (N, 3), order (x, y, z).
"""
from __future__ import annotations

import hashlib
import itertools

import numpy as np
from scipy.ndimage import map_coordinates

# Lookups per evaluation: the paper's Table 1, and for the higher-order filters the counts of
# their constructions (8 trilinear fetches per tricubic B-spline, Sigg & Hadwiger, on each of
# the two sub-lattices; 1 per sub-lattice for the cosine-weighted trilinear one). The quintic
# box spline's support (twice the rhombic dodecahedron, volume 16) holds 32 lattice points
# around any point (density 2; the same 32 for a whole mesh tetrahedron, 16 a and 16 b): one
# nearest fetch each, or one linear fetch per pair of them one lattice edge apart (8 pairs
# per sub-lattice; no 2 x 2 face of them has bilinear weights, so no fetch covers more).
# The 7-direction quartic box spline's support (|x_i| <= 3/2, |x_i| + |x_j| <= 2, volume 15)
# holds 30: one nearest fetch each. The FCC 6-direction box spline's (the truncated
# octahedron |x_i| <= 1, |x| + |y| + |z| <= 3/2, volume 4) holds 16 (density 4), per coset
# four; in half of its cells each coset's four are a point and its three axis neighbours, of
# which one linear fetch takes two at most: 4 x (1 + 2) = 12.
FETCHES = {"box-nearest": 4, "box-linear": 2, "bspline-linear": 2, "dc-linear": 6,
           "bspline-cubic": 16, "cwb-linear": 2, "cwb-cubic": 16,
           "box-quintic-nearest": 32, "box-quintic": 16, "box-quartic7": 30, "cc-trilinear": 1,
           "cc-tricubic": 8, "fcc-trilinear": 4, "fcc-tricubic": 32, "fcc-cwb-linear": 4,
           "fcc-cwb-cubic": 32, "fcc-box6": 12}

# On buffers a tricubic filter reads each coset's 4 x 4 x 4 nearest samples (tricubic.h):
# 64 per coset, where images take Sigg & Hadwiger's 8 linear fetches per coset.
TRICUBIC = ("bspline-cubic", "cwb-cubic", "cc-tricubic", "fcc-tricubic", "fcc-cwb-cubic")


def buffer_reads(name: str, lattice: str) -> int:
    """What the counting build counts per evaluation of filter `name` on buffers."""
    from bcl.lattice.lattices import LATTICES

    return 64 * LATTICES[lattice].cosets if name in TRICUBIC else FETCHES[name]

# References slow enough that a test checks a filter at most this many of its points (a
# fixed random subset; every point is still checked to be finite).
REFERENCE_POINTS = {"box-quintic-nearest": 300, "box-quintic": 300, "box-quartic7": 300}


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
    """Eq. 10 by brute force: sum of s(p) M(p - r) over every lattice point near r (M is 0
    unless every |p_i - r_i| < 1: the a points floor(r) + {0, 1}^3 and the b points
    floor(r - 1/2) + {0, 1}^3 + 1/2 hold all that contribute)."""
    r = np.asarray(r, np.float64)
    total = np.zeros(len(r))
    near_a = np.floor(r).astype(np.int64)
    near_b = np.floor(r - 0.5).astype(np.int64)
    for off in itertools.product(range(2), repeat=3):
        pa, pb = near_a + off, near_b + off    # a[k,j,i] at (i,j,k), b[k,j,i] at (i,j,k) + 1/2
        total += clamped(a, pa) * box_kernel(pa - r)
        total += clamped(b, pb) * box_kernel(pb + 0.5 - r)
    return total


# The quintic box spline M8 = 2 (M4 * M4) is the box spline of the four BCC principal
# directions (Eq. 5's columns) each twice: M4 convolved with the unit segment [0, xi] along
# each of the four (their sum is 0, so it stays centred), and so sum s(p) M8(r - p) is the
# linear box spline f4 averaged over r - sum t_i xi_i, t in [0, 1]^4. Every partial
# convolution is a polynomial between the mesh planes x_i +- x_j in Z (the knot planes of box
# splines with these directions), of degree 1, 2, 3, 4 along the next segment: Gauss-Legendre
# with 1, 2, 2, 3 nodes between the crossings is exact. Written from the definition, not from
# the kernel's polynomials: 3072 f4 evaluations per point, so tests use it on few points.
PRINCIPAL = np.array([[1, -1, -1], [-1, 1, -1], [-1, -1, 1], [1, 1, 1]]) / 2
MESH_NORMALS = np.array([[1, 1, 0], [1, -1, 0], [1, 0, 1], [1, 0, -1], [0, 1, 1], [0, 1, -1]])


def _segment_average(f, y, xi, nodes: int, normals=MESH_NORMALS) -> np.ndarray:
    """int_0^1 f(y - t xi) dt, exact for f polynomial of degree < 2 nodes between the mesh
    planes n . x in Z (n in normals, each n . xi in {0, +-1}): the segment crosses each plane
    family with n . xi = +-1 once, at frac(+-n . y)."""
    s = normals @ xi
    crossing = np.mod((y @ normals[s != 0].T) * s[s != 0], 1.0)
    ends = np.zeros((len(y), 1)), np.ones((len(y), 1))
    breaks = np.sort(np.concatenate([ends[0], crossing, ends[1]], axis=1), axis=1)
    g, gw = np.polynomial.legendre.leggauss(nodes)
    lo, width = breaks[:, :-1], np.diff(breaks, axis=1)            # (N, intervals)
    t = lo[..., None] + width[..., None] * (g + 1) / 2               # (N, intervals, nodes)
    values = f((y[:, None, None, :] - t[..., None] * xi).reshape(-1, 3)).reshape(t.shape)
    return np.sum(values * width[..., None] * gw / 2, axis=(1, 2))


def quintic_average(f, r) -> np.ndarray:
    """f (a function of (N, 3) points, piecewise linear on the mesh) convolved with the four
    principal segments: M8 from f = M4, the quintic box spline of s from f = f4."""
    def along(k, nodes, inner):
        return lambda y: _segment_average(inner, y, PRINCIPAL[k], nodes)

    g = f
    for k, nodes in enumerate((1, 2, 2, 3)):
        g = along(k, nodes, g)
    r = np.asarray(r, np.float64)
    return np.concatenate([g(chunk) for chunk in np.array_split(r, max(1, len(r) // 64))])


def lattice_shells(centre: float, nearest: float, second: float) -> list:
    """(offset, value) of a BCC box spline of reach < 2 at the lattice points around 0: the
    centre, the 8 nearest (other sub-lattice) neighbours, the 6 second (same sub-lattice)
    ones, and a few farther points where it is 0 (a-index units)."""
    out = [((0, 0, 0), centre)]
    out += [(s, nearest) for s in itertools.product((-0.5, 0.5), repeat=3)]
    out += [(tuple(v * np.eye(3, dtype=int)[i]), second) for i in range(3) for v in (-1, 1)]
    return out + [((1, 1, 0), 0.0), ((0, -1, 1), 0.0), ((1.5, 0.5, 0.5), 0.0),
                  ((0.5, -1.5, 0.5), 0.0), ((2, 0, 0), 0.0), ((1, 1, 1), 0.0)]


# M8 = 2 (M4 * M4) on the lattice (BCC-NOTES): 2/5 at the centre, 1/20 at the 8 nearest
# (other sub-lattice) neighbours, 1/30 at the 6 second (same sub-lattice) ones, 0 beyond.
QUINTIC_LATTICE = lattice_shells(2 / 5, 1 / 20, 1 / 30)


def box_quintic(a, b, r) -> np.ndarray:
    """sum over lattice points p of s(p) M8(r - p), clamped samples, from f4 (box_spline)."""
    return quintic_average(lambda y: box_spline(a, b, y), r)


def box_quintic_kernel(d) -> np.ndarray:
    """M8 itself at offsets d (a-index units)."""
    return quintic_average(box_kernel, d)


def box_quintic_by_quadrature(d, n: int = 96) -> np.ndarray:
    """M8(d) = 2 int M4(u) M4(d - u) du by the midpoint rule on n^3 cells of [-1, 1]^3 (the
    support of M4), Richardson-extrapolated from n and n / 2 (the error is O(h^2)): the
    convolution itself, independent of the segment construction; slow, for a few points."""
    def midpoint(m):
        c = (np.arange(m) + 0.5) * (2 / m) - 1
        u = np.stack(np.meshgrid(c, c, c, indexing="ij"), axis=-1).reshape(-1, 3)
        mu = box_kernel(u)
        u, mu = u[mu > 0], mu[mu > 0]
        return np.array([2 * np.sum(mu * box_kernel(p - u)) * (2 / m) ** 3 for p in d])

    d = np.atleast_2d(np.asarray(d, np.float64))
    return (4 * midpoint(n) - midpoint(n // 2)) / 3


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


# The FCC cosets' offsets (x, y, z) in units of h, written out here as the lattice's
# definition has them (not read from bcl.LATTICES, which tests/lattice checks against them).
FCC_OFFSETS = np.array([[0, 0, 0], [0, 0.5, 0.5], [0.5, 0, 0.5], [0.5, 0.5, 0]])


def fcc_mean(planes, r, per_coset) -> np.ndarray:
    """The mean over the four FCC cosets of per_coset(coset, its own index r - offset)."""
    r = np.asarray(r, np.float64)
    return sum(per_coset(c, r - o) for c, o in zip(planes, FCC_OFFSETS, strict=True)) / 4


def fcc_cosine_weights(r, lam: float = 1.0) -> list[np.ndarray]:
    """CudaLattice's FCC cosine weights, one per coset: (1/4)(1 + lam sum_i cos 2 pi (r_i -
    o_i)), each cosine centred on the coset's own points (r in a-index units)."""
    r = np.asarray(r, np.float64)
    return [(1 + lam * np.cos(2 * np.pi * (r - o)).sum(axis=1)) / 4 for o in FCC_OFFSETS]


def fcc_cwb(planes, r, cubic: bool, lam: float = 1.0) -> np.ndarray:
    """sum_s W_s F_s, F_s coset s's trilinear (scipy) or tricubic (the direct sum below)
    B-spline at its own index r - o_s."""
    r = np.asarray(r, np.float64)
    per_coset = tricubic if cubic else _trilinear
    return sum(w * per_coset(c, r - o) for w, c, o in
               zip(fcc_cosine_weights(r, lam), planes, FCC_OFFSETS, strict=True))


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


# The 7-direction quartic box spline M7 is M4 (the four principal directions) convolved
# with the three centred axis segments: M4 averaged over the unit cube around the point, and
# sum s(p) M7(r - p) is f4 averaged over r - t, t in [-1/2, 1/2]^3. Every partial average is
# a polynomial between the planes x_i in Z/2 and x_i +- x_j in Z/2 (the knot planes of box
# splines made of these directions, centred, hold only those), of degree 1, 2, 3 along the
# next axis: Gauss-Legendre with 1, 2, 2 nodes between the crossings is exact. Written from
# the definition, not from the kernel's polynomials: about 5000 f4 evaluations per point.
def _axis_average(f, y, axis: int, nodes: int) -> np.ndarray:
    """int_{-1/2}^{1/2} f(y - t e_axis) dt, exact for f polynomial of degree < 2 nodes between
    those planes: along e_axis they are t = v - k/2 for v = y_axis and y_axis +- y_other."""
    others = [c for c in range(3) if c != axis]
    v = np.stack([y[:, axis]] + [y[:, axis] + s * y[:, c] for c in others for s in (1, -1)],
                 axis=1)
    first = np.mod(v + 0.5, 0.5) - 0.5                      # in [-1/2, 0)
    crossing = np.concatenate([first, first + 0.5], axis=1)  # and in [0, 1/2)
    ends = np.full((len(y), 1), -0.5), np.full((len(y), 1), 0.5)
    breaks = np.sort(np.concatenate([ends[0], crossing, ends[1]], axis=1), axis=1)
    g, gw = np.polynomial.legendre.leggauss(nodes)
    lo, width = breaks[:, :-1], np.diff(breaks, axis=1)
    t = lo[..., None] + width[..., None] * (g + 1) / 2
    shifted = np.repeat(y[:, None, None, :], t.shape[1], 1).repeat(nodes, 2)
    shifted[..., axis] -= t
    values = f(shifted.reshape(-1, 3)).reshape(t.shape)
    return np.sum(values * width[..., None] * gw / 2, axis=(1, 2))


def cube_average(f, r) -> np.ndarray:
    """f (piecewise linear on the BCC mesh) averaged over the unit cube around each point of
    r: M7 from f = M4, the 7-direction box spline of s from f = f4."""
    def along(axis, nodes, inner):
        return lambda y: _axis_average(inner, y, axis, nodes)

    g = f
    for axis, nodes in enumerate((1, 2, 2)):
        g = along(axis, nodes, g)
    r = np.asarray(r, np.float64)
    return np.concatenate([g(chunk) for chunk in np.array_split(r, max(1, len(r) // 64))])


# M7 = M4 averaged over the unit cube [-1/2, 1/2]^3 around the point (M4 the linear box
# spline, mass 1/2: the rhombic dodecahedron is that cube and six square pyramids of height
# 1/2; M4's mass in one pyramid, whose cross-section at |x| = 1 - L is the square of half-side
# L where M4 = L - max(|y|, |z|), is int_0^(1/2) (4/3) L^3 dL = 1/48). So M7 is, at the
# centre, the mass inside the cube, 1/2 - 6/48 = 3/8; at an axis neighbour (1, 0, 0) one
# pyramid, 1/48; at a nearest (b) neighbour (1/2, 1/2, 1/2) the cube's octant, (3/8) / 8, and
# a quarter of three pyramids, 3/192: 1/16; 0 beyond. 3/8 + 6/48 = 8/16 = 1/2: each
# sub-lattice carries half, so the checkerboard a = +1, b = -1 reconstructs to 0.
QUARTIC7_LATTICE = lattice_shells(3 / 8, 1 / 16, 1 / 48)


def box_quartic7_kernel(d) -> np.ndarray:
    """M7 itself at offsets d (a-index units)."""
    return cube_average(box_kernel, d)


def box_quartic7(a, b, r) -> np.ndarray:
    """sum over lattice points p of s(p) M7(r - p), clamped samples, from f4 (box_spline);
    at lattice points (the prefilter tests' many) as the sum over the lattice offsets o
    within the support, |o_i| <= 1 on the point's own sub-lattice and (+-1/2)^3 on the
    other, of M7(o) s(r + o)."""
    r = np.asarray(r, np.float64)
    twice = 2 * r
    on = np.all(twice == np.round(twice), axis=1)
    on &= np.all(np.mod(twice, 2) == np.mod(twice[:, :1], 2), axis=1)
    out = np.empty(len(r))
    out[~on] = cube_average(lambda y: box_spline(a, b, y), r[~on])
    own = np.array(list(itertools.product((-1, 0, 1), repeat=3)), float)
    other = np.array(list(itertools.product((-0.5, 0.5), repeat=3)))
    offsets = np.concatenate([own, other])
    weights = box_quartic7_kernel(offsets)
    p = r[on][:, None, :] + offsets                       # (N, 35, 3) lattice points
    is_b = np.mod(p[..., 0], 1.0) == 0.5
    pa = np.round(p).astype(np.int64)
    pb = np.round(p - 0.5).astype(np.int64)
    samples = np.where(is_b, clamped(b, pb), clamped(a, pa))
    out[on] = samples @ weights
    return out


# The 6-direction FCC box spline M6 is the box spline of the six directions (1, +-1, 0),
# (1, 0, +-1), (0, 1, +-1) / 2 (cube units), centred and divided by the density 4. Three of
# them, FCC_BASIS, are a basis of the FCC lattice (|det| = 1/4, one lattice cell): their box
# spline is 4 on the parallelepiped they span, whose translates by the lattice tile space, so
# sum_p s(p) M_basis(y - p) = 4 s(p*(y)), p*(y) = FCC_BASIS^T floor(FCC_BASIS^-T y) the one
# lattice point whose translate holds y. M6 is that convolved with the other three segments,
# FCC_SEGMENTS, shifted by the centre (1, 1/2, 0) of all six: sum_p s(p) M6(r - p) is the
# average of s(p*(r + c - sum t_i eta_i)) over t in [0, 1]^3. Each partial average is a
# polynomial between the planes x_i in Z/2 and +-x +- y +- z in Z (the knot planes of box
# splines of these directions, uncentred), of degree 0, 1, 2 along the next segment:
# Gauss-Legendre with 1, 1, 2 nodes between the crossings is exact. Written from the
# definition, not from the kernel's polynomials or de Boor's recurrence: about 1000 lattice
# lookups per point.
FCC_BASIS = np.array([[1, 1, 0], [1, -1, 0], [1, 0, 1]]) / 2
FCC_SEGMENTS = np.array([[1, 0, -1], [0, 1, 1], [0, 1, -1]]) / 2
FCC_CENTRE = np.array([1.0, 0.5, 0.0])
FCC_KNOT_NORMALS = np.array([[2, 0, 0], [0, 2, 0], [0, 0, 2], [1, 1, 1], [1, 1, -1], [1, -1, 1],
                             [1, -1, -1]])


def fcc_cell_point(y) -> np.ndarray:
    """p*(y): the FCC lattice point whose basis parallelepiped p + [0, 1)^3 FCC_BASIS holds y."""
    k = np.floor(np.linalg.solve(FCC_BASIS.T, np.asarray(y, np.float64).T)).T
    return k @ FCC_BASIS


def fcc6_average(value_at, r) -> np.ndarray:
    """The average of value_at(p*(r + c - sum t_i eta_i)) over t in [0, 1]^3: M6 convolved
    with the lattice function value_at (of (N, 3) FCC points)."""
    def along(k, nodes, inner):
        return lambda y: _segment_average(inner, y, FCC_SEGMENTS[k], nodes, FCC_KNOT_NORMALS)

    g = lambda y: value_at(fcc_cell_point(y))      # noqa: E731
    for k, nodes in enumerate((1, 1, 2)):
        g = along(k, nodes, g)
    r = np.asarray(r, np.float64) + FCC_CENTRE
    return np.concatenate([g(chunk) for chunk in np.array_split(r, max(1, len(r) // 64))])


def fcc_samples(planes, p) -> np.ndarray:
    """The clamped sample at FCC points p (cube units): coset 2 (2x odd) + (2y odd), own
    index floor(p)."""
    twice = np.round(2 * np.asarray(p)).astype(np.int64)
    coset = 2 * (twice[:, 0] & 1) + (twice[:, 1] & 1)
    values = np.stack([clamped(c, twice >> 1) for c in planes])
    return values[coset, np.arange(len(p))]


def fcc_box6_kernel(d) -> np.ndarray:
    """M6 itself at offsets d (cube units)."""
    return fcc6_average(lambda p: np.all(p == 0, axis=1).astype(np.float64), d)


def fcc_box6(c0, c1, c2, c3, r) -> np.ndarray:
    """sum over FCC points p of s(p) M6(r - p), clamped samples."""
    return fcc6_average(lambda p: fcc_samples((c0, c1, c2, c3), p), r)


# M6 on the lattice: 1/2 at the centre, 1/24 at the 12 nearest neighbours (the other cosets,
# (+-1/2, +-1/2, 0) and permutations), 0 at the 6 second ones (1, 0, 0) (on the support's
# square faces) and beyond. The neighbours carry what the centre leaves, and M6's second
# moment along x is the lattice's (its Fourier transform vanishes to third order at the dual
# lattice's other points): sum_i xi_x^2 / 12 = 1/12 = 8 (1/4) w, w = 1/24.
FCC6_LATTICE = ([((0, 0, 0), 1 / 2)]
                + [(tuple(np.roll((a, b, 0), k)), 1 / 24)
                   for k in range(3) for a in (-0.5, 0.5) for b in (-0.5, 0.5)]
                + [(tuple(v * np.eye(3)[i]), 0.0) for i in range(3) for v in (-1, 1)]
                + [((1, 0.5, 0.5), 0.0), ((1, 1, 0), 0.0), ((1.5, 0.5, 0), 0.0)])


_CACHE: dict = {}


def _cached(func, *arrays) -> np.ndarray:
    """func(*arrays), remembered on the arrays' contents: both quintic filters on both
    storages ask for the same slow reference."""
    key = (func.__name__,) + tuple(hashlib.sha1(np.ascontiguousarray(x)).hexdigest()
                                   for x in arrays)
    if key not in _CACHE:
        _CACHE[key] = func(*arrays)
    return _CACHE[key]


def reference_subset(name: str, n: int) -> np.ndarray:
    """Indices of the points (of n) at which filter `name` is compared with its reference."""
    cap = REFERENCE_POINTS.get(name.partition(":")[0])
    if cap is None or n <= cap:
        return np.arange(n)
    return np.sort(np.random.default_rng(0).choice(n, cap, replace=False))


def reference(name: str, volume, r) -> np.ndarray:
    """The reference of filter `name` ('cwb-cubic:lam=0.5' style parameters allowed)."""
    name, _, params = name.partition(":")
    lam = float(params.partition("=")[2]) if params else 1.0
    if name in ("box-nearest", "box-linear"):
        return box_spline(volume.a, volume.b, r)
    if name in ("box-quintic-nearest", "box-quintic"):
        return _cached(box_quintic, volume.a, volume.b, r)
    if name == "box-quartic7":
        return _cached(box_quartic7, volume.a, volume.b, r)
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
    if name == "cc-tricubic":
        return tricubic(volume.a, r)
    if name == "fcc-trilinear":
        return fcc_mean(volume.planes, r, _trilinear)
    if name == "fcc-tricubic":
        return fcc_mean(volume.planes, r, tricubic)
    if name in ("fcc-cwb-linear", "fcc-cwb-cubic"):
        return fcc_cwb(volume.planes, r, cubic=name == "fcc-cwb-cubic", lam=lam)
    if name == "fcc-box6":
        return _cached(fcc_box6, *volume.planes, r)
    raise KeyError(name)

#!/usr/bin/env python3
"""Derive the quintic BCC box spline's piecewise polynomials and write
cl/filters/box_quintic_pieces.h (the filters box-quintic and box-quintic-nearest include it).

M8 = 2 (M4 * M4) is the box spline of the four BCC principal directions, each twice
(Entezari, Van De Ville & Moller, TVCG 2008), normalised to a partition of unity on the BCC
lattice (density 2 per unit volume in a-index units, so M8 = M_Xi / 2 with int M_Xi = 1).

Everything is exact (fractions):
1. M_Xi(x) by de Boor's recurrence, (n - 3) M_Xi(x) = sum_i T_i M_{Xi-xi_i}(x)
   + (m_i - T_i) M_{Xi-xi_i}(x - xi_i) for any x = sum T_i xi_i, ending at direction sets
   with three distinct directions, which are products of univariate B-splines in the
   coordinates of that basis. Used at generic points only (never on a knot plane).
2. M8 is a polynomial on each cell of the BCC tetrahedral mesh (the planes
   x_i +- x_j in Z: they hold every knot plane of the box spline). By symmetry only the cells in
   the wedge x >= y >= z >= 0 matter: 6 cells, 5 distinct polynomials.
3. Each polynomial is fitted from exact values at 56 points inside its cell (degree 5 in 3
   variables), checked exactly at more points, and written in coordinates relative to the
   cell's outermost vertex (fewest terms, small terms: float32 evaluation stays accurate).
4. The canonical region of a point r is d = sorted |r - round(r)|, 1/2 >= x >= y >= z >= 0
   (bcl_tetrahedron_at). It lies in one mesh tetrahedron, so the lattice points whose M8
   reaches it are one fixed set (32: 16 a, 16 b) and each point's weight M8(q - d) comes from
   one fixed polynomial. The partition of unity is checked exactly at random d.
5. Pairs of those points one lattice edge apart on the same sub-lattice (a perfect matching,
   8 pairs per sub-lattice) are what box-quintic fetches with one linear fetch each.
6. The derivative pieces: each polynomial's exact partial derivatives, first and second, in
   its sorted coordinates (bcl_m8_<k>_x .. _yz), which the kernels carry back through the sort
   and the absolute values to d (box_quintic.h). Checked exactly the same way: at random d
   the weights' derivatives sum to 0 (the derivative of the partition of unity) and their
   first moments to the identity (of linear reproduction, sum_j q_j w_j(d) = d).

Run from the repository root: `python tools/derive_box_quintic.py` rewrites the header,
`--check` exits 1 if the committed header differs from what it would write.
"""
from __future__ import annotations

import argparse
import itertools
import math
import sys
from fractions import Fraction as F
from functools import cache
from math import comb
from pathlib import Path

import numpy as np

HEADER = Path(__file__).resolve().parent.parent / "cl" / "filters" / "box_quintic_pieces.h"

HALF = F(1, 2)
XI = ((HALF, -HALF, -HALF), (-HALF, HALF, -HALF), (-HALF, -HALF, HALF), (HALF, HALF, HALF))
NORMALS = ((1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1), (0, 1, 1), (0, 1, -1))
MONOMIALS = [(a, b, c) for a in range(6) for b in range(6 - a) for c in range(6 - a - b)]


def det3(m):
    return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))


def coordinates(basis, x):
    """c with sum c_i basis_i = x (Cramer's rule), and |det basis|."""
    cols = [[basis[j][i] for j in range(3)] for i in range(3)]
    d = det3(cols)
    out = []
    for j in range(3):
        m = [row[:] for row in cols]
        for i in range(3):
            m[i][j] = x[i]
        out.append(det3(m) / d)
    return out, abs(d)


@cache
def bspline(m: int, c: F) -> F:
    """Uncentred cardinal B-spline of order m (support [0, m), half-open)."""
    if c < 0 or c >= m:
        return F(0)
    if m == 1:
        return F(1)
    return (c * bspline(m - 1, c) + (m - c) * bspline(m - 1, c - 1)) / (m - 1)


@cache
def box(counts: tuple, x: tuple) -> F:
    """The box spline of the directions XI with multiplicities `counts`, at x."""
    present = [i for i in range(4) if counts[i]]
    if len(present) == 3:
        c, d = coordinates([XI[i] for i in present], x)
        value = 1 / d
        for ci, i in zip(c, present):
            value *= bspline(counts[i], ci)
        return value
    t, _ = coordinates(XI[:3], x)
    t.append(F(0))
    total = F(0)
    for i in range(4):
        sub = tuple(m - (k == i) for k, m in enumerate(counts))
        if t[i]:
            total += t[i] * box(sub, x)
        if counts[i] - t[i]:
            total += (counts[i] - t[i]) * box(sub, tuple(x[k] - XI[i][k] for k in range(3)))
    return total / (sum(counts) - 3)


def m8(x) -> F:
    return box((2, 2, 2, 2), tuple(F(v) for v in x)) / 2


def signature(x, normals=NORMALS) -> tuple:
    """The mesh cell of a generic point x: the integer part of each n . x (M8: x_i +- x_j)."""
    return tuple(math.floor(sum(n[i] * F(x[i]) for i in range(3))) for n in normals)


def cell_vertices(sig, normals=NORMALS) -> list:
    planes = [(n, k + o) for n, k in zip(normals, sig) for o in (0, 1)]
    verts = set()
    for p in itertools.combinations(planes, 3):
        basis = [tuple(F(p[r][0][c]) for r in range(3)) for c in range(3)]
        if det3([[F(p[r][0][c]) for c in range(3)] for r in range(3)]) == 0:
            continue
        x, _ = coordinates(basis, tuple(F(k) for _, k in p))
        if all(k <= sum(n[i] * x[i] for i in range(3)) <= k + 1 for n, k in zip(normals, sig)):
            verts.add(tuple(x))
    return sorted(verts)


def inside(verts, i: int) -> tuple:
    """A deterministic generic point inside the tetrahedron `verts` (the i-th of a sequence)."""
    w = [F(1 + (i * p) % q) for p, q in ((7, 13), (11, 17), (13, 19), (17, 23))]
    s = sum(w)
    return tuple(sum(wk * v[c] for wk, v in zip(w, verts)) / s for c in range(3))


def solve(a, b):
    """Exact Gauss-Jordan elimination."""
    n = len(a)
    m = [row[:] + [v] for row, v in zip(a, b)]
    for c in range(n):
        p = next(r for r in range(c, n) if m[r][c] != 0)
        m[c], m[p] = m[p], m[c]
        m[c] = [v / m[c][c] for v in m[c]]
        for r in range(n):
            if r != c and m[r][c] != 0:
                f = m[r][c]
                m[r] = [u - f * v for u, v in zip(m[r], m[c])]
    return [m[r][n] for r in range(n)]


def evaluate(coef: dict, u) -> F:
    return sum(c * u[0] ** a * u[1] ** b * u[2] ** k for (a, b, k), c in coef.items())


def shifted(coef: dict, v) -> dict:
    """Coefficients of p(u + v) in u."""
    out: dict = {}
    for (a, b, c), cf in coef.items():
        for i, j, k in itertools.product(range(a + 1), range(b + 1), range(c + 1)):
            term = (cf * comb(a, i) * comb(b, j) * comb(c, k)
                    * v[0] ** (a - i) * v[1] ** (b - j) * v[2] ** (c - k))
            out[(i, j, k)] = out.get((i, j, k), F(0)) + term
    return {m: c for m, c in out.items() if c}


def fit(verts, value=m8, monomials=MONOMIALS) -> dict:
    """The polynomial (in `monomials`) that equals `value` on the cell, checked at 8 more points."""
    pts = [inside(verts, i) for i in range(len(monomials))]
    a = [[p[0] ** i * p[1] ** j * p[2] ** k for i, j, k in monomials] for p in pts]
    coef = dict(zip(monomials, solve(a, [value(p) for p in pts])))
    for i in range(len(monomials), len(monomials) + 8):
        q = inside(verts, i)
        assert evaluate(coef, q) == value(q), "not one polynomial on this cell"
    return {m: c for m, c in coef.items() if c}


def sorted_abs(x) -> tuple:
    return tuple(sorted((abs(F(v)) for v in x), reverse=True))


def in_m8_support(e) -> bool:
    """e (sorted, non-negative) inside M8's support: twice the rhombic dodecahedron."""
    return e[0] + e[1] < 2


def wedge_cells(normals=NORMALS, in_support=in_m8_support, reach: int = 2) -> list:
    """Signatures of the mesh cells in the wedge x >= y >= z >= 0 where the spline is not 0
    (its support within |x_i| < reach)."""
    o = (F(11, 100), F(23, 100), F(37, 100))        # no o_i +- o_j is an integer
    found = []
    for i, j, k in itertools.product(range(32 * reach), repeat=3):
        x = ((i + o[0]) / 32, (j + o[1]) / 32, (k + o[2]) / 32)
        if x[0] >= x[1] >= x[2] and in_support(x):
            s = signature(x, normals)
            if s not in found:
                found.append(s)
    return found


BCC_COSETS = ((F(0), F(0), F(0)), (HALF, HALF, HALF))


def fit_pieces(value=m8, monomials=MONOMIALS, normals=NORMALS, in_support=in_m8_support,
               reach: int = 2) -> list:
    """The distinct polynomials of the wedge's cells, each [coef, [(signature, vertices)],
    origin], sorted by their local origin (the vertex farthest out)."""
    polys = []                   # [coef (global), [cells], origin]
    for sig in wedge_cells(normals, in_support, reach):
        verts = cell_vertices(sig, normals)
        coef = fit(verts, value, monomials)
        same = next((p for p in polys if p[0] == coef), None)
        if same:
            same[1].append((sig, verts))
        else:
            polys.append([coef, [(sig, verts)], None])
    for p in polys:              # local origin: the vertex farthest out (x + y largest)
        verts = [v for _, vs in p[1] for v in vs]
        p[2] = max(verts, key=lambda v: (v[0] + v[1], v[0], v[2]))
    polys.sort(key=lambda p: (p[2][0] + p[2][1], p[2]))
    return polys


def point_table(polys, d, normals=NORMALS, in_support=in_m8_support, cosets=BCC_COSETS) -> list:
    """(piece, coset, q) of every lattice point q (coset s: integers + cosets[s]) whose spline
    reaches d, sorted."""
    out = []
    for i, j, k in itertools.product(range(-3, 4), repeat=3):
        for lattice, offset in enumerate(cosets):
            q = (i + offset[0], j + offset[1], k + offset[2])
            e = sorted_abs(q[c] - d[c] for c in range(3))
            if in_support(e):
                sig = signature(e, normals)
                which = [n for n, p in enumerate(polys) if any(s == sig for s, _ in p[1])]
                out.append((which[0], lattice, q))
    return sorted(out)


def derive(value=m8, monomials=MONOMIALS, normals=NORMALS, in_support=in_m8_support):
    """Polynomials (each with its cells and local origin) and the point table (M8: 32)."""
    polys = fit_pieces(value, monomials, normals, in_support)

    def table(d):
        return point_table(polys, d, normals, in_support)

    # The canonical region lies in one mesh tetrahedron, so every point of it has one table:
    # checked at points near each of its corners (0, 0, 0), (1/2, 0, 0), (1/2, 1/2, 0),
    # (1/2, 1/2, 1/2) and at its centre.
    eps = F(1, 97)
    corners = [(3 * eps, 2 * eps, eps), (HALF - eps, 2 * eps, eps),
               (HALF - eps, HALF - 2 * eps, eps), (HALF - eps, HALF - 2 * eps, HALF - 3 * eps)]
    points = table((F(7, 20), F(1, 5), F(3, 40)))
    assert all(table(d) == points for d in corners), "the canonical region spans two cells"
    return polys, points


# The partial derivatives each piece gets, by name, as orders in its sorted coordinates.
PARTIALS = (("x", (1, 0, 0)), ("y", (0, 1, 0)), ("z", (0, 0, 1)), ("xx", (2, 0, 0)),
            ("yy", (0, 2, 0)), ("zz", (0, 0, 2)), ("xy", (1, 1, 0)), ("xz", (1, 0, 1)),
            ("yz", (0, 1, 1)))


def differentiated(coef: dict, orders) -> dict:
    """Coefficients of the partial derivative of p (orders per variable)."""
    out = {}
    for m, c in coef.items():
        if all(e >= k for e, k in zip(m, orders)):
            factor = math.prod(math.perm(e, k) for e, k in zip(m, orders))
            out[tuple(e - k for e, k in zip(m, orders))] = c * factor
    return {m: c for m, c in out.items() if c}


def slots(e) -> list:
    """The place of each |e_c| in the descending sort, ties by axis (box_quintic.h)."""
    a = [abs(v) for v in e]
    return [(a[1] > a[0]) + (a[2] > a[0]), (a[0] >= a[1]) + (a[2] > a[1]),
            (a[0] >= a[2]) + (a[1] >= a[2])]


def weight_gradient(polys, point, d) -> list:
    """d w / d d_c of one table point, the kernels' way: w = M8(sorted |q - d|), so
    d w / d d_c = -sign(q_c - d_c) (dM8/de at the place of c)."""
    piece, _, q = point
    e = [q[c] - d[c] for c in range(3)]
    u, place = sorted_abs(e), slots(e)
    grad = [evaluate(differentiated(polys[piece][0], o), u) for _, o in PARTIALS[:3]]
    return [-(1 if e[c] >= 0 else -1) * grad[place[c]] for c in range(3)]


def canonical_samples() -> list:
    """40 exact points of the canonical region 1/2 >= x >= y >= z >= 0 (the checks' default)."""
    return [sorted_abs((F(1 + (i * 7) % 19, 40), F(1 + (i * 5) % 13, 40), F(1 + i % 7, 40)))
            for i in range(40)]


def check_derivatives(polys, points, ds=None):
    """At each d of ds (default: canonical_samples()) the weights' derivatives sum to 0 and
    their first moments are the identity."""
    for d in ds or canonical_samples():
        grads = [weight_gradient(polys, p, d) for p in points]
        for c in range(3):
            assert sum(g[c] for g in grads) == 0, f"weight derivatives do not sum to 0 at {d}"
            for c2 in range(3):
                moment = sum(p[2][c2] * g[c] for p, g in zip(points, grads))
                assert moment == (c == c2), f"first moments of derivatives fail at {d}"


def check_partition_of_unity(polys, points, ds=None):
    """At each d of ds (default: canonical_samples()) the weights sum to 1."""
    for d in ds or canonical_samples():
        total = F(0)
        for piece, _, q in points:
            total += evaluate(polys[piece][0], sorted_abs(q[c] - d[c] for c in range(3)))
        assert total == 1, f"partition of unity fails at {d}: {total}"


def at_vertex(polys, p) -> F:
    """The spline at a mesh vertex p (sorted, non-negative): 0 unless p is a vertex of one
    of the wedge's cells."""
    return next((evaluate(c, p) for c, cells, _ in polys
                 if any(p in verts for _, verts in cells)), F(0))


def weight(polys, point, d) -> F:
    piece, _, q = point
    return evaluate(polys[piece][0], sorted_abs(q[c] - d[c] for c in range(3)))


def check_no_bilinear_faces(polys, points, ds=None) -> int:
    """No 2 x 2 face of one sub-lattice's points has weights w00 w11 = w01 w10 throughout the
    canonical region (then one bilinear fetch could take four): each defect is nonzero at
    some d of ds (points of the region). Returns how many faces there are."""
    where = {(p[1], p[2]): n for n, p in enumerate(points)}
    ds = ds or [(F(2, 5), F(1, 4), F(1, 10)), (F(9, 20), F(1, 3), F(1, 7))]
    faces = 0
    for lattice, q in where:
        for a, b in itertools.combinations(range(3), 2):
            corner = [tuple(q[c] + u * (c == a) + v * (c == b) for c in range(3))
                      for u in (0, 1) for v in (0, 1)]
            if all((lattice, c) in where for c in corner):
                faces += 1
                w = [[weight(polys, points[where[(lattice, c)]], d) for c in corner] for d in ds]
                assert any(x[0] * x[3] != x[1] * x[2] for x in w), f"bilinear face at {q}"
    return faces


def pairs(points, lattice, perfect: bool = True) -> list:
    """A perfect matching of the sub-lattice's points into neighbours along an axis, each
    pair (j0, j1) with q[j1] - q[j0] a positive unit vector (augmenting paths); with
    perfect=False a maximum one (the points left out are in no pair)."""
    idx = [j for j, p in enumerate(points) if p[1] == lattice]
    pos = {points[j][2]: j for j in idx}

    def neighbours(j):
        q = points[j][2]
        for c in range(3):
            for s in (-1, 1):
                n = tuple(q[k] + s * (k == c) for k in range(3))
                if n in pos:
                    yield pos[n]

    mate: dict = {}

    def augment(j, seen):
        for n in neighbours(j):
            if n not in seen:
                seen.add(n)
                if n not in mate or augment(mate[n], seen):
                    mate[n], mate[j] = j, n
                    return True
        return False

    for j in idx:
        if j not in mate:
            assert augment(j, {j}) or not perfect, "no perfect matching"
    out = []
    for j in idx:
        n = mate.get(j, j)
        if j < n:
            lo, hi = sorted((j, n), key=lambda m: points[m][2])
            out.append((lo, hi))
    return out


def c_float(v: F) -> str:
    """The shortest float literal that rounds to the float32 nearest v."""
    s = str(np.float32(v))
    return (s if "." in s or "e" in s else s + ".0") + "f"


def horner(coef: dict, names=("u.x", "u.y", "u.z")) -> str:
    """Horner in the first variable: sum_a x^a Q_a(y, z), zero Q_a skipped correctly."""
    if len(names) == 0:
        return c_float(coef.get((), F(0)))
    var, rest = names[0], names[1:]
    by_power: dict = {}
    for m, c in coef.items():
        by_power.setdefault(m[0], {})[m[1:]] = c
    expr = None
    for power in range(max(by_power), -1, -1):
        term = horner(by_power[power], rest) if power in by_power else None
        if expr is None:
            expr = term
        elif term is None:
            expr = f"{var} * ({expr})"
        else:
            expr = f"{term} + {var} * ({expr})"
    return expr


def piece_lines(polys, points, spline: str) -> list[str]:
    """Each piece's polynomial, its nine partial derivatives and its origin, as C: spline_<k>,
    spline_<k>_x .. _yz, spline_origin_<k>."""
    lines = []
    for k, (coef, cells, origin) in enumerate(polys):
        local = shifted(coef, origin)
        count = sum(1 for p in points if p[0] == k)
        lines.append(f"/* piece {k}: origin ({', '.join(map(str, origin))}); cells:")
        for _, verts in cells:
            lines.append(" *   " + " ".join("(" + ", ".join(map(str, v)) + ")" for v in verts))
        lines.append(f" * {len(local)} terms; weights {count} lattice points. */")
        lines.append(f"inline float {spline}_{k}(float3 u) {{")
        lines.append(f"    return {horner(local)};")
        lines.append("}")
        for name, orders in PARTIALS:
            part = differentiated(local, orders)
            lines.append(f"inline float {spline}_{k}_{name}(float3 u) {{ "
                         f"return {horner(part) if part else c_float(F(0))}; }}")
        lines.append(f"__constant float3 {spline}_origin_{k} = "
                     f"(float3)({', '.join(c_float(c) for c in origin)});")
        lines.append("")
    return lines


def table_lines(points, table: str, count: str | None) -> list[str]:
    """The point table as C: `count` (a #define, unless None) float4s (q, coset), in order."""
    lines = [f"#define {count} {len(points)}"] if count else []
    lines.append(f"__constant float4 {table}[{len(points)}] = {{")
    for k, lattice, q in points:
        lines.append(f"    (float4)({', '.join(c_float(c) for c in q)}, {lattice}.0f),"
                     f"  /* piece {k} */")
    return lines + ["};"]


def pieces_macro_lines(polys, points, macro: str, used_by: str = "") -> list[str]:
    """The X-macro over the pieces, X(k, first, end) in table order, with its comment."""
    first, entries = 0, []
    for k in range(len(polys)):
        end = first + sum(1 for p in points if p[0] == k)
        entries.append(f"X({k}, {first}, {end})")
        first = end
    return ["",
            "/* The pieces in table order: X(k, first, end) for the points first..end - 1 whose",
            f" * weight is piece k's{used_by}. */", f"#define {macro}(X) \\",
            "    " + " ".join(entries)]


def write_or_check(path: Path, text: str, check: bool) -> bool | None:
    """With `check`: whether the committed file equals `text` (printed). Else write it."""
    if not check:
        path.write_text(text)
        return None
    same = path.read_text() == text
    print("up to date" if same else f"{path} differs from the derivation")
    return same


def header(polys, points, a_pairs, b_pairs) -> str:
    lines = [
        "/* bcl: the quintic BCC box spline M8 = 2 (M4 * M4) as piecewise polynomials, and the",
        " * lattice points it weights. GENERATED by tools/derive_box_quintic.py (exact rational",
        " * derivation, see its docstring): do not edit, rerun it.",
        " *",
        " * bcl_m8_<k>(u): M8 at e = bcl_m8_origin_<k> + u, for e = sorted |e| (e.x >= e.y >= e.z)",
        " * in the piece's cells (listed by their vertices); bcl_m8_<k>_x .. _yz(u) its first and",
        " * second partial derivatives in e. bcl_quintic_q[j]: the lattice points",
        " * whose M8 reaches the canonical region 1/2 >= d.x >= d.y >= d.z >= 0 (offsets from the",
        " * a point round(r) in the canonical frame, a-index units; w = 0 for a, 1 for b), grouped",
        " * by the piece that gives their weight M8(q - d) (bcl_quintic_weights).",
        " * bcl_quintic_pairs_a / _b: the points of each sub-lattice as pairs one lattice edge",
        " * apart, (j0, j1) with q[j1] - q[j0] a positive unit vector. */",
        "#ifndef BCL_BOX_QUINTIC_PIECES_H",
        "#define BCL_BOX_QUINTIC_PIECES_H",
        "",
    ]
    lines += piece_lines(polys, points, "bcl_m8")
    lines += table_lines(points, "bcl_quintic_q", "BCL_QUINTIC_POINTS")
    for name, pr in (("a", a_pairs), ("b", b_pairs)):
        body = ", ".join(f"(int2)({j0}, {j1})" for j0, j1 in pr)
        lines.append(f"__constant int2 bcl_quintic_pairs_{name}[{len(pr)}] = {{{body}}};")
    lines += pieces_macro_lines(polys, points, "BCL_QUINTIC_PIECES",
                                " (box_quintic.h: bcl_quintic_weights)")
    lines += ["#endif", ""]
    return "\n".join(wrap(line) for line in lines)


def wrap(line: str, width: int = 100) -> str:
    """Break long generated expressions after ' + ' so the header stays readable."""
    if len(line) <= width:
        return line
    out, cur = [], ""
    for part in line.split(" + "):
        piece = part if not cur else " + " + part
        if len(cur) + len(piece) > width and cur:
            out.append(cur)
            cur = "        + " + part
        else:
            cur += piece
    out.append(cur)
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed header")
    args = ap.parse_args(argv)
    polys, points = derive()
    check_partition_of_unity(polys, points)
    check_derivatives(polys, points)
    # the lattice samples: 2/5 at the centre, 1/20 at b neighbours, 1/30 at a neighbours
    for p, want in (((0, 0, 0), F(2, 5)), ((HALF,) * 3, F(1, 20)), ((1, 0, 0), F(1, 30)),
                    ((1, 1, 0), 0), ((2, 0, 0), 0), ((3 * HALF, HALF, HALF), 0)):
        got = at_vertex(polys, p)
        assert got == want, (p, got, want)
    faces = check_no_bilinear_faces(polys, points)
    a_pairs, b_pairs = pairs(points, 0), pairs(points, 1)
    text = header(polys, points, a_pairs, b_pairs)
    same = write_or_check(HEADER, text, args.check)
    if same is not None:
        return 0 if same else 1
    print(f"wrote {HEADER}: {len(polys)} polynomials, {len(points)} points, "
          f"{len(a_pairs)} + {len(b_pairs)} pairs; none of {faces} faces bilinear")
    return 0


if __name__ == "__main__":
    sys.exit(main())

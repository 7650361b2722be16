#!/usr/bin/env python3
"""Derive the 6-direction cubic FCC box spline's piecewise polynomials and write
cl/filters/fcc_box6_pieces.h (the filter fcc-box6 includes it).

M6 is the box spline of the six FCC nearest-neighbour directions (1, +-1, 0), (1, 0, +-1),
(0, 1, +-1) times h/2 (Kim, Entezari & Peters 2008; FastSpline's fcc_6dir), centred and
normalised to a partition of unity on the FCC lattice (density 4 per h^3 in cube units h = 1:
M6 = M_Xi(x + c) / 4, int M_Xi = 1, c = (1, 1/2, 0) the centre of M_Xi's support). Degree
6 - 3 = 3; C1 (removing three directions, the fewest, can leave three in a plane:
(1, 1, 0), (1, 0, -1), (0, 1, 1) / 2 span x - y + z = 0).

Everything is exact (fractions):
1. M_Xi(x) by de Boor's recurrence for any direction set (derive_box7.box_spline).
2. Knot planes: spanned by two directions (normals the axes and the four body diagonals),
   through centred sums of the others: x_i in Z/2 and +-x +- y +- z in Z + 1/2. M6 is one
   cubic on each cell of that mesh; by its 48 symmetries only the wedge x >= y >= z >= 0
   matters. Each cell is fitted from exact values at 20 points and checked at 8 more.
3. Support: the zonotope sum of the six centred segments, the truncated octahedron
   |x_i| <= 1, |x| + |y| + |z| <= 3/2; its volume is the sum of |det| over the direction
   triples, 4.
4. The fundamental region under the 48 cube symmetries and the FCC translations: d = r - p
   for p the FCC point nearest r, sorted |d|: W = {x >= y >= z >= 0, x + y <= 1/2} (the
   Voronoi cell's wedge, volume 1/4 / 48). The knot plane x + y + z = 1/2 cuts it into two
   cells, A (x + y + z < 1/2) and B; every cell of the mesh in W is smaller than W (A is
   1/288, W 1/192), so no choice of region is one cell, and two tables are the fewest.
   Each has 16 points: the support's faces lie on knot planes, so the count is constant on
   every cell, the same on all cells by symmetry and translation, hence its average,
   volume x density = 4 x 4. Both tables are enumerated (checked constant near every corner
   of their cell) and checked to have 16.
5. Checked exactly: the lattice samples (centre 1/2, the 12 nearest neighbours 1/24, 0 at
   the 6 second ones (on the support's square faces) and beyond), the 48 symmetries, the
   partition of unity and the derivative pieces' sums and first moments at points of A and
   of B (derive_box_quintic's checks).
6. Fetches: in each table the 16 points fall into 4 classes by coset (q mod Z^3, the same
   in every frame), 4 per coset. A linear fetch covers two non-negative weights on one cube
   edge; no 2 x 2 face of one coset's points has bilinear weights on its cell (checked), and
   a fetch's nonzero weights form a box, so none covers more than two of the points: a
   cell's fewest fetches are, per coset, a maximum matching of its points into pairs one
   edge apart plus the points it leaves out. In B every coset's four points are a star (one
   point and its three neighbours along the axes: one pair at most), 4 x 3 = 12; in A coset
   0 is a star and the others squares (two pairs), 3 + 3 x 2 = 9. One kernel for both cells
   spends B's 12 (a count per cell would compile the fetches twice and break the filter's
   one fetch count): each table is written in fetch order, per coset one pair (points
   4c, 4c + 1, q[4c + 1] - q[4c] a positive unit vector) and two single samples.

Run from the repository root: `python tools/derive_fcc6.py` rewrites the header, `--check`
exits 1 if the committed header differs from what it would write.
"""
from __future__ import annotations

import argparse
import itertools
import sys
from fractions import Fraction as F
from pathlib import Path

from derive_box7 import box_spline, check_symmetry
from derive_box_quintic import (
    at_vertex,
    check_derivatives,
    check_no_bilinear_faces,
    check_partition_of_unity,
    det3,
    fit_pieces,
    inside,
    pairs,
    piece_lines,
    point_table,
    table_lines,
    wrap,
    write_or_check,
)

HEADER = Path(__file__).resolve().parent.parent / "cl" / "filters" / "fcc_box6_pieces.h"

HALF, QUARTER = F(1, 2), F(1, 4)
DIRECTIONS = tuple(tuple(HALF * c for c in d) for d in (
    (1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1), (0, 1, 1), (0, 1, -1)))
CENTRE = tuple(sum(d[c] for d in DIRECTIONS) / 2 for c in range(3))      # (1, 1/2, 0)
COSETS = ((F(0), F(0), F(0)), (F(0), HALF, HALF), (HALF, F(0), HALF), (HALF, HALF, F(0)))
# The knot planes n . x in Z: 2 x_i, and 2 (+-x +- y +- z) (which holds the planes in Z + 1/2).
NORMALS = ((2, 0, 0), (0, 2, 0), (0, 0, 2), (2, 2, 2), (2, 2, -2), (2, -2, 2), (2, -2, -2))
MONOMIALS = [(a, b, c) for a in range(4) for b in range(4 - a) for c in range(4 - a - b)]
POINTS = 16
DENSITY = 4

box = box_spline(DIRECTIONS)

# The fundamental region's two cells (vertices, sorted coordinates).
REGIONS = {
    "a": ((F(0), F(0), F(0)), (HALF, F(0), F(0)), (QUARTER, QUARTER, F(0)),
          (F(1, 6), F(1, 6), F(1, 6))),
    "b": ((HALF, F(0), F(0)), (QUARTER, QUARTER, F(0)), (QUARTER, QUARTER, QUARTER),
          (F(1, 6), F(1, 6), F(1, 6))),
}


def m6(x) -> F:
    return box((1,) * 6, tuple(F(v) + c for v, c in zip(x, CENTRE))) / DENSITY


def in_support(e) -> bool:
    """e (sorted, non-negative) inside M6's support (open)."""
    return e[0] < 1 and e[0] + e[1] + e[2] < F(3, 2)


def support_volume() -> F:
    """The zonotope's volume: sum of |det| over triples of the directions."""
    return sum(abs(det3(t)) for t in itertools.combinations(DIRECTIONS, 3))


# M6 at the lattice points (up to symmetry): checked against the pieces. The 12 nearest
# neighbours carry what the centre leaves, and M6's second moment along x, sum_i xi_x^2 / 12
# = 4 (1/4) / 12 = 1/12, is the lattice's (its Fourier transform vanishes to third order at
# the dual lattice's other points), 8 of the 12 at x^2 = 1/4: 2 w = 1/12.
LATTICE_SAMPLES = (((0, 0, 0), HALF), ((HALF, HALF, 0), F(1, 24)), ((1, 0, 0), F(0)),
                   ((1, HALF, HALF), F(0)), ((1, 1, 0), F(0)), ((F(3, 2), HALF, 0), F(0)))


def region_samples(region: str, n: int = 24) -> list:
    """n exact generic points inside cell `region` of the fundamental region."""
    return [inside(REGIONS[region], i) for i in range(n)]


def region_table(polys, region: str) -> list:
    """The (piece, coset, q) of the points whose M6 reaches the cell, the same near each of
    its corners and at its centre."""
    verts = REGIONS[region]
    points = point_table(polys, inside(verts, 0), NORMALS, in_support, COSETS)
    for corner in verts:       # 1/50 of the way from the corner to the cell's centroid
        centroid = [sum(v[c] for v in verts) / 4 for c in range(3)]
        d = tuple(corner[c] + (centroid[c] - corner[c]) / 50 for c in range(3))
        assert point_table(polys, d, NORMALS, in_support, COSETS) == points, \
            f"cell {region} has two tables"
    return points


def fetch_order(points) -> tuple[list, int]:
    """The table in fetch order, and the fewest fetches its cell allows. Per coset (q mod
    Z^3, the same in every frame), 4 points each: a maximum matching of them into pairs one
    cube edge apart is the fewest fetches (pairs + the points left out: no fetch covers more
    than one edge); the order puts one pair first (q[1] - q[0] a positive unit vector),
    then the other two, so every coset of every cell is one pair and two single samples."""
    out, fewest = [], 0
    for coset in range(len(COSETS)):
        members = [j for j, p in enumerate(points) if p[1] == coset]
        matched = pairs(points, coset, perfect=False)
        assert len(members) == 4 and matched, (coset, len(members))
        fewest += len(members) - len(matched)
        first = matched[0]
        out += [points[j] for j in first] + [points[j] for j in members if j not in first]
    assert sorted(out) == sorted(points)
    return out, fewest


def points_macro_lines(points, macro: str) -> list[str]:
    """The X-macro over the table, X(k, first, end) for each run of points of piece k."""
    entries, first = [], 0
    for j in range(1, len(points) + 1):
        if j == len(points) or points[j][0] != points[first][0]:
            entries.append(f"X({points[first][0]}, {first}, {j})")
            first = j
    return ["", f"/* {macro}(X): X(k, first, end) for table points first..end - 1,",
            " * whose weight is piece k's. */", f"#define {macro}(X) \\",
            "    " + " ".join(entries)]


def header(polys, tables) -> str:
    lines = [
        "/* bcl: the 6-direction cubic FCC box spline M6 (the six nearest-neighbour directions)",
        " * as piecewise polynomials, and the lattice points it weights. GENERATED by",
        " * tools/derive_fcc6.py (exact rational derivation, see its docstring): do not edit,",
        " * rerun it.",
        " *",
        " * bcl_fcc6_<k>(u): M6 at e = bcl_fcc6_origin_<k> + u, for e = sorted |e| (e.x >= e.y",
        " * >= e.z) in the piece's cells (listed by their vertices); bcl_fcc6_<k>_x .. _yz(u) its",
        " * first and second partial derivatives in e (M6 is C1: the second ones are the piece's",
        " * own). bcl_fcc6_q_a / _b: the 16 lattice points whose M6 reaches cell A (d.x + d.y +",
        " * d.z < 1/2) / B of the fundamental region x >= y >= z >= 0, x + y <= 1/2 (offsets from",
        " * the nearest FCC point in the canonical frame, cube units; w: the coset class of the",
        " * offset), in fetch order: coset class c's points are 4c..4c + 3, 4c and 4c + 1 one",
        " * cube edge apart (q[4c + 1] - q[4c] a positive unit vector). BCL_FCC6_POINTS_A / _B(X):",
        " * X(k, first, end) over each table's runs of points of piece k. */",
        "#ifndef BCL_FCC_BOX6_PIECES_H",
        "#define BCL_FCC_BOX6_PIECES_H",
        "",
    ]
    lines += piece_lines(polys, tables["a"] + tables["b"], "bcl_fcc6")
    lines.append(f"#define BCL_FCC6_POINTS {POINTS}")
    for region, points in tables.items():
        lines += table_lines(points, f"bcl_fcc6_q_{region}", None)
        lines += points_macro_lines(points, f"BCL_FCC6_POINTS_{region.upper()}")
        lines.append("")
    lines += ["#endif", ""]
    return "\n".join(wrap(line) for line in lines)


def check_lattice_samples(polys):
    """The pieces at the lattice points equal LATTICE_SAMPLES, and they sum to 1 (the
    partition of unity at a lattice point: the centre and its 12 nearest neighbours)."""
    for p, want in LATTICE_SAMPLES:
        assert at_vertex(polys, p) == want, (p, at_vertex(polys, p), want)
    assert LATTICE_SAMPLES[0][1] + 12 * LATTICE_SAMPLES[1][1] == 1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed header")
    args = ap.parse_args(argv)
    assert support_volume() == 4
    check_symmetry(m6)
    polys = fit_pieces(m6, MONOMIALS, NORMALS, in_support, reach=1)
    check_lattice_samples(polys)
    tables, fewest, faces = {}, {}, 0
    for region in REGIONS:
        points = region_table(polys, region)
        assert len(points) == POINTS == DENSITY * support_volume(), (region, len(points))
        ds = region_samples(region)
        check_partition_of_unity(polys, points, ds)
        check_derivatives(polys, points, ds)
        faces += check_no_bilinear_faces(polys, points, ds[:4])
        tables[region], fewest[region] = fetch_order(points)
    assert fewest == {"a": 9, "b": 12}, fewest
    text = header(polys, tables)
    same = write_or_check(HEADER, text, args.check)
    if same is not None:
        return 0 if same else 1
    print(f"wrote {HEADER}: {len(polys)} polynomials, {POINTS} points in each of "
          f"{len(tables)} cells; fewest fetches {fewest}; none of {faces} faces bilinear")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Derive the 7-direction quartic BCC box spline's piecewise polynomials and write
cl/filters/box_quartic7_pieces.h (the filter box-quartic7 includes it).

M7 is the box spline of the seven directions of the BCC lattice's two shortest vector
families: the four nearest-neighbour directions (+-1, +-1, +-1)/2 (up to sign) and the three
axes (the filter of the GLSL renderer bcc7; Kim & Peters' box spline compendium,
arXiv 2304.04799, surveys it), centred and normalised to a partition of unity on the
BCC lattice (density 2 per unit volume in a-index units: M7 = M_Xi(x + c) / 2, int M_Xi = 1,
c = (1/2, 1/2, 1/2) the centre of M_Xi's support). Degree 7 - 3 = 4; C2 (removing four
directions, at the fewest, leaves three in a plane: e.g. e3, (1, 1, 1)/2, (1, 1, -1)/2).

Everything is exact (fractions):
1. M_Xi(x) by de Boor's recurrence with multiplicities (derive_box_quintic.box, generalised
   to any direction set: box_spline(directions), which tools/derive_fcc6.py shares): at
   generic points a direction set that does not span R^3 is 0, and
   three distinct directions are a product of univariate B-splines.
2. Knot planes: spanned by two of the directions, through centred sums of the others: the
   planes x_i +- x_j in Z and x_i in Z/2. M7 is one quartic on each cell of that mesh; by its
   48 symmetries only the cells in the wedge x >= y >= z >= 0 matter. Each is fitted from
   exact values at 35 points and checked exactly at 8 more (derive_box_quintic.derive).
3. Support: the zonotope sum of the seven centred segments, |x_i| <= 3/2 and
   |x_i| + |x_j| <= 2; its volume is the sum of |det| over the direction triples, 15.
4. The canonical region 1/2 >= x >= y >= z >= 0 (bcl_tetrahedron_at) is one cell of that
   mesh, so the lattice points whose M7 reaches it are one fixed set. Their number is 30:
   the support's faces lie on knot planes, so the count is constant on every cell, the same
   on all cells by symmetry and translation (their images tile space), and so equal to its
   average, volume x density = 15 x 2. The table is enumerated and checked to have 30.
5. Checked exactly: the lattice samples (centre 3/8, the 8 nearest (other sub-lattice)
   neighbours 1/16, the 6 second 1/48, 0 beyond: each sub-lattice's sum is 1/2, so the
   checkerboard a = +1, b = -1 reconstructs to 0 and there is no interpolating prefilter),
   the 48 symmetries, the partition of unity at random d, and the derivative pieces' sums
   and first moments (derive_box_quintic.check_derivatives: 0 and the identity).

Run from the repository root: `python tools/derive_box7.py` rewrites the header, `--check`
exits 1 if the committed header differs from what it would write.
"""
from __future__ import annotations

import argparse
import itertools
import sys
from fractions import Fraction as F
from functools import cache
from pathlib import Path

from derive_box_quintic import (
    XI,
    at_vertex,
    bspline,
    check_derivatives,
    check_partition_of_unity,
    coordinates,
    derive,
    det3,
    piece_lines,
    pieces_macro_lines,
    table_lines,
    wrap,
    write_or_check,
)

HEADER = Path(__file__).resolve().parent.parent / "cl" / "filters" / "box_quartic7_pieces.h"

HALF = F(1, 2)
DIRECTIONS = XI + ((F(1), F(0), F(0)), (F(0), F(1), F(0)), (F(0), F(0), F(1)))
CENTRE = tuple(sum(d[c] for d in DIRECTIONS) / 2 for c in range(3))      # (1/2, 1/2, 1/2)
# The knot planes n . x in Z: x_i +- x_j, and 2 x_i (x_i in Z/2).
NORMALS = ((1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1), (0, 1, 1), (0, 1, -1),
           (2, 0, 0), (0, 2, 0), (0, 0, 2))
MONOMIALS = [(a, b, c) for a in range(5) for b in range(5 - a) for c in range(5 - a - b)]
POINTS = 30


def box_spline(directions):
    """box(counts, x): the box spline of `directions` with multiplicities `counts`, at a
    generic point x, by de Boor's recurrence (exact, cached)."""
    @cache
    def basis_of(present: tuple) -> tuple | None:
        """The first three of `present` (direction indices) that span R^3, or None."""
        return next((t for t in itertools.combinations(present, 3)
                     if det3([directions[i] for i in t])), None)

    @cache
    def box(counts: tuple, x: tuple) -> F:
        present = tuple(i for i, m in enumerate(counts) if m)
        basis = basis_of(present)
        if basis is None:
            return F(0)                 # a distribution on a plane: 0 off it
        if len(present) == 3:
            c, d = coordinates([directions[i] for i in basis], x)
            value = 1 / d
            for ci, i in zip(c, basis):
                value *= bspline(counts[i], ci)
            return value
        t = [F(0)] * len(counts)
        for ti, i in zip(coordinates([directions[i] for i in basis], x)[0], basis):
            t[i] = ti
        total = F(0)
        for i in present:
            sub = tuple(m - (k == i) for k, m in enumerate(counts))
            if t[i]:
                total += t[i] * box(sub, x)
            if counts[i] - t[i]:
                total += (counts[i] - t[i]) * box(sub, tuple(x[k] - directions[i][k]
                                                               for k in range(3)))
        return total / (sum(counts) - 3)

    return box


box = box_spline(DIRECTIONS)


def m7(x) -> F:
    return box((1,) * 7, tuple(F(v) + c for v, c in zip(x, CENTRE))) / 2


def in_support(e) -> bool:
    """e (sorted, non-negative) inside M7's support (open)."""
    return e[0] < F(3, 2) and e[0] + e[1] < 2


def support_volume() -> F:
    """The zonotope's volume: sum of |det| over triples of the directions."""
    return sum(abs(det3(t)) for t in itertools.combinations(DIRECTIONS, 3))


# M7 at the lattice points (a-index units, up to symmetry), exact: checked against the pieces.
LATTICE_SAMPLES = (((0, 0, 0), F(3, 8)), ((HALF, HALF, HALF), F(1, 16)), ((1, 0, 0), F(1, 48)),
                   ((1, 1, 0), F(0)), ((1, 1, 1), F(0)), ((F(3, 2), HALF, HALF), F(0)),
                   ((2, 0, 0), F(0)))
SHELLS = (1, 8, 6)              # how many lattice points each of the nonzero samples has


def header(polys, points) -> str:
    lines = [
        "/* bcl: the 7-direction quartic BCC box spline M7 (the four nearest-neighbour",
        " * directions and the three axes) as piecewise polynomials, and the lattice points it",
        " * weights. GENERATED by tools/derive_box7.py (exact rational derivation, see its",
        " * docstring): do not edit, rerun it.",
        " *",
        " * bcl_m7_<k>(u): M7 at e = bcl_m7_origin_<k> + u, for e = sorted |e| (e.x >= e.y >= e.z)",
        " * in the piece's cells (listed by their vertices); bcl_m7_<k>_x .. _yz(u) its first and",
        " * second partial derivatives in e. bcl_box7_q[j]: the 30 lattice points whose M7",
        " * reaches the canonical region 1/2 >= d.x >= d.y >= d.z >= 0 (offsets from the a point",
        " * round(r) in the canonical frame, a-index units; w = 0 for a, 1 for b), grouped by the",
        " * piece that gives their weight M7(q - d). */",
        "#ifndef BCL_BOX_QUARTIC7_PIECES_H",
        "#define BCL_BOX_QUARTIC7_PIECES_H",
        "",
    ]
    lines += piece_lines(polys, points, "bcl_m7")
    lines += table_lines(points, "bcl_box7_q", "BCL_BOX7_POINTS")
    lines += pieces_macro_lines(polys, points, "BCL_BOX7_PIECES")
    lines += ["#endif", ""]
    return "\n".join(wrap(line) for line in lines)


def check_lattice_samples(polys):
    """The pieces at the lattice points equal LATTICE_SAMPLES, the shells sum to 1 (the
    partition of unity at a lattice point), and the a and b shells to 1/2 each: the
    checkerboard a = +1, b = -1 reconstructs to 0 (no interpolating prefilter)."""
    for p, want in LATTICE_SAMPLES:
        got = at_vertex(polys, p)
        assert got == want, (p, got, want)
    same, other = [SHELLS[0] * LATTICE_SAMPLES[0][1] + SHELLS[2] * LATTICE_SAMPLES[2][1],
                   SHELLS[1] * LATTICE_SAMPLES[1][1]]
    assert same == other == HALF


def check_symmetry(spline=m7):
    """The spline has the cube's 48 symmetries: at a generic point, every signed permutation."""
    x = (F(3, 17), F(-5, 23), F(7, 29))
    want = spline(x)
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            assert spline(tuple(s * x[p] for s, p in zip(signs, perm))) == want, (perm, signs)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed header")
    args = ap.parse_args(argv)
    assert support_volume() == 15
    check_symmetry()
    polys, points = derive(m7, MONOMIALS, NORMALS, in_support)
    assert len(points) == POINTS == 2 * support_volume(), len(points)
    check_lattice_samples(polys)
    check_partition_of_unity(polys, points)
    check_derivatives(polys, points)
    text = header(polys, points)
    same = write_or_check(HEADER, text, args.check)
    if same is not None:
        return 0 if same else 1
    counts = [sum(1 for p in points if p[1] == s) for s in (0, 1)]
    print(f"wrote {HEADER}: {len(polys)} polynomials, {len(points)} points "
          f"({counts[0]} a, {counts[1]} b)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

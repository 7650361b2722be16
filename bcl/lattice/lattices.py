"""The lattices as data: each one is the union of cosets of one cubic lattice of spacing h.

Coset s's sample `[k, j, i]` sits at world `origin + h * ((i, j, k) + offsets[s])`, offsets
in units of h, (x, y, z). Volumes, uploads and the kernels' coset table (`c_defines`) read
these entries, so no other module spells out a lattice's shifts; a new lattice of this kind
is one entry here (plus its filters).
"""
from __future__ import annotations

from dataclasses import dataclass

Offset = tuple[float, float, float]


@dataclass(frozen=True)
class Lattice:
    """One lattice: its cosets' offsets (units of h, (x, y, z)) and names."""

    name: str                    # "cc", "bcc", "fcc": `Volume.lattice`, `Filter.lattice`
    title: str                   # for people: "body-centred cubic"
    volume: str                  # the public class of its volumes, for messages
    offsets: tuple[Offset, ...]  # coset s's shift from the cube lattice, in units of h
    coset_names: tuple[str, ...]  # each coset's argument name in the volume's constructor

    @property
    def cosets(self) -> int:
        """How many cosets (interleaved cubic lattices of one shape) a volume holds."""
        return len(self.offsets)

    def c_defines(self) -> tuple[str, ...]:
        """Build defines that give the kernels this lattice's coset table: BCL_COSETS, the
        count, and BCL_COSET_OFFSETS, the offsets as a C initializer (x, y, z per coset),
        which cl/common.h turns into `bcl_coset_offsets` for the storages' coset fetches."""
        table = ",".join(f"{float(v)!r}f" for offset in self.offsets for v in offset)
        return (f"BCL_COSETS={self.cosets}", f"BCL_COSET_OFFSETS={table}")


_HALF = 0.5   # exact in binary: every offset below is a multiple of h / 2

LATTICES: dict[str, Lattice] = {lat.name: lat for lat in (
    Lattice("cc", "cubic", "bcl.CCVolume", ((0.0, 0.0, 0.0),), ("data",)),
    Lattice("bcc", "body-centred cubic", "bcl.BCCVolume",
            ((0.0, 0.0, 0.0), (_HALF, _HALF, _HALF)), ("a", "b")),
    Lattice("fcc", "face-centred cubic", "bcl.FCCVolume",
            ((0.0, 0.0, 0.0), (0.0, _HALF, _HALF), (_HALF, 0.0, _HALF), (_HALF, _HALF, 0.0)),
            ("c0", "c1", "c2", "c3")),
)}


def get_lattice(name: str) -> Lattice:
    """The lattice `name` names, or a ValueError listing the known ones."""
    if name not in LATTICES:
        raise ValueError(f"unknown lattice {name!r}; known lattices: {', '.join(LATTICES)}")
    return LATTICES[name]

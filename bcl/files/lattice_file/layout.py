"""The layout of a lattice volume file: a zarr (v3) group, self-describing, chunked,
readable without bcl.

Layout of `volume.bcc.zarr/` (version 2; docs/conversion.md has both versions):
- group attribute `bcl`: {"format": "bcl-volume", "version": 2, "lattice": "bcc" | "cc" | "fcc",
  "shape": [nz, ny, nx], "spacing": [hx, hy, hz], "origin": [x, y, z], "unit": ... or null,
  "dtype": "float32", "convention": ..., "source": {...}, "signal": {...} or null,
  "content", "coefficients_for", "checksums", "generation" (random, new at every write),
  "statistics" (value range, percentiles and default iso of `a`, bcl.lattice.statistics;
  optional, computed on load where absent), "modality" ("ct", "mr", "other"; optional),
  where the scan's orientation is known "space":
  "LPS" | "RAS" | "unknown" and "direction": [[...], [...], [...]] (the original direction
  matrix, rows; already applied to the arrays), and whatever keys later bcl versions add}
  (`attributes.py`);
- one group per sub-lattice (coset) of the lattice, `COSETS`: `a` and `b` for a BCC volume,
  `a` for a CC one, `c0` .. `c3` for an FCC one (each at its offset from bcl.LATTICES);
  each an OME-NGFF 0.5 image (`ngff.py`) whose dataset `0` is a float32
  array (nz, ny, nx), chunks of at most 64^3, Blosc zstd; with `"levels": n` > 1 in the
  attribute (a pyramid, bcl/conversion/pyramid.py), datasets `1` .. `n - 1` hold the coarser
  levels, level k again a BCC lattice: spacing * 2^k, the same origin, shape halved (rounded
  down) k times; `b` of level k half its spacing on.
Version 1 (still read) had the arrays themselves at `a` and `b`, without NGFF metadata.
`a[k, j, i]` is the sample at `origin + spacing * (i, j, k)`, `b[k, j, i]` at
`origin + spacing * (i + 1/2, j + 1/2, k + 1/2)`; the NGFF translation of `b` says the same.

Integrity (docs/reliability.md): bcl writes every chunk, including chunks that are all 0
(zarr skips those by default), so a missing chunk file means a damaged file, never zeros;
`save` also records each sub-lattice's CRC-32 (of its float32 little-endian C-order bytes) in
`bcl["checksums"]`, keyed "a" and "b" in both versions (a coarser level k: "a/k", "b/k").
`open_file` checks the attribute against the arrays (lattice, shape, dtype, chunking, each
level's) and, in version 2, against each NGFF image's scale and translation per level;
`load` also checks that every chunk file exists, that every chunk decodes, and the
checksums where recorded, and names what is wrong in one ValueError; a file replaced while
`load` reads it (a new folder renamed onto its name) is read again (`reread_if_replaced`).
"""
from __future__ import annotations

from collections.abc import Sequence

from ...lattice.lattices import LATTICES
from ...lattice.levels import level_spacing

FORMAT = "bcl-volume"
VERSION = 2          # the version `save` writes; `load` reads 1 and 2
CHUNK = 64
CONVENTION = ("a[k, j, i] at origin + spacing * (i, j, k); "
              "b[k, j, i] at origin + spacing * (i + 1/2, j + 1/2, k + 1/2)")

# Each lattice a file stores, as its sub-lattices (cosets) in file order: (name, the offset
# of its sample [0, 0, 0] from the origin, in units of the spacing per axis x, y, z). The
# offsets are the lattice's own (bcl.LATTICES); the names are the files': BCC and CC files
# have always called their cosets a (and b), FCC files use the volume's c0 .. c3. An FCC
# file is a version-2 file like the others (the layout holds any list of cosets): a bcl
# that predates it refuses it naming the lattice.
_FILE_NAMES = {"bcc": ("a", "b"), "cc": ("a",), "fcc": LATTICES["fcc"].coset_names}
COSETS: dict[str, tuple[tuple[str, tuple[float, float, float]], ...]] = {
    lattice: tuple(zip(names, LATTICES[lattice].offsets, strict=True))
    for lattice, names in _FILE_NAMES.items()
}


def convention(lattice: str) -> str:
    """The `convention` sentence a file of `lattice` carries (for readers without bcl): BCC's
    (CC files have always carried it too: their `a` is BCC's), or each coset's placement."""
    if lattice != "fcc":
        return CONVENTION
    half = {0.0: "", 0.5: " + 1/2"}
    return "; ".join(f"{name}[k, j, i] at origin + spacing * ("
                     + ", ".join(f"{i}{half[o]}" for i, o in zip("ijk", offset)) + ")"
                     for name, offset in COSETS[lattice])


def sublattices(lattice: str) -> tuple[str, ...]:
    """The names of `lattice`'s sub-lattices, in the order the file and the volume keep."""
    return tuple(name for name, _ in COSETS[lattice])


def stored_names() -> tuple[str, ...]:
    """Every sub-lattice name a file of any lattice may hold (its folders beside zarr.json)."""
    return tuple(dict.fromkeys(name for cosets in COSETS.values() for name, _ in cosets))


def chunks_for(shape, chunk: int = CHUNK) -> tuple[int, ...]:
    return tuple(min(chunk, n) for n in shape)


def array_path(version: int, name: str, level: int = 0) -> str:
    """Where sub-lattice `name` is stored: `a` in version 1, the NGFF level `a/0` in 2 (a
    coarser level k of a pyramid: `a/k`)."""
    return name if version == 1 else f"{name}/{level}"


def level_key(name: str, level: int) -> str:
    """The checksum key of sub-lattice `name` at `level`: "a", "b" for the full resolution
    (as in files without a pyramid), "a/1", "b/1", ... for the coarser levels."""
    return name if level == 0 else f"{name}/{level}"


def sublattice_origin(name: str, spacing: Sequence[float], origin: Sequence[float],
                      lattice: str = "bcc") -> tuple[float, ...]:
    """World (x, y, z) of sample [0, 0, 0] of sub-lattice `name` of `lattice`: in a BCC
    volume `b` sits half a cell on."""
    offset = dict(COSETS[lattice])[name]
    return tuple(float(o) + d * float(h) for o, d, h in zip(origin, offset, spacing))


def level_placements(name: str, attrs: dict) -> list[tuple[tuple[float, ...], tuple[float, ...]]]:
    """(spacing, origin) of sub-lattice `name` at each level the attribute records."""
    out = []
    for k in range(attrs.get("levels", 1)):
        h = level_spacing(attrs["spacing"], k)
        out.append((h, sublattice_origin(name, h, attrs["origin"], attrs["lattice"])))
    return out

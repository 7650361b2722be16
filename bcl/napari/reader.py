"""Open a BCC file in napari as image layers `a` and `b`, each placed by its own scale and
translate (napari's axis order is z, y, x), so that the two interleaved sub-lattices line up
in world space; `b` sits half a cell on. The samples stay in the file (zarr arrays, read
where napari looks); the metadata is checked as `bcl.load` checks it."""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

LayerData = tuple[Any, dict[str, Any], str]


def get_reader(path: str | list[str]) -> Callable[[str | list[str]], list[LayerData]] | None:
    """The reader for a BCC file (a folder whose zarr.json carries bcl's attribute), or None
    so napari asks its other readers."""
    if isinstance(path, list):
        if len(path) != 1:
            return None
        path = path[0]
    p = Path(path)
    from ..files.lattice_file.metadata import is_bcl_file

    return read_bcc if is_bcl_file(p) else None


def read_bcc(path: str | list[str]) -> list[LayerData]:
    """One image layer per sub-lattice, in napari's (data, kwargs, "image") form."""
    from ..files.lattice_file.layout import sublattice_origin
    from ..files.lattice_file.metadata import open_file
    from ..files.lattice_file.read import check_chunks

    f = open_file(path[0] if isinstance(path, list) else path)
    # napari reads the chunks later, lazily: refuse a missing one, or one that is no regular
    # file (a FIFO would block napari's read forever), now, as bcl.load does
    for level in f.levels:
        for array in level.values():
            check_chunks(f.path, array)
    spacing, origin = f.attrs["spacing"], f.attrs["origin"]
    what = f.attrs.get("coefficients_for")
    layers = []
    for name, array in f.arrays.items():
        meta = {"bcl": f.attrs, "sublattice": name, "path": str(f.path)}
        # a pyramid: napari's multiscale list, finest first (it picks the level to draw)
        data = [level[name] for level in f.levels] if len(f.levels) > 1 else array
        layers.append((data, {
            "name": f"{name} (coefficients for {what})" if what else name,
            "scale": tuple(float(h) for h in spacing)[::-1],
            "translate": sublattice_origin(name, spacing, origin, f.lattice)[::-1],
            "units": (f.attrs.get("unit") or "pixel",) * 3,
            "multiscale": len(f.levels) > 1,
            "metadata": meta}, "image"))
    return layers

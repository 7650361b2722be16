"""The reconstruction filters: what each needs from the host (lattice, layout, fetches)."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Filter:
    """One filter: an OpenCL function in cl/filters/<source> with the common signature."""

    name: str
    function: str
    lattice: str          # "bcc" or "cc": the volume kind it reconstructs
    image_layout: str     # "rg", "interleaved" or "cc": how the image path stores the volume
    fetches: int          # texture lookups per evaluation (the paper's Table 1)
    fetch_kind: str       # "linear" (trilinear), "edge" (linear on a lattice edge), "nearest"
    summary: str
    folder: str = "filters"  # "signals" for analytic signals

    @property
    def source(self) -> str:
        return f"{self.folder}/{self.function}.cl"


FILTERS: dict[str, Filter] = {f.name: f for f in (
    Filter("box-nearest", "box_nearest", "bcc", "interleaved", 4, "nearest",
           "linear box spline, 4 nearest-neighbour fetches (Finkbeiner et al. 2010)"),
    Filter("box-linear", "box_linear", "bcc", "rg", 2, "edge",
           "linear box spline, 2 trilinear fetches (Domonkos & Csebfalvi)"),
    Filter("bspline-linear", "bspline_linear", "bcc", "rg", 2, "linear",
           "BCC trilinear B-spline, mean of 2 trilinear fetches"),
    Filter("dc-linear", "dc_linear", "bcc", "rg", 6, "edge",
           "linear DC-spline, 6 linear fetches"),
    Filter("cc-trilinear", "cc_trilinear", "cc", "cc", 1, "linear",
           "trilinear interpolation on a CC volume"),
)}


# Not a reconstruction: the volume's analytic signal evaluated in the kernel (renderer only).
ANALYTIC = Filter("analytic", "marschner_lobb", "any", "none", 0, "none",
                  "the analytic Marschner-Lobb signal and gradient", folder="signals")


def get_filter(name: str) -> Filter:
    """The filter called `name`, or a ValueError that lists the valid names."""
    if not isinstance(name, str) or name not in FILTERS:
        raise ValueError(f"unknown filter {name!r}; valid filters: {', '.join(FILTERS)}")
    return FILTERS[name]


def fetch_only(f: Filter) -> Filter:
    """A pseudo-filter doing the same fetches as `f` with trivial arithmetic: the bound."""
    return Filter(f"fetch-only({f.name})", "fetch_only", f.lattice, f.image_layout,
                  f.fetches, f.fetch_kind, f"fetch-only bound of {f.name}")

"""The filter registry: every reconstruction filter and what it needs from the host.

Adding a filter is one `.cl` file in `cl/filters/` (a function `float name(BCL_VOLUME_PARAMS,
float3 r)` written against the fetch primitives) and one `Filter(...)` line in `FILTERS`
(docs/architecture.md). Every list of filters (the paper's, the report's, the tests') is
derived from `FILTERS`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..lattice.volume import Volume


@dataclass(frozen=True)
class Filter:
    """One filter: the OpenCL function `function` in cl/filters/<function>.cl."""

    name: str
    function: str
    lattice: str          # "bcc" or "cc": the volume kind it reconstructs
    image_layout: str     # "rg", "interleaved" or "cc": how the image storage lays the volume out
    fetches: int          # texture lookups per evaluation (the paper's Table 1)
    fetch_kind: str       # "linear" (trilinear), "edge" (linear on a lattice edge), "nearest"
    summary: str
    paper: bool = False   # one of the four filters of the paper's Tables 1 and 2
    interpolating: bool = False  # reproduces every sample exactly (without a prefilter)
    extra_defines: tuple[str, ...] = ()  # NAME or NAME=VALUE build defines of this filter alone

    @property
    def source(self) -> str:
        """The filter's source, relative to cl/."""
        return f"filters/{self.function}.cl"

    @property
    def defines(self) -> tuple[str, ...]:
        """Build-time defines: the function the skeleton calls, then the filter's own."""
        return (f"BCL_FILTER={self.function}", *self.extra_defines)

    def check_volume(self, volume: Volume) -> None:
        """Raise a TypeError / ValueError unless `volume` is a volume of this filter's lattice."""
        from ..lattice.volume import BCCVolume, CCVolume

        if not isinstance(volume, (BCCVolume, CCVolume)):
            raise TypeError(f"volume must be a bcl.BCCVolume or bcl.CCVolume, "
                            f"not {type(volume).__name__}")
        if volume.lattice != self.lattice:
            want = "bcl.BCCVolume" if self.lattice == "bcc" else "bcl.CCVolume"
            raise ValueError(f"filter {self.name!r} needs a {want}, got a "
                             f"{type(volume).__name__}; filters for it: "
                             f"{', '.join(filters_for(volume.lattice))}")


FILTERS: dict[str, Filter] = {f.name: f for f in (
    Filter("box-nearest", "box_nearest", "bcc", "interleaved", 4, "nearest",
           "linear box spline, 4 nearest-neighbour fetches (Finkbeiner et al. 2010)", paper=True,
           interpolating=True),
    Filter("box-linear", "box_linear", "bcc", "rg", 2, "edge",
           "linear box spline, 2 trilinear fetches (Domonkos & Csebfalvi)", paper=True,
           interpolating=True),
    Filter("bspline-linear", "bspline_linear", "bcc", "rg", 2, "linear",
           "BCC trilinear B-spline, mean of 2 trilinear fetches", paper=True),
    Filter("dc-linear", "dc_linear", "bcc", "rg", 6, "edge",
           "linear DC-spline, 6 linear fetches", paper=True, interpolating=True),
    Filter("cc-trilinear", "cc_trilinear", "cc", "cc", 1, "linear",
           "trilinear interpolation on a CC volume", interpolating=True),
)}

PAPER_FILTERS: tuple[str, ...] = tuple(n for n, f in FILTERS.items() if f.paper)


def filters_for(lattice: str) -> list[str]:
    """Names of the filters that reconstruct volumes of `lattice` ('bcc' or 'cc')."""
    return [n for n, f in FILTERS.items() if f.lattice == lattice]


def get_filter(name: str) -> Filter:
    """The filter called `name`, or a ValueError that lists the valid names."""
    if not isinstance(name, str) or name not in FILTERS:
        raise ValueError(f"unknown filter {name!r}; valid filters: {', '.join(FILTERS)}")
    return FILTERS[name]


def fetch_only(f: Filter) -> Filter:
    """A pseudo-filter doing the same number and kind of fetches as `f` with trivial
    arithmetic (cl/filters/fetch_only.cl): the benchmark's bound."""
    kind = {"nearest": "BCL_FETCH_ONLY_NEAREST", "edge": "BCL_FETCH_ONLY_EDGE"}.get(
        f.fetch_kind, "BCL_FETCH_ONLY_SINGLE" if f.lattice == "cc" else None)
    defines = (f"BCL_FETCH_ONLY_N={f.fetches}",) + ((kind,) if kind else ())
    return Filter(f"fetch-only({f.name})", "fetch_only", f.lattice, f.image_layout,
                  f.fetches, f.fetch_kind, f"fetch-only bound of {f.name}",
                  extra_defines=defines)

"""The filter registry: every reconstruction filter and what it needs from the host.

Adding a filter is one `.cl` file in `cl/filters/` (a function `float bcl_<name>_index(
BCL_VOLUME_PARAMS, float3 r)` written against the fetch primitives) and one `Filter(...)`
line in `FILTERS` (docs/architecture.md). Every list of filters (the paper's, the report's,
the tests') is derived from `FILTERS`.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, ClassVar

if TYPE_CHECKING:
    from ..lattice.volume import Volume


@dataclass(frozen=True)
class Param:
    """A filter parameter: a build-time define of the filter's source, checked on the host."""

    name: str        # as the API spells it: bcl.sample(..., filter="cwb-cubic:lam=0.25")
    define: str      # the -D name its value is written to, as a float literal
    default: float
    low: float       # allowed values: low < value <= high
    high: float
    summary: str

    def check(self, value: float) -> float:
        v = float(value)
        if not (math.isfinite(v) and self.low < v <= self.high):
            raise ValueError(f"{self.name} must be a number in ({self.low:g}, {self.high:g}] "
                             f"({self.summary}), got {value!r}")
        return v


LAMBDA = Param("lam", "BCL_CWB_LAMBDA", 1.0, 0.0, 1.0,
               "the cosine weight's amplitude; 1: the filter is exact on both sub-lattices")
FCC_LAMBDA = replace(LAMBDA, summary="the cosine weights' amplitude; 1: the filter is exact "
                                     "on every coset")


# Shared helpers (Filter.includes): one sub-lattice's fetch and trilinear gradient, the
# tricubic B-spline built on it, the cosine weight.
SUBLATTICE = "filters/sublattice.h"
TRICUBIC = (SUBLATTICE, "filters/tricubic.h")
COSINE = "filters/cosine_weight.h"
FCC_COSINE = "filters/fcc_cosine_weight.h"


def fcc_cosine_overshoot(lam: float) -> float:
    """How far the FCC cosine-weighted filters' values can leave their samples' range, in
    units of its width (docs/filters.md): W_s = (1 + lam e_s . c) / 4 is least, (1 - 3 lam) / 4,
    where every cosine c_i is -e_si; W_s + W_t >= (1 - lam) / 2 >= 0, so at most one weight is
    negative at a point, and each coset's B-spline is a convex combination of its samples:
    the value lies within (3 lam - 1) / 4 of the range on each side (reached with that
    coset's samples all at one end, the others' at the other), 0 for lam <= 1/3."""
    return max(0.0, (3.0 * lam - 1.0) / 4.0)


# The BCC box splines' canonical frame, then each one's generated polynomials and point table
# (the quintic's tables indexed by box_quintic.h).
BOX_FRAME = "filters/box_frame.h"
QUINTIC = (BOX_FRAME, "filters/box_quintic_pieces.h", "filters/box_quintic.h")
QUARTIC7 = (BOX_FRAME, "filters/box_quartic7_pieces.h")
# The FCC 6-direction box spline uses the same frame (its base twice the nearest FCC point).
FCC_BOX6 = (BOX_FRAME, "filters/fcc_box6_pieces.h")


@dataclass(frozen=True)
class Filter:
    """One filter: the OpenCL function `function` in cl/filters/<function>.cl."""

    name: str
    function: str
    lattice: str          # "bcc", "cc" or "fcc" (bcl.LATTICES): the volumes it reconstructs
    image_layout: str     # "rg", "interleaved", "cc", "rgba": how the image storage lays them out
    fetches: int          # texture lookups per evaluation (the paper's Table 1)
    fetch_kind: str       # "linear" (trilinear), "edge" (linear on a lattice edge), "nearest"
    summary: str
    paper: bool = False   # one of the four filters of the paper's Tables 1 and 2
    interpolating: bool = False  # reproduces every sample exactly, without a prefilter
    extra_defines: tuple[str, ...] = ()  # NAME or NAME=VALUE build defines of this filter alone
    includes: tuple[str, ...] = ()  # shared helpers (relative to cl/) joined before the source
    reach: int = 1        # cells beyond floor(r) whose samples enter (1 linear, 2 cubic)
    derivatives: int = 0  # highest derivative order its kernel evaluates exactly: 1 gradient
    #                       (piecewise linear / trilinear: no second derivatives), 2 Hessian
    params: tuple[Param, ...] = ()
    values: tuple[tuple[str, float], ...] = ()  # chosen parameter values (the rest: defaults)
    # Filter.overshoot from the parameters' values by name (None: 0), for the filters whose
    # weights can be negative
    overshoot_of: Callable[..., float] | None = None
    # What the ray caster asks of what it reconstructs with (bcl.rendering.analytic answers
    # the other way): a filter reads stored samples (uploaded; they bound a skipping block)
    # at a-index positions.
    reads_samples: ClassVar[bool] = True
    world_positions: ClassVar[bool] = False

    @property
    def overshoot(self) -> float:
        """How far its value can leave the range [lo, hi] of the samples it reads, in units of
        hi - lo, at its parameters' values: 0 for a convex combination of them (every filter
        but the FCC cosine-weighted ones); the ray caster widens its skipping blocks and its
        data range by it, and the viewer its iso range."""
        if self.overshoot_of is None:
            return 0.0
        return self.overshoot_of(**{p.name: self.param(p.name) for p in self.params})

    @property
    def buffer_reads(self) -> int:
        """Its reads per evaluation on buffers, as the counting build counts them: `fetches`
        (a linear fetch counted once), but for the tricubic filters, which on buffers read
        each coset's 4 x 4 x 4 nearest samples instead of 8 linear fetches (tricubic.h)."""
        from ..lattice.lattices import LATTICES

        if TRICUBIC[-1] in self.includes:
            return 64 * LATTICES[self.lattice].cosets
        return self.fetches

    @property
    def source(self) -> str:
        """The filter's source, relative to cl/."""
        return f"filters/{self.function}.cl"

    @property
    def entry(self) -> str:
        """Its C function, r in a-index units (the device API's bcl_<name>_index)."""
        return f"bcl_{self.function}_index"

    @property
    def defines(self) -> tuple[str, ...]:
        """Build-time defines: the function the skeleton calls, the filter's own, then its
        parameters as float literals."""
        params = tuple(f"{p.define}={self.param(p.name)!r}f" for p in self.params)
        return (f"BCL_FILTER={self.function}", *self.extra_defines, *params)

    def param(self, name: str) -> float:
        """The value of parameter `name` (its default unless chosen)."""
        known = {p.name: p.default for p in self.params}
        if name not in known:
            raise KeyError(name)
        return dict(self.values).get(name, known[name])

    def with_params(self, **values: float) -> Filter:
        """This filter with parameters set, e.g. FILTERS["cwb-cubic"].with_params(lam=0.25)."""
        known = {p.name: p for p in self.params}
        for name in values:
            if name not in known:
                have = ", ".join(known) or "none"
                raise ValueError(f"filter {self.name!r} has no parameter {name!r} "
                                 f"(its parameters: {have})")
        chosen = {**dict(self.values), **{n: known[n].check(v) for n, v in values.items()}}
        at_defaults = all(v == known[n].default for n, v in chosen.items())
        # The registered flags hold at the defaults (cwb-linear interpolates at lam = 1 only).
        return replace(self, values=tuple(sorted(chosen.items())),
                       interpolating=self.interpolating and at_defaults)

    @property
    def label(self) -> str:
        """The name, with the parameters that differ from their defaults: 'cwb-cubic:lam=0.25'."""
        changed = [(p.name, self.param(p.name)) for p in self.params
                   if self.param(p.name) != p.default]
        return self.name + "".join(f":{n}={v:g}" for n, v in changed)

    @property
    def spec(self) -> str:
        """Like `label`, with the values at full precision: get_filter(f.spec) is f again. A
        coefficient volume records it (`Volume.coefficients_for`)."""
        changed = [(p.name, self.param(p.name)) for p in self.params
                   if self.param(p.name) != p.default]
        return self.name + "".join(f":{n}={v!r}" for n, v in changed)

    def check_volume(self, volume: Volume) -> None:
        """Raise a TypeError / ValueError unless `volume` is a volume of this filter's lattice
        that holds samples, or coefficients made for this very filter."""
        from ..lattice.lattices import LATTICES
        from ..lattice.volume import BCCVolume, CCVolume, FCCVolume

        if not isinstance(volume, (BCCVolume, CCVolume, FCCVolume)):
            raise TypeError(f"volume must be a bcl.BCCVolume, bcl.CCVolume or bcl.FCCVolume, "
                            f"not {type(volume).__name__}")
        if volume.lattice != self.lattice:
            raise ValueError(f"filter {self.name!r} needs a {LATTICES[self.lattice].volume} "
                             f"(lattice {self.lattice}), got a {LATTICES[volume.lattice].volume} "
                             f"(lattice {volume.lattice}); filters for {volume.lattice}: "
                             f"{', '.join(filters_for(volume.lattice))}")
        held = volume.coefficients_for
        if held is not None and held != self.spec:
            raise ValueError(f"this volume holds coefficients for filter {held!r} (made by "
                             f"bcl.prefilter), not samples: reconstruct it with filter={held!r}, "
                             f"or use filter {self.spec!r} on the samples it was made from")


FILTERS: dict[str, Filter] = {f.name: f for f in (
    Filter("box-nearest", "box_nearest", "bcc", "interleaved", 4, "nearest",
           "linear box spline, 4 nearest-neighbour fetches (Finkbeiner et al. 2010)", paper=True,
           interpolating=True, derivatives=1),
    Filter("box-linear", "box_linear", "bcc", "rg", 2, "edge",
           "linear box spline, 2 trilinear fetches (Domonkos & Csebfalvi)", paper=True,
           interpolating=True, derivatives=1),
    Filter("bspline-linear", "bspline_linear", "bcc", "rg", 2, "linear",
           "BCC trilinear B-spline, mean of 2 trilinear fetches", paper=True,
           includes=(SUBLATTICE,), derivatives=1),
    Filter("dc-linear", "dc_linear", "bcc", "rg", 6, "edge",
           "linear DC-spline, 6 linear fetches", paper=True, interpolating=True,
           derivatives=1),
    Filter("bspline-cubic", "bspline_cubic", "bcc", "rg", 16, "linear",
           "BCC tricubic B-spline, mean of 2 x 8 trilinear fetches (Sigg & Hadwiger)",
           includes=TRICUBIC, reach=2, derivatives=2),
    Filter("cwb-linear", "cwb_linear", "bcc", "rg", 2, "linear",
           "cosine-weighted trilinear B-spline, 2 trilinear fetches (Csebfalvi 2013)",
           interpolating=True, includes=(SUBLATTICE, COSINE), params=(LAMBDA,), derivatives=1),
    Filter("cwb-cubic", "cwb_cubic", "bcc", "rg", 16, "linear",
           "cosine-weighted tricubic B-spline, 2 x 8 trilinear fetches (Csebfalvi 2013)",
           includes=(*TRICUBIC, COSINE), reach=2, params=(LAMBDA,), derivatives=2),
    Filter("box-quintic-nearest", "box_quintic_nearest", "bcc", "interleaved", 32, "nearest",
           "quintic box spline, 32 nearest-neighbour fetches (Entezari et al. 2008)",
           includes=QUINTIC, reach=2, derivatives=2),
    Filter("box-quintic", "box_quintic", "bcc", "rg", 16, "edge",
           "quintic box spline, 16 linear fetches on lattice edges", includes=QUINTIC, reach=2,
           derivatives=2),
    Filter("box-quartic7", "box_quartic7", "bcc", "interleaved", 30, "nearest",
           "7-direction quartic box spline, 30 nearest-neighbour fetches (bcc7)",
           includes=QUARTIC7, reach=2, derivatives=2),
    Filter("cc-trilinear", "cc_trilinear", "cc", "cc", 1, "linear",
           "trilinear interpolation on a CC volume", interpolating=True,
           includes=(SUBLATTICE,), derivatives=1),
    Filter("cc-tricubic", "cc_tricubic", "cc", "cc", 8, "linear",
           "tricubic B-spline on a CC volume, 8 trilinear fetches (Sigg & Hadwiger)",
           includes=TRICUBIC, reach=2, derivatives=2),
    Filter("fcc-trilinear", "fcc_trilinear", "fcc", "rgba", 4, "linear",
           "FCC trilinear B-spline, mean of the 4 cosets' trilinear fetches",
           includes=(SUBLATTICE,), derivatives=1),
    Filter("fcc-tricubic", "fcc_tricubic", "fcc", "rgba", 32, "linear",
           "FCC tricubic B-spline, mean of 4 x 8 trilinear fetches (Sigg & Hadwiger)",
           includes=TRICUBIC, reach=2, derivatives=2),
    Filter("fcc-cwb-linear", "fcc_cwb_linear", "fcc", "rgba", 4, "linear",
           "cosine-weighted FCC trilinear B-spline, 4 trilinear fetches (CudaLattice)",
           interpolating=True, includes=(SUBLATTICE, FCC_COSINE), params=(FCC_LAMBDA,),
           derivatives=1, overshoot_of=fcc_cosine_overshoot),
    Filter("fcc-cwb-cubic", "fcc_cwb_cubic", "fcc", "rgba", 32, "linear",
           "cosine-weighted FCC tricubic B-spline, 4 x 8 trilinear fetches (CudaLattice)",
           includes=(*TRICUBIC, FCC_COSINE), reach=2, params=(FCC_LAMBDA,), derivatives=2,
           overshoot_of=fcc_cosine_overshoot),
    Filter("fcc-box6", "fcc_box6", "fcc", "rgba", 12, "edge",
           "6-direction cubic FCC box spline, 12 linear fetches (Kim, Entezari & Peters 2008)",
           includes=FCC_BOX6, derivatives=2),
)}

PAPER_FILTERS: tuple[str, ...] = tuple(n for n, f in FILTERS.items() if f.paper)


def filters_for(lattice: str) -> list[str]:
    """Names of the filters that reconstruct volumes of `lattice` ('bcc', 'cc' or 'fcc')."""
    return [n for n, f in FILTERS.items() if f.lattice == lattice]


def reconstructed_range(value_range: tuple[float, float],
                        overshoot: float) -> tuple[float, float]:
    """The values a filter whose values leave its samples' range by up to `overshoot` times
    its width (Filter.overshoot) can reconstruct from samples within `value_range`: what
    the ray caster and the viewer take as the filter's data range (iso-values beyond it
    have no surface)."""
    lo, hi = value_range
    spread = overshoot * (hi - lo)
    return lo - spread, hi + spread


# What a volume is reconstructed with when no filter is named (render, view).
DEFAULT_FILTERS: dict[str, str] = {"bcc": "box-linear", "cc": "cc-trilinear",
                                   "fcc": "fcc-trilinear"}


def default_filter(lattice: str) -> str:
    """The filter a volume of `lattice` is drawn with unless one is named."""
    return DEFAULT_FILTERS[lattice]


def get_filter(spec: str | Filter) -> Filter:
    """The filter `spec` names: a registered name, optionally with parameters
    ('cwb-cubic:lam=0.25'), or a Filter itself; else a ValueError that lists the valid ones."""
    if isinstance(spec, Filter):
        return spec
    if not isinstance(spec, str):
        raise ValueError(f"unknown filter {spec!r}; valid filters: {', '.join(FILTERS)}")
    name, *assignments = spec.split(":")
    if name not in FILTERS:
        raise ValueError(f"unknown filter {name!r}; valid filters: {', '.join(FILTERS)}")
    values = dict(_assignment(item, spec) for item in assignments)
    return FILTERS[name].with_params(**values) if values else FILTERS[name]


def _assignment(item: str, spec: str) -> tuple[str, float]:
    key, _, value = item.partition("=")
    try:
        return key.strip(), float(value)
    except ValueError:
        raise ValueError(f"filter parameters are NAME=NUMBER after a colon, e.g. "
                         f"'cwb-cubic:lam=0.25'; got {item!r} in {spec!r}") from None


def fetch_only(f: Filter) -> Filter:
    """A pseudo-filter doing the same number and kind of fetches as `f` with trivial
    arithmetic (cl/filters/fetch_only.cl): the benchmark's bound. On buffers, a filter whose
    reads there differ (`Filter.buffer_reads`: the tricubic ones) gets that many nearest
    reads."""
    kind = {"nearest": "BCL_FETCH_ONLY_NEAREST", "edge": "BCL_FETCH_ONLY_EDGE"}.get(
        f.fetch_kind, "BCL_FETCH_ONLY_SINGLE" if f.lattice == "cc" else None)
    defines = (f"BCL_FETCH_ONLY_N={f.fetches}",) + ((kind,) if kind else ())
    if f.buffer_reads != f.fetches:
        defines += (f"BCL_FETCH_ONLY_BUFFER_NEAREST={f.buffer_reads}",)
    return Filter(f"fetch-only({f.name})", "fetch_only", f.lattice, f.image_layout,
                  f.fetches, f.fetch_kind, f"fetch-only bound of {f.name}",
                  extra_defines=defines)

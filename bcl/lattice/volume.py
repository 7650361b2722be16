"""CC, BCC and FCC volumes: validated, read-only float32 samples with their world placement.

Conventions (docs/lattice.md): a volume holds its lattice's cosets (bcl.LATTICES), cubic
arrays of one shape; coset s's sample `[k, j, i]` sits at `origin + h * ((i, j, k) +
offsets[s])`, with `h` the per-axis spacing `(hx, hy, hz)`. On BCC the cosets are `a` (offset
0) and `b` (offset 1/2 on every axis); a CC volume has the one coset `a`.

A volume holds samples of a signal, or, when `coefficients_for` names a filter, the
coefficients `bcl.prefilter` made for that filter (docs/filters.md, "Prefilters"): then only
that filter reconstructs it (`Filter.check_volume` refuses the others).
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import cached_property
from typing import Any, Self
from weakref import WeakValueDictionary

import numpy as np

from .lattices import LATTICES, Lattice

Signal = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]

# Spacings whose reciprocal and whose products with any index count (up to 2^31) stay well
# inside float32's normal range (1.2e-38 .. 3.4e38), in which the kernels compute positions.
SPACING_RANGE = (1e-30, 1e28)
F32_MAX = float(np.finfo(np.float32).max)
MODALITIES = ("ct", "mr", "other")   # what `modality` may say (DICOM's CT, MR; anything else)

# The buffers volumes own, by id: a volume's samples are read-only views of one of these, so
# the caller cannot make them writeable again (numpy refuses while the base is read-only) and
# another volume made from them may share rather than copy.
_OWNED: WeakValueDictionary = WeakValueDictionary()


def owned(buffer: np.ndarray) -> np.ndarray:
    """A volume's read-only samples made from `buffer`, a fresh C-contiguous float32 array
    that nothing else references (so no copy is needed): for bcl's own readers and converters.
    """
    if buffer.dtype != np.float32 or not buffer.flags.c_contiguous or buffer.base is not None:
        raise ValueError("owned() takes a fresh C-contiguous float32 array")
    buffer.setflags(write=False)
    _OWNED[id(buffer)] = buffer
    view = buffer.view()
    view.setflags(write=False)
    return view


def _is_owned(a: np.ndarray) -> bool:
    base = a.base
    return (isinstance(base, np.ndarray) and _OWNED.get(id(base)) is base
            and not base.flags.writeable and not a.flags.writeable
            and a.shape == base.shape and a.dtype == base.dtype and a.flags.c_contiguous)


def _samples(arr: Any, name: str) -> np.ndarray:
    """A read-only float32 copy of a finite, non-empty 3D real array, or a clear error. The
    volume owns the copy (`owned`): a caller's array, even a read-only one, is never kept,
    since its owner can make it writeable again and change the volume behind its back."""
    if isinstance(arr, np.ma.MaskedArray):
        raise TypeError(f"{name} is a masked array; a volume has no mask: fill the masked "
                        f"samples first ({name}.filled(value)) or pass {name}.data to ignore it")
    a = np.asarray(arr)
    if a.dtype == object or not (np.issubdtype(a.dtype, np.integer)
                                 or np.issubdtype(a.dtype, np.floating)
                                 or a.dtype == np.bool_):
        raise TypeError(f"{name} must hold real numbers (integer or float), not dtype {a.dtype}")
    if a.ndim != 3:
        raise ValueError(
            f"{name} must be a 3D array indexed [z, y, x], got {a.ndim}D with shape {a.shape}"
        )
    if 0 in a.shape:
        raise ValueError(f"{name} is empty (shape {a.shape}); every axis needs at least one sample")
    if _is_owned(a):
        return a  # already a volume's own read-only samples, checked: share, do not copy
    with np.errstate(over="ignore"):    # a float64 beyond float32's range: said below
        out = np.array(a, dtype=np.float32, order="C", copy=True)
    bad = ~np.isfinite(out)
    if bad.any():
        k, j, i = np.argwhere(bad)[0]
        if np.isfinite(a[k, j, i]):
            raise ValueError(
                f"{name} holds {int(np.isfinite(np.asarray(a)[bad]).sum())} samples beyond "
                f"float32's range (|value| <= {F32_MAX:.4g}; first at [z={k}, y={j}, x={i}]: "
                f"{float(a[k, j, i]):g}); rescale them (other units) before building a volume"
            )
        raise ValueError(
            f"{name} holds {int(bad.sum())} NaN or inf samples (first at "
            f"[z={k}, y={j}, x={i}]); replace them before building a volume"
        )
    return owned(out)


def _triple(value: Any, name: str, positive: bool) -> tuple[float, float, float]:
    v = np.asarray(value, dtype=np.float64)
    if v.ndim == 0:
        v = np.repeat(v, 3)
    if v.shape != (3,):
        raise ValueError(f"{name} must be a scalar or an (x, y, z) triple, got shape {v.shape}")
    if not np.all(np.isfinite(v)) or (positive and np.any(v <= 0)):
        need = "positive and finite" if positive else "finite"
        raise ValueError(f"{name} must be {need}, got {tuple(v.tolist())}")
    return tuple(float(x) for x in v)  # type: ignore[return-value]


class _Placed:
    """Cosets, spacing and origin, shared by the volumes of every lattice."""

    lattice: str   # a key of LATTICES, which describes the cosets
    a: np.ndarray  # the first coset (its shape is every coset's)
    spacing: tuple[float, float, float]
    origin: tuple[float, float, float]
    signal: Signal | None
    coefficients_for: str | None   # the filter spec the planes are coefficients for, or None
    # Where the scan came from (set by bcl.load and conversion, not by the constructor): its
    # scanner space ("LPS", "RAS", "unknown") and the file's 3x3 direction matrix (rows),
    # already applied to the samples; None where unknown (docs/conversion.md, "Orientation").
    space: str | None = None
    direction: tuple[tuple[float, float, float], ...] | None = None
    # what kind of scan ("ct", "mr", "other"; None where unknown): picks the presets that
    # fit (Hounsfield units on a CT, percentiles otherwise; bcl.rendering.presets)
    modality: str | None = None

    def _hold(self, arrays: Sequence[Any]) -> None:
        """Check and keep the cosets (in the lattice's order): as many as the lattice has,
        all of one shape; `a` is the first."""
        lat = self.descriptor
        if len(arrays) != lat.cosets:
            extra = "; spacing and origin go by keyword" if len(arrays) > lat.cosets else ""
            raise ValueError(f"a {lat.title} volume ({lat.volume}) takes {lat.cosets} cosets "
                             f"({', '.join(lat.coset_names)}), got {len(arrays)}{extra}")
        planes = tuple(_samples(arr, name) for arr, name in zip(arrays, lat.coset_names))
        if len({p.shape for p in planes}) > 1:
            raise ValueError(f"{_listed(lat.coset_names)} must have the same shape, got "
                             f"{_listed([str(p.shape) for p in planes])}")
        self._planes = planes
        self.a = planes[0]

    def _place(self, spacing: Any, origin: Any, signal: Signal | None,
               coefficients_for: str | None) -> None:
        self.spacing = _triple(spacing, "spacing", positive=True)
        self.origin = _triple(origin, "origin", positive=False)
        lo, hi = SPACING_RANGE
        if not all(lo <= h <= hi for h in self.spacing):
            raise ValueError(f"spacing {self.spacing} is outside [{lo:g}, {hi:g}]: the kernels "
                             f"compute positions and 1/spacing in float32, whose range that "
                             f"is (rescale the units, e.g. mm instead of m)")
        far = max(abs(o) + h * n for o, h, n in zip(self.origin, self.spacing, self.shape[::-1]))
        if far > F32_MAX / 4:
            raise ValueError(f"origin {self.origin} with spacing {self.spacing} puts samples "
                             f"{far:.3g} from 0, outside float32 range (at most "
                             f"{F32_MAX / 4:.3g}); move the origin nearer 0")
        self.signal = signal
        if coefficients_for is not None and not (
            isinstance(coefficients_for, str) and coefficients_for
        ):
            raise TypeError(f"coefficients_for must be a filter spec such as 'cwb-cubic' or "
                            f"None, got {coefficients_for!r}")
        self.coefficients_for = coefficients_for

    def _held(self) -> str:
        """The repr's suffix naming the filter a coefficient volume is for."""
        return f", coefficients_for={self.coefficients_for!r}" if self.coefficients_for else ""

    @property
    def shape(self) -> tuple[int, int, int]:
        """(nz, ny, nx) of one (sub-)lattice."""
        return self.a.shape  # type: ignore[attr-defined]

    @cached_property
    def value_range(self) -> tuple[float, float]:
        """(min, max) over every sample; computed once (the samples are read-only)."""
        return (min(float(x.min()) for x in self.planes), max(float(x.max()) for x in self.planes))

    @cached_property
    def statistics(self):
        """bcl.lattice.statistics.Statistics of `a`: the range, percentiles and default
        iso-value that settings left out default to; computed once (bcl.load sets the one
        its file stores). Marschner-Lobb keeps its own iso-value 0.5."""
        from .signals import MarschnerLobb
        from .statistics import KNOWN_ISO, compute

        return compute(self.a, KNOWN_ISO if isinstance(self.signal, MarschnerLobb) else None)

    @property
    def descriptor(self) -> Lattice:
        """The lattice's cosets and names (bcl.LATTICES[self.lattice])."""
        return LATTICES[self.lattice]

    @property
    def planes(self) -> tuple[np.ndarray, ...]:
        """The cosets in storage order: (a, b) on BCC, (a,) on CC, (c0, c1, c2, c3) on FCC."""
        return self._planes

    @property
    def samples(self) -> int:
        """Samples over every coset."""
        return sum(p.size for p in self._planes)

    @classmethod
    def from_function(cls, f: Signal, shape: Sequence[int],
                      bounds: Sequence[Sequence[float]]) -> Self:
        """Sample f(x, y, z) on every coset; the first spans `bounds` ((x0, x1), (y0, y1),
        (z0, z1)) with `shape` (nz, ny, nx) samples, the others sit at their offsets from it
        (on BCC, `b` at the cell centres, its last layer half a cell beyond the upper bounds).
        The volume keeps `f` as its analytic signal."""
        shape, origin, spacing = _grid(shape, bounds)
        cosets = [_evaluate(f, shape, origin, spacing, offset)
                  for offset in LATTICES[cls.lattice].offsets]
        return cls(*cosets, spacing=spacing, origin=origin, signal=f)

    def __repr__(self) -> str:
        nz, ny, nx = self.shape
        count = f" x {len(self._planes)}" if len(self._planes) > 1 else ""
        return (f"{type(self).__name__}({nx}x{ny}x{nz}{count}, spacing={self.spacing}, "
                f"origin={self.origin}{self._held()})")

    @property
    def bounds(self) -> tuple[tuple[float, float], ...]:
        """((x0, x1), (y0, y1), (z0, z1)): the box spanned by the samples of `a`."""
        n = self.shape[::-1]
        return tuple((o, o + h * (m - 1)) for o, h, m in zip(self.origin, self.spacing, n))


class BCCVolume(_Placed):
    """A BCC volume: two interleaved CC sub-lattices `a` and `b` of the same shape."""

    lattice = "bcc"

    def __init__(
        self,
        a: Any,
        b: Any,
        spacing: float | Sequence[float] = 1.0,
        origin: Sequence[float] = (0.0, 0.0, 0.0),
        signal: Signal | None = None,
        coefficients_for: str | None = None,
    ) -> None:
        self._hold((a, b))
        self.b = self._planes[1]
        self._place(spacing, origin, signal, coefficients_for)


class CCVolume(_Placed):
    """A plain cubic volume: `data[k, j, i]` at `origin + h * (i, j, k)`."""

    lattice = "cc"

    def __init__(
        self,
        data: Any,
        spacing: float | Sequence[float] = 1.0,
        origin: Sequence[float] = (0.0, 0.0, 0.0),
        signal: Signal | None = None,
        coefficients_for: str | None = None,
    ) -> None:
        self._hold((data,))
        self._place(spacing, origin, signal, coefficients_for)

    @property
    def data(self) -> np.ndarray:
        return self.a


class FCCVolume(_Placed):
    """An FCC volume: four interleaved CC cosets c0..c3 of the same shape, coset s shifted by
    bcl.LATTICES["fcc"].offsets[s]: (0, 0, 0), (0, 1/2, 1/2), (1/2, 0, 1/2), (1/2, 1/2, 0)."""

    lattice = "fcc"

    def __init__(
        self,
        *cosets: Any,
        spacing: float | Sequence[float] = 1.0,
        origin: Sequence[float] = (0.0, 0.0, 0.0),
        signal: Signal | None = None,
        coefficients_for: str | None = None,
    ) -> None:
        self._hold(cosets)
        self._place(spacing, origin, signal, coefficients_for)


def _listed(items: Sequence[str]) -> str:
    """'a and b', 'c0, c1, c2 and c3'."""
    return items[0] if len(items) == 1 else f"{', '.join(items[:-1])} and {items[-1]}"


def _grid(shape: Sequence[int], bounds: Sequence[Sequence[float]]):
    shape = tuple(int(n) for n in shape)
    if len(shape) != 3 or min(shape) < 2:
        raise ValueError(
            f"shape must be (nz, ny, nx) with at least 2 samples per axis, got {shape}"
        )
    bnd = np.asarray(bounds, dtype=np.float64)
    if bnd.shape != (3, 2) or not np.all(np.isfinite(bnd)) or np.any(bnd[:, 1] <= bnd[:, 0]):
        raise ValueError(
            f"bounds must be ((x0, x1), (y0, y1), (z0, z1)) with x0 < x1 etc., got {bounds}"
        )
    n = np.array(shape[::-1]) - 1
    spacing = tuple((bnd[:, 1] - bnd[:, 0]) / n)
    origin = tuple(bnd[:, 0])
    return shape, origin, spacing


def _evaluate(f: Signal, shape, origin, spacing, offset) -> np.ndarray:
    """f at one coset's points: `offset` its (x, y, z) shift in units of the spacing."""
    nz, ny, nx = shape
    z, y, x = np.meshgrid(
        *(
            o + h * (np.arange(m) + shift)
            for o, h, m, shift in zip(origin[::-1], spacing[::-1], (nz, ny, nx), offset[::-1])
        ),
        indexing="ij",
    )
    return np.asarray(f(x, y, z), dtype=np.float64)


Volume = BCCVolume | CCVolume | FCCVolume
VOLUMES: dict[str, type[_Placed]] = {cls.lattice: cls for cls in (CCVolume, BCCVolume, FCCVolume)}

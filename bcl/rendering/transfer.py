"""Transfer functions: what colour and opacity a value has, for direct volume rendering (and
MIP's colour). A 1-D RGBA table over a value range in data units, as the kernels look it up
(cl/rendering/tf.h); made from a matplotlib colormap and opacity control points, from an
array, or from a small JSON file (docs/rendering.md, "Transfer functions").
"""
from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..lattice.volume import SPACING_RANGE

MAX_ENTRIES = 4096     # a 1-D image this wide fits every OpenCL device
PRE_ENTRIES = 256      # a pre-integrated table is P x P, P = min(K, PRE_ENTRIES)
JSON_KEYS = ("colormap", "opacity", "value_range", "samples", "table", "reference_step")


def _value_range(value_range) -> tuple[float, float]:
    try:
        if isinstance(value_range, (str, bytes)):   # "01" is no pair of numbers
            raise TypeError
        lo, hi = (float(v) for v in value_range)
    except OverflowError:   # an integer beyond float's range
        lo = hi = math.inf
    except (TypeError, ValueError):
        raise ValueError(f"value_range must be (lo, hi) in data units, got {value_range!r}") \
            from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"value_range must be finite, got ({lo}, {hi})")
    if not lo < hi:
        raise ValueError(f"value_range ({lo:g}, {hi:g}) has zero or negative width; "
                         f"it needs lo < hi")
    return lo, hi


def _positive_or_none(name: str, value) -> float | None:
    """A length within SPACING_RANGE, or None: the kernels take its inverse in float32 (a
    1e-300 reference step made NaN pixels)."""
    if value is None:
        return None
    lo, hi = SPACING_RANGE
    try:
        v = float(value) if not isinstance(value, (str, bytes, bool)) else math.nan
    except (TypeError, ValueError):
        v = math.nan
    if not lo <= v <= hi:
        shown = f"{value:g}" if isinstance(value, (int, float)) else repr(value)
        raise ValueError(f"{name} must be a length in world units in [{lo:g}, {hi:g}] (the "
                         f"renderer uses its inverse in float32), got {shown[:80]}")
    return v


CACHED_RATIOS = 4   # tables kept per transfer function (a viewer's step slider makes many)


def fit_to_data(tf_range: tuple[float, float], data_range: tuple[float, float]) -> str | None:
    """Why a transfer function spanning `tf_range` looks made for other data (a table in
    other units, or for another scan), or None: when it misses the data's range altogether
    (every sample takes one end entry's colour and opacity), or spans more than 4 times that
    range (most of its table is never met). A narrow span inside the data is a normal ramp.
    The renderer still uses it, clamped to its end entries."""
    (tlo, thi), (lo, hi) = tf_range, data_range
    span = hi - lo
    if span <= 0:
        return None
    if thi <= lo or tlo >= hi or thi - tlo > 4 * span:
        return (f"its values span {tlo:.6g}..{thi:.6g}, the data's {lo:.6g}..{hi:.6g}: values "
                f"outside its span take its end entries; made for other units?")
    return None


def _make_room(cache: dict) -> None:
    """Drop the oldest tables so that one more fits in CACHED_RATIOS."""
    while len(cache) >= CACHED_RATIOS:
        cache.pop(next(iter(cache)))


def _ratio(ratio: float) -> float:
    r = float(ratio)
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"ratio must be a positive number of reference steps, got {ratio}")
    return r


class TransferFunction:
    """RGBA over `value_range` = (lo, hi), data units: entry k of the (K, 4) `table` is the
    straight (not premultiplied) colour and the opacity at value lo + k (hi - lo) / (K - 1);
    values in between interpolate linearly, values outside take the end entries. Opacities
    are per `reference_step` world units along a ray (None: the renderer's default step,
    half the smallest spacing); the renderer corrects them for its own step, so a finer step
    gives the same image, only sharper. Immutable."""

    def __init__(self, table: np.ndarray | Sequence[Sequence[float]],
                 value_range: Sequence[float], reference_step: float | None = None) -> None:
        try:
            t = np.array(table, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError("a transfer function's table must be numbers: (K, 4) RGBA") \
                from None
        if t.ndim != 2 or t.shape[1] != 4:
            raise ValueError(f"a transfer function's table must be (K, 4) RGBA, got shape "
                             f"{t.shape}")
        if not 2 <= len(t) <= MAX_ENTRIES:
            raise ValueError(f"a transfer function needs 2 to {MAX_ENTRIES} entries, got "
                             f"{len(t)}")
        if not np.all(np.isfinite(t)):
            raise ValueError("a transfer function's table holds NaN or infinite values")
        if t.min() < 0 or t.max() > 1:
            raise ValueError(f"a transfer function's colours and opacities must lie in [0, 1], "
                             f"got values from {t.min():g} to {t.max():g}")
        self.table = t.astype(np.float32)
        self.table.flags.writeable = False
        self.value_range = _value_range(value_range)
        self.reference_step = _positive_or_none("reference_step", reference_step)
        self._preintegrated: dict[float, np.ndarray] = {}   # ratio -> table, made once
        self._for_step: dict[float, np.ndarray] = {}        # ratio -> table, made once

    @classmethod
    def from_colormap(cls, name: str, opacity: Sequence[Sequence[float]],
                      value_range: Sequence[float] | None = None, samples: int = 256,
                      reference_step: float | None = None) -> TransferFunction:
        """Matplotlib colormap `name` stretched over `value_range` (default: from the first to
        the last control point), with opacity from the control points `opacity`, a sequence
        of (value in data units, opacity in [0, 1]) with increasing values, linear between
        them and constant beyond; `samples` table entries."""
        import matplotlib

        if not isinstance(name, str) or name not in matplotlib.colormaps:
            raise ValueError(f"unknown colormap {name!r}; any of matplotlib.colormaps, e.g. "
                             f"gray, bone, viridis, magma, inferno, hot")
        try:
            points = np.array(opacity, dtype=np.float64)
        except (TypeError, ValueError):
            points = np.zeros((0, 0))
        if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2:
            raise ValueError(f"opacity must be at least 2 (value, opacity) control points, "
                             f"got {opacity!r}")
        values, alphas = points.T
        if not np.all(np.isfinite(points)):
            raise ValueError("opacity control points hold NaN or infinite values")
        if np.any(np.diff(values) <= 0):
            raise ValueError(f"opacity control point values must increase, got "
                             f"{[float(v) for v in values]}")
        if alphas.min() < 0 or alphas.max() > 1:
            raise ValueError(f"opacities must lie in [0, 1], got {[float(a) for a in alphas]}")
        lo, hi = _value_range((values[0], values[-1]) if value_range is None else value_range)
        if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) \
                or not 2 <= samples <= MAX_ENTRIES:
            raise ValueError(f"samples must be a whole number in [2, {MAX_ENTRIES}], "
                             f"got {samples!r}")
        u = np.linspace(0.0, 1.0, samples)
        rgba = np.array(matplotlib.colormaps[name](u), dtype=np.float64)
        rgba[:, 3] = np.interp(lo + u * (hi - lo), values, alphas)
        return cls(rgba, (lo, hi), reference_step)

    @classmethod
    def from_dict(cls, spec: dict) -> TransferFunction:
        """From the JSON form: {"colormap": NAME, "opacity": [[value, opacity], ...],
        "value_range": [lo, hi], "samples": K, "reference_step": S} (the last three optional)
        or {"table": [[r, g, b, a], ...], "value_range": [lo, hi], "reference_step": S}."""
        if not isinstance(spec, dict):
            raise ValueError("a transfer function file holds one JSON object")
        unknown = sorted(set(spec) - set(JSON_KEYS))
        if unknown:
            raise ValueError(f"unknown transfer function keys {unknown}; known: "
                             f"{', '.join(JSON_KEYS)}")
        if ("colormap" in spec) == ("table" in spec):
            raise ValueError("a transfer function names either a 'colormap' (with 'opacity') "
                             "or a 'table', not both or neither")
        step = spec.get("reference_step")
        if "table" in spec:
            if "value_range" not in spec:
                raise ValueError("a transfer function 'table' needs its 'value_range'")
            if {"opacity", "samples"} & set(spec):
                raise ValueError("'opacity' and 'samples' go with a 'colormap', not a 'table'")
            return cls(spec["table"], spec["value_range"], step)
        if "opacity" not in spec:
            raise ValueError("a transfer function 'colormap' needs 'opacity' control points")
        return cls.from_colormap(spec["colormap"], spec["opacity"], spec.get("value_range"),
                                 spec.get("samples", 256), step)

    @classmethod
    def load(cls, path: str | os.PathLike) -> TransferFunction:
        """A transfer function from a JSON file (the form of `from_dict`)."""
        from ..files.jsonfile import read_json

        path = Path(path)
        spec = read_json(path, "transfer function")
        try:
            return cls.from_dict(spec)
        except OverflowError:   # JSON reads any integer; a number bcl uses must fit a float
            raise ValueError(f"transfer function {path}: holds an integer beyond float's "
                             f"range; the numbers of a transfer function must be finite") \
                from None
        except (ValueError, TypeError) as exc:
            raise ValueError(f"transfer function {path}: {exc}") from None

    def save(self, path: str | os.PathLike) -> Path:
        """Write the table form of `from_dict` (atomically); `load` gives it back."""
        from ..files.atomic import write_text

        return write_text(path, json.dumps(self.to_dict()))

    def to_dict(self) -> dict:
        """The table form of `from_dict`: what `save` writes."""
        spec = {"table": self.table.tolist(), "value_range": list(self.value_range)}
        if self.reference_step is not None:
            spec["reference_step"] = self.reference_step
        return spec

    def for_step(self, ratio: float) -> np.ndarray:
        """(K, 4) float32: the table with each entry's opacity corrected for a step of
        `ratio` reference steps, 1 - (1 - alpha)^ratio, colours unchanged; what DVR looks
        up (cl/rendering/modes/dvr.cl: per entry on the host, so the per-sample loop holds
        no power). Values between entries interpolate the corrected entries."""
        ratio = _ratio(ratio)
        if ratio not in self._for_step:
            _make_room(self._for_step)
            table = self.table.astype(np.float64)
            table[:, 3] = 1.0 - (1.0 - table[:, 3]) ** ratio
            table = table.astype(np.float32)
            table.flags.writeable = False
            self._for_step[ratio] = table
        return self._for_step[ratio]

    def preintegrated(self, ratio: float) -> np.ndarray:
        """(P, P, 4) float32 pre-integrated table (Engel et al. 2001) for segments `ratio`
        reference steps long: entry [f, b] is the premultiplied RGBA of a segment whose value
        runs linearly from the table position f (front) to b (back), P = min(K, 256)
        positions spanning the value range; composited front to back from 2 (P - 1) + 2
        point samples (midpoints), each opacity corrected to its share of the segment, so
        every table entry between f and b is met. Made once per ratio (about a second)."""
        ratio = _ratio(ratio)
        if ratio not in self._preintegrated:
            _make_room(self._preintegrated)
            table = self._integrate(ratio)
            table.flags.writeable = False
            self._preintegrated[ratio] = table
        return self._preintegrated[ratio]

    def _integrate(self, ratio: float) -> np.ndarray:
        p = min(len(self), PRE_ENTRIES)
        x = np.linspace(0.0, len(self) - 1.0, p)       # positions, in table entries
        front, back = x[:, None], x[None, :]
        table = self.table.astype(np.float64)
        m = 2 * (p - 1) + 2
        colour = np.zeros((p, p, 3))
        transmitted = np.ones((p, p))
        for u in (np.arange(m) + 0.5) / m:
            at = front + (back - front) * u
            i = np.minimum(at.astype(int), len(self) - 2)
            w = (at - i)[..., None]
            rgba = table[i] * (1 - w) + table[i + 1] * w      # linear between entries
            alpha = 1.0 - (1.0 - rgba[..., 3]) ** (ratio / m)
            colour += (transmitted * alpha)[..., None] * rgba[..., :3]
            transmitted *= 1.0 - alpha
        return np.concatenate([colour, (1.0 - transmitted)[..., None]], axis=-1).astype(
            np.float32)

    def __call__(self, values: np.ndarray | float) -> np.ndarray:
        """(..., 4) RGBA at `values` (data units), interpolated as the kernel does."""
        lo, hi = self.value_range
        k = np.clip((np.asarray(values, np.float64) - lo) / (hi - lo), 0, 1) * (len(self) - 1)
        grid = np.arange(len(self))
        return np.stack([np.interp(k, grid, self.table[:, c]) for c in range(4)], axis=-1)

    def __len__(self) -> int:
        return len(self.table)

    @property
    def transparent(self) -> bool:
        """Every value has zero opacity: DVR through it shows only the background."""
        return not np.any(self.table[:, 3] > 0)

    def transparent_over(self, lo: float, hi: float, preintegrated: bool = False) -> bool:
        """Every value in [lo, hi] (data units) has zero opacity: the entries such values
        interpolate between are all transparent (the kernel's block test, on the host).
        Pre-integrated, the P x P table is read between its grid points, so the range
        widens to whole grid cells (cl/rendering/tf.h)."""
        vlo, vhi = self.value_range
        k = len(self)
        scale = (k - 1) / (vhi - vlo)
        xl = float(np.clip((lo - vlo) * scale, 0, k - 1))
        xh = float(np.clip((hi - vlo) * scale, 0, k - 1))
        if preintegrated:
            s = (min(k, PRE_ENTRIES) - 1) / (k - 1)
            xl, xh = np.floor(xl * s) / s, min((np.floor(xh * s) + 1) / s, k - 1)
        first, last = int(np.floor(xl)), int(np.ceil(xh))
        return not np.any(self.table[first:last + 1, 3] > 0)

    def opaque_span(self) -> tuple[int, int]:
        """(first, last) index of the entries with non-zero opacity; (K, -1) if none."""
        (opaque,) = np.nonzero(self.table[:, 3] > 0)
        return (int(opaque[0]), int(opaque[-1])) if len(opaque) else (len(self), -1)

    def next_opaque(self) -> np.ndarray:
        """(K,) int32: entry k's first entry at or after k with non-zero opacity (K if none),
        so a value range is transparent in one lookup (cl/rendering/tf.h)."""
        k = len(self)
        idx = np.where(self.table[:, 3] > 0, np.arange(k), k)
        return np.minimum.accumulate(idx[::-1])[::-1].astype(np.int32)

    def __repr__(self) -> str:
        lo, hi = self.value_range
        step = "" if self.reference_step is None else f", reference_step={self.reference_step:g}"
        return f"bcl.TransferFunction({len(self)} entries over [{lo:g}, {hi:g}]{step})"

"""The `analytic` pseudo-filter: a volume's known signal evaluated in the kernel itself.

Not a reconstruction (no samples are read): reference renderings against which the filters'
images are measured. It plugs into the same skeleton as a filter, in place of BCL_FILTER.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..lattice.signals import MarschnerLobb
from ..lattice.volume import BCCVolume, CCVolume, Volume


@dataclass(frozen=True)
class Analytic:
    """The Marschner-Lobb signal with the volume's parameters (cl/signals/marschner_lobb.cl)."""

    signal: MarschnerLobb
    name: ClassVar[str] = "analytic"
    source: ClassVar[str] = "signals/marschner_lobb.cl"
    image_layout: ClassVar[None] = None   # reads no volume
    includes: ClassVar[tuple[str, ...]] = ()
    fetches: ClassVar[int] = 0
    # the capabilities the ray caster asks (bcl.filters.registry.Filter has them too): no
    # samples to upload or to bound a skipping block by; evaluated at world positions
    reads_samples: ClassVar[bool] = False
    world_positions: ClassVar[bool] = True
    derivatives: ClassVar[int] = 1   # its exact gradient (bcl_signal_gradient) always shades
    overshoot: ClassVar[float] = 0.0  # no samples bound it (reads_samples)

    @property
    def defines(self) -> tuple[str, ...]:
        return ("BCL_SIGNAL", f"BCL_ML_FM={self.signal.fm!r}f",
                f"BCL_ML_ALPHA={self.signal.alpha!r}f")

    @classmethod
    def of(cls, volume: Volume) -> Analytic:
        """The analytic pseudo-filter of `volume`, or an error saying which volumes have one."""
        if not isinstance(volume, (BCCVolume, CCVolume)):
            raise TypeError(f"volume must be a bcl.BCCVolume or bcl.CCVolume, "
                            f"not {type(volume).__name__}")
        if not isinstance(volume.signal, MarschnerLobb):
            raise ValueError("filter 'analytic' needs a volume whose analytic signal the kernel "
                             "knows: one made by bcl.datasets.marschner_lobb or marschner_lobb_cc")
        return cls(volume.signal)

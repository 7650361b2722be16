"""Rendering modes: what a ray does with its samples. Each is one piece of OpenCL
(cl/rendering/modes/<name>.cl: its state, init, step, block test and finish) slotted into
the one marching skeleton (cl/rendering/raycast.cl) by the build-time define BCL_MODE, after
the shared helpers it calls. Adding a mode is its piece and one line in MODES.
"""
from __future__ import annotations

from dataclasses import dataclass

RAY = "rendering/ray.h"        # the value along a ray, the gradient, the ray: every mode's
SKIP = "rendering/skip.h"      # the skeleton's walk through the skipping grid
SHADE = "rendering/shade.h"    # Blinn-Phong
TF = "rendering/tf.h"          # the transfer function


@dataclass(frozen=True)
class Mode:
    """A rendering mode: its piece cl/rendering/modes/<name>.cl and the helpers it calls."""

    name: str
    summary: str
    helpers: tuple[str, ...]
    uses_tf: bool    # reads a transfer function (then the kernel gets its table)

    @property
    def source(self) -> str:
        return f"rendering/modes/{self.name}.cl"

    @property
    def pieces(self) -> tuple[str, ...]:
        """What the program joins before the skeleton, in order."""
        return (RAY, SKIP, *self.helpers, self.source)

    @property
    def defines(self) -> tuple[str, ...]:
        return (f"BCL_MODE={self.name}",)


MODES: dict[str, Mode] = {m.name: m for m in (
    Mode("iso", "first hit of an iso-surface, Blinn-Phong shaded", (SHADE,), False),
    Mode("dvr", "front-to-back emission-absorption through a transfer function",
         (SHADE, TF), True),
    Mode("mip", "maximum intensity projection, through a window or a transfer function",
         (TF,), True),
)}


def get_mode(name: str | Mode) -> Mode:
    """The mode `name` names, or a ValueError listing the valid ones."""
    if isinstance(name, Mode):
        return name
    if not isinstance(name, str) or name not in MODES:
        raise ValueError(f"unknown mode {name!r}; valid modes: {', '.join(MODES)}")
    return MODES[name]

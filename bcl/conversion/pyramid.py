"""A BCC-aware multiscale pyramid: each level again a BCC lattice, at twice the spacing of
the one before, made by the frequency-domain method (docs/conversion.md, "Pyramid").

Why it works: level k + 1 (cube side 2h) is a subset of level k's sub-lattice `a` (side h):
its `a` at a's even indices, its `b` at a's odd ones. Its Nyquist region, the Voronoi cell of
its reciprocal lattice (FCC, nearest points (1, 1, 0) / (2h)), is the rhombic dodecahedron
|u_i| + |u_j| <= 1/2 cycles per a-sample for every pair of axes (volume 1/4: the lattice's
density, 2 points per (2h)^3), inside a's Nyquist cube |u_i| <= 1/2, touching it only at
the cube's face centres. Inside that cube, (A + B') / 2 is the fine signal's own
spectrum there, where B' is `b` moved half a sample back along each axis: a's and b's
aliases with an odd index sum cancel, and those with an even sum lie outside the fine
lattice's rhombic dodecahedron |u_i| + |u_j| <= 1 (a CC sub-lattice alone would alias
them). Keep the coarse rhombic dodecahedron (an ideal low-pass), then take the even and
the odd samples. Exact for band-limited periodic signals with boundary "periodic" (tested
against cosines); "mirror", the default as in the conversion, extends each line half-sample
symmetrically, where the low-pass is diagonal in the DCT-II, so a scan does not ring from
the jump between its two ends (exact away from the faces only).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import scipy.fft

from ..files.lattice_file.output import check_output
from ..files.lattice_file.write import check_volume, save_levels
from ..lattice.levels import check_levels, level_shape, level_spacing, max_levels  # noqa: F401
from ..lattice.volume import BCCVolume, Volume, owned
from .fourier import check_boundary, shift_lines


def coarse_band(shape: tuple[int, ...], frequencies: list[np.ndarray]) -> np.ndarray:
    """The coarse rhombic dodecahedron on a frequency grid: True where |u_i| + |u_j| <= 1/2
    for every pair of axes, `frequencies` in cycles per sample along each axis (z, y, x).
    Its vertices on the axes, |u_i| = 1/2, are left out: there a's Nyquist term and b's,
    whose half-sample shift is ambiguous (fourier._phase sets it to 0), cannot be combined."""
    uz, uy, ux = (np.abs(u).reshape([-1 if a == i else 1 for a in range(3)])
                  for i, u in enumerate(frequencies))
    edge, nyquist = 0.5 + 1e-9, 0.5 - 1e-9
    band = (ux + uy <= edge) & (uy + uz <= edge) & (ux + uz <= edge)
    return np.broadcast_to(band & (ux < nyquist) & (uy < nyquist) & (uz < nyquist), shape)


def lowpass(c: np.ndarray, boundary: str) -> np.ndarray:
    """`c` (on a's grid) band-limited to the coarse rhombic dodecahedron."""
    if boundary == "periodic":
        spectrum = scipy.fft.rfftn(c, workers=-1)
        freqs = [np.fft.fftfreq(c.shape[0]), np.fft.fftfreq(c.shape[1]),
                 np.fft.rfftfreq(c.shape[2])]
        spectrum *= coarse_band(spectrum.shape, freqs)
        return scipy.fft.irfftn(spectrum, s=c.shape, workers=-1).astype(np.float32)
    # mirror: DCT-II, whose basis k along an axis of n samples has k / (2 n) cycles per sample
    spectrum = scipy.fft.dctn(c, type=2, norm="ortho", workers=-1)
    spectrum *= coarse_band(spectrum.shape, [np.arange(n) / (2 * n) for n in c.shape])
    return scipy.fft.idctn(spectrum, type=2, norm="ortho", workers=-1).astype(np.float32)


def halve(volume: BCCVolume, boundary: str = "mirror") -> BCCVolume:
    """The next coarser level of `volume`: a BCC volume at twice the spacing, the same
    origin, shape (nz // 2, ny // 2, nx // 2), band-limited to its own Nyquist region.
    It holds a filtered signal, so it carries no analytic `signal`."""
    check_boundary(boundary)
    if not isinstance(volume, BCCVolume):
        raise TypeError(f"halve takes a bcl.BCCVolume, not {type(volume).__name__}")
    if volume.coefficients_for is not None:
        raise ValueError(f"this volume holds coefficients for {volume.coefficients_for!r}, "
                         f"not samples; make the pyramid of the samples, then prefilter a level")
    if min(volume.shape) < 2:
        raise ValueError(f"a {' x '.join(map(str, volume.shape[::-1]))} volume cannot be "
                         f"halved: each sub-lattice needs at least 2 samples along every axis")
    b = volume.b
    for axis in range(3):   # b's values at a's points
        b = shift_lines(b, axis, boundary, shift=-0.5)
    c = lowpass(0.5 * (np.asarray(volume.a, dtype=np.float32) + b), boundary)
    m = level_shape(volume.shape, 1)
    even = tuple(slice(0, 2 * k, 2) for k in m)
    odd = tuple(slice(1, 2 * k, 2) for k in m)
    # a fresh copy each (ascontiguousarray returns a view where the slice is contiguous)
    a2, b2 = (owned(np.array(c[s], dtype=np.float32, order="C")) for s in (even, odd))
    coarse = BCCVolume(a2, b2, spacing=level_spacing(volume.spacing, 1), origin=volume.origin)
    coarse.space, coarse.direction = volume.space, volume.direction
    return coarse


def pyramid(volume: BCCVolume, levels: int, boundary: str = "mirror") -> list[BCCVolume]:
    """[volume, halve(volume), halve(halve(volume)), ...]: `levels` volumes in all."""
    check_levels(levels, volume.shape)
    out = [volume]
    while len(out) < levels:
        out.append(halve(out[-1], boundary))
    return out


def save(volume: Volume, path: str | os.PathLike, source: dict | None = None,
         force: bool = False, unit: str | None = None, levels: int = 1,
         boundary: str = "mirror") -> Path:
    """`bcl.save`: write `volume` (of any lattice) to a volume file
    (bcl.files.lattice_file.write.save_levels);
    `levels` > 1 adds a BCC-aware pyramid of that many levels in all, made in memory with
    `boundary` (`bcl.load(path, level=k)` reads level k). The output is checked before the
    pyramid is made, so a bad path costs no work."""
    check_volume(volume)
    check_levels(levels, volume.shape)
    if levels > 1 and not isinstance(volume, BCCVolume):
        raise ValueError(f"a pyramid (levels > 1) is made of BCC volumes; this is a "
                         f"{volume.lattice.upper()} one")
    check_output(path, force)
    volumes = pyramid(volume, levels, boundary) if levels > 1 else [volume]
    return save_levels(volumes, path, source, force, unit, boundary)

"""bcl.upsample_cc: CC to every lattice by Fourier shifts, against the signal itself.

The reference evaluates a band-limited periodic signal (a few cosines below Nyquist, along
axes and across them) in float64 at the world points of every coset, placed by the cosets'
offsets as the lattice's definition has them (tests/support/references.py)."""
import numpy as np
import pytest

import bcl
from bcl.conversion.fourier import upsample_cc
from support.references import FCC_OFFSETS

SHAPE = (8, 9, 10)             # (nz, ny, nx): even and odd sizes
SPACING = (0.5, 0.6, 0.7)      # (x, y, z), within the band-limited ("fourier") range
ORIGIN = (-1.0, 0.25, 2.0)
# (kx, ky, kz, phase, amplitude): every |k| below Nyquist on its axis (n / 2)
WAVES = ((1, 0, 0, 0.3, 1.0), (0, 2, 0, -0.7, 0.5), (0, 0, 3, 1.1, 0.4), (2, 1, 0, 0.2, 0.3),
         (1, -3, 2, -0.4, 0.25), (4, 0, 1, 0.9, 0.2))


def signal(x, y, z):
    """Periodic over the CC grid's box: period n h per axis."""
    n = np.array(SHAPE[::-1], float)
    u = [(c - o) / (m * h) for c, o, m, h in zip((x, y, z), ORIGIN, n, SPACING)]
    return sum(a * np.cos(2 * np.pi * (kx * u[0] + ky * u[1] + kz * u[2]) + p)
               for kx, ky, kz, p, a in WAVES)


def at_coset(offset) -> np.ndarray:
    """The signal at coset `offset`'s points: origin + h * ((i, j, k) + offset)."""
    k, j, i = np.meshgrid(*map(np.arange, SHAPE), indexing="ij")
    x, y, z = (o + h * (g + d) for o, h, g, d in zip(ORIGIN, SPACING, (i, j, k), offset))
    return signal(x, y, z)


def test_every_fcc_coset_is_the_signal_at_its_points():
    vol = upsample_cc(at_coset((0, 0, 0)), "fcc", spacing=SPACING, origin=ORIGIN,
                      boundary="periodic")
    assert isinstance(vol, bcl.FCCVolume)
    assert (vol.shape, vol.spacing, vol.origin) == (SHAPE, SPACING, ORIGIN)
    assert all(p.dtype == np.float32 for p in vol.planes)
    for s, (plane, offset) in enumerate(zip(vol.planes, FCC_OFFSETS, strict=True)):
        np.testing.assert_allclose(plane, at_coset(offset), rtol=0, atol=1e-5,
                                   err_msg=f"coset {s}")


def test_the_cc_samples_are_coset_zero_unchanged():
    data = at_coset((0, 0, 0))
    vol = bcl.upsample_cc(bcl.CCVolume(data, spacing=SPACING, origin=ORIGIN), "fcc")
    assert np.array_equal(vol.planes[0], data.astype(np.float32))
    cc = bcl.upsample_cc(data, "cc")
    assert isinstance(cc, bcl.CCVolume) and np.array_equal(cc.data, data.astype(np.float32))


def test_bcc_is_upsample_cc_to_bcc():
    data = at_coset((0, 0, 0))
    got = bcl.upsample_cc(data, "bcc", spacing=SPACING, boundary="periodic")
    want = bcl.upsample_cc_to_bcc(data, spacing=SPACING, boundary="periodic")
    assert isinstance(got, bcl.BCCVolume)
    assert all(np.array_equal(g, w) for g, w in zip(got.planes, want.planes, strict=True))
    np.testing.assert_allclose(got.b, at_coset((0.5, 0.5, 0.5)), rtol=0, atol=1e-5)


@pytest.mark.parametrize("lattice", ["hcp", "FCC", ""])
def test_an_unknown_lattice_is_refused_naming_the_known_ones(lattice):
    with pytest.raises(ValueError, match=f"unknown lattice '{lattice}'; known lattices: "
                                         f"cc, bcc, fcc"):
        bcl.upsample_cc(np.zeros((4, 4, 4)), lattice)


def test_an_unknown_boundary_is_refused():
    with pytest.raises(ValueError, match="unknown boundary 'wrap'"):
        bcl.upsample_cc(np.zeros((4, 4, 4)), "fcc", boundary="wrap")

"""Thick slices: the non-ringing interpolation along under-sampled axes
(bcl/conversion/interpolation.py) keeps `b` in the scan's range and reproduces band-limited
signals as the kernels' frequency responses say, against analytic references."""
import json
from pathlib import Path

import numpy as np
import pytest

import bcl
from bcl.conversion.interpolation import axis_interpolations
from bcl.conversion.pipeline import convert
from support.cli import run_bcl

THICK = (0.5, 0.5, 5.0)   # x, y, z: a 10x coarser slice axis


def edge_phantom(nz: int = 12, n: int = 31) -> np.ndarray:
    """CT-like values in HU: air (-1000) around a smooth in-plane Gaussian blob (well
    sampled: sigma 3 samples, so the in-plane Fourier shift is exact to float precision;
    centred on a sample, so the samples hold its peak),
    whose value jumps along z between soft tissue (40) and bone (1500) from slice to slice:
    edges the 10x coarser z axis cannot resolve. The range is exactly [-1000, 1500]."""
    z = np.arange(nz)[:, None, None]
    y, x = (np.mgrid[:n, :n] - (n - 1) / 2)[:, None]
    blob = np.exp(-(x**2 + y**2) / (2 * 3.0**2))
    profile = np.where((z % 5 == 2) | (z % 5 == 3), 1500.0, 40.0)
    return (-1000.0 + (profile + 1000.0) * blob).astype(np.float32)


@pytest.mark.parametrize("spacing, want", [
    ((0.57, 0.57, 5.0), ("fourier", "fourier", "cubic")),
    ((1.0, 1.0, 2.0), ("fourier", "fourier", "fourier")),   # 2x: not under-sampled yet
    ((3.0, 1.0, 1.0), ("cubic", "fourier", "fourier")),
])
def test_auto_is_cubic_only_along_axes_over_twice_the_finest(spacing, want):
    assert axis_interpolations(spacing) == want


@pytest.mark.parametrize("method", ["upsample", "resample"])
def test_sharp_edges_on_thick_slices_stay_in_the_input_range(method):
    cc = edge_phantom()
    convert_by = {"upsample": bcl.upsample_cc_to_bcc, "resample": bcl.resample_cc_to_bcc}[method]
    lo, hi = float(cc.min()), float(cc.max())
    span = hi - lo
    for interpolation in ("auto", "cubic", "linear"):
        vol = convert_by(cc, spacing=THICK, interpolation=interpolation)
        for name, sub in (("a", vol.a), ("b", vol.b)):
            # float32 rounding of the in-plane FFTs: far below one HU
            assert lo - 1e-4 * span <= sub.min() and sub.max() <= hi + 1e-4 * span, \
                (method, interpolation, name, sub.min(), sub.max())
    ringing = convert_by(cc, spacing=THICK, interpolation="fourier")
    assert ringing.b.max() > hi + 0.05 * span   # the test sees the overshoot it guards against


def cosine_along_z(omega: float, nz: int = 24, phase: float = 0.4):
    """cos(omega z + phase) on a thin grid, constant in x and y; and its values at b."""
    z = np.arange(nz, dtype=np.float64)
    samples = np.cos(omega * z + phase)[:, None, None] * np.ones((nz, 3, 3))
    at_b = np.cos(omega * (z + 0.5) + phase)
    return samples, at_b


def response(kind: str, omega: float) -> float:
    """The gain of the half-sample FIR at frequency omega (radians per sample): the hat
    gives cos(omega/2); Catmull-Rom at t = 1/2 weighs the samples -1/16, 9/16, 9/16, -1/16."""
    if kind == "linear":
        return float(np.cos(omega / 2))
    return float(9 / 8 * np.cos(omega / 2) - 1 / 8 * np.cos(3 * omega / 2))


@pytest.mark.parametrize("kind", ["cubic", "linear"])
@pytest.mark.parametrize("omega", [0.3, 0.8, 1.6])
def test_band_limited_cosine_within_the_kernels_known_error(kind, omega):
    samples, at_b = cosine_along_z(omega)
    vol = bcl.upsample_cc_to_bcc(samples, spacing=THICK, interpolation=kind)
    inner = slice(2, -2)     # the mirror boundary decides the faces' cells
    err = np.abs(vol.b[inner, 1, 1] - at_b[inner])
    fir = abs(1 - response(kind, omega))
    # clamping to the two neighbours can only move a value towards them: it adds at most the
    # distance from the true value to their mean, which for a unit cosine is 1 - cos(w/2)
    assert err.max() <= max(fir, 1 - np.cos(omega / 2)) + 1e-5
    # where the true value lies inside the neighbours' interval by more than the FIR error,
    # the clamp cannot act: the error is the FIR's own, |1 - H(w)| |cos|, and no more
    z = np.arange(len(at_b))[inner]
    left, right = np.cos(omega * z + 0.4), np.cos(omega * (z + 1) + 0.4)
    margin = np.minimum(at_b[inner] - np.minimum(left, right),
                        np.maximum(left, right) - at_b[inner])
    free = margin > fir + 1e-6
    assert free.sum() >= 3
    assert np.all(err[free] <= fir * np.abs(at_b[inner][free]) + 1e-5)


def test_out_of_core_equals_in_memory_with_a_cubic_axis(tmp_path):
    np.save(tmp_path / "scan.npy", edge_phantom(nz=10, n=21))
    paths = [convert(tmp_path / "scan.npy", tmp_path / f"{mode}.bcc.zarr", spacing=THICK,
                     out_of_core=mode == "dask", chunk=8) for mode in ("memory", "dask")]
    memory, dask = (bcl.load(p) for p in paths)
    np.testing.assert_array_equal(memory.a, dask.a)
    np.testing.assert_allclose(memory.b, dask.b, atol=1e-3)   # HU; FFT rounding differs


def test_cli_says_what_it_chose_and_records_it(tmp_path):
    np.save(tmp_path / "scan.npy", edge_phantom(nz=8, n=15))
    out = tmp_path / "scan.bcc.zarr"
    done = run_bcl("convert", str(tmp_path / "scan.npy"), str(out), "--spacing", "0.5,0.5,5")
    assert done.returncode == 0, done.stderr
    said = [line for line in done.stdout.splitlines() if line.startswith("bcl convert:")]
    assert len(said) == 1 and "z spacing 5 is 10x the finest" in said[0] \
        and "cubic" in said[0], done.stdout
    attrs = json.loads(Path(out, "zarr.json").read_text())["attributes"]["bcl"]
    assert attrs["source"]["interpolation"] == {"x": "fourier", "y": "fourier", "z": "cubic"}
    again = run_bcl("convert", str(tmp_path / "scan.npy"), str(out), "--spacing", "0.5,0.5,5",
                    "--interpolation", "fourier", "--force")
    assert again.returncode == 0 and "bcl convert:" not in again.stdout, again.stdout
    assert bcl.load(out).b.max() > 1500   # what the override asked for: the ringing one


def test_isotropic_resampling_of_thick_slices_stays_in_the_input_range(tmp_path):
    cc = edge_phantom(nz=6)   # in-plane wide enough that the blob is air at the faces
    np.save(tmp_path / "scan.npy", cc)
    lines: list[str] = []
    path = convert(tmp_path / "scan.npy", tmp_path / "iso.bcc.zarr", spacing=THICK,
                   isotropic=True, say=lines.append)
    vol = bcl.load(path)
    assert vol.spacing == (0.5, 0.5, 0.5) and vol.a.shape[0] == 51
    assert len(lines) == 1 and "resampling to the finest along z" in lines[0], lines
    # the file says what made it: cubic along z for the resampling, then band-limited b
    assert vol.source["isotropic_interpolation"] == {"x": "fourier", "y": "fourier",
                                                     "z": "cubic"}
    assert vol.source["interpolation"] == {"x": "fourier", "y": "fourier", "z": "fourier"}
    lo, hi = float(cc.min()), float(cc.max())
    for sub in (vol.a, vol.b):   # after the cubic resampling every axis is fine: b is Fourier
        assert lo - 1e-4 * (hi - lo) <= sub.min() and sub.max() <= hi + 1e-4 * (hi - lo)
    ringing = bcl.load(convert(tmp_path / "scan.npy", tmp_path / "f.bcc.zarr", spacing=THICK,
                               isotropic=True, interpolation="fourier"))
    assert ringing.a.max() > hi + 0.05 * (hi - lo)


def test_neither_method_oversamples_the_thick_axis():
    """How the BCC lattice of a thick-slice scan is sized: `upsample` keeps the scan's
    spacing on every axis (`a` is the scan, `b` as many samples again: twice the samples,
    never a finer z), `resample` scales every axis alike by sqrt(2), so z gets no more
    samples per millimetre than x and y and the lattice holds 1 / sqrt(2) of the scan's
    samples per unit volume (the density the same spherical band needs on BCC)."""
    scan = bcl.CCVolume(edge_phantom(nz=24, n=31), spacing=THICK)
    up = bcl.upsample_cc_to_bcc(scan)
    assert up.shape == scan.shape and up.spacing == scan.spacing
    assert up.samples == 2 * scan.samples
    rs = bcl.resample_cc_to_bcc(scan)
    ratios = np.asarray(rs.spacing) / np.asarray(scan.spacing)
    np.testing.assert_allclose(ratios, np.sqrt(2), rtol=1e-12)   # z no finer than x, y
    per_volume = 2 / np.prod(rs.spacing) / (1 / np.prod(scan.spacing))   # BCC: 2 per cell
    assert per_volume == pytest.approx(1 / np.sqrt(2), rel=1e-12)
    # in counts: floor((n - 1) / sqrt(2)) + 1 samples per axis stay inside the scan's box
    counts = [int((n - 1) / np.sqrt(2)) + 1 for n in scan.shape]
    assert rs.shape == tuple(counts)
    assert rs.samples / scan.samples <= 0.75

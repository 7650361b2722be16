"""CC to BCC: the frequency-domain upsampling and resampling against analytic signals."""
import numpy as np
import pytest

import bcl
from bcl.conversion.fourier import half_shift, interpolation_matrix
from bcl.conversion.pipeline import convert


def trig_signal(shape, axis):
    """A periodic band-limited signal on the grid `shape` varying along `axis` with every
    frequency below Nyquist and, for even sizes, the Nyquist cosine; plus a mild variation
    along the other axes. Returns (samples at the grid, samples at the cell centres)."""
    def f(coords):
        n = shape[axis]
        t = coords[axis]
        val = np.zeros_like(t)
        for k in range(1, (n - 1) // 2 + 1):
            val += np.cos(2 * np.pi * k * t / n + 0.3 * k) / k
        if n % 2 == 0:
            val += 0.7 * np.cos(np.pi * t)          # the Nyquist term: 0 at half samples
        for other in set(range(3)) - {axis}:
            val += 0.2 * np.sin(2 * np.pi * coords[other] / shape[other])
        return val
    grid = np.meshgrid(*(np.arange(n, dtype=float) for n in shape), indexing="ij")
    return f(grid), f([g + 0.5 for g in grid])


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("n", [16, 15])
def test_periodic_mode_is_exact_on_band_limited_signals(axis, n):
    shape = [9, 10, 11]
    shape[axis] = n
    samples, centres = trig_signal(tuple(shape), axis)
    vol = bcl.upsample_cc_to_bcc(samples, boundary="periodic")
    scale = np.abs(centres).max()
    assert np.abs(vol.b - centres).max() < 2e-6 * max(scale, 1) * 4
    assert np.array_equal(vol.a, samples.astype(np.float32))


def test_nyquist_bin_keeps_the_result_real_and_right():
    n = 8
    samples = np.cos(np.pi * np.arange(n))[None, None, :] * np.ones((3, 4, 1))
    b = half_shift(samples, "periodic")
    assert b.dtype == np.float32
    assert np.abs(b).max() < 1e-6       # cos(pi (m + 1/2)) = 0


def smooth_non_periodic(x, y, z):
    return (
        np.exp(-((x - 3.0) ** 2 + (y - 9.0) ** 2) / 30.0) * np.cos(0.35 * z)
        + 0.05 * x
        - 0.03 * y * z / 10
    )


def test_mirror_mode_beats_the_eight_neighbour_average():
    shape = (20, 18, 22)
    vol = bcl.BCCVolume.from_function(
        smooth_non_periodic, shape, ((0, shape[2] - 1), (0, shape[1] - 1), (0, shape[0] - 1))
    )
    up = bcl.upsample_cc_to_bcc(vol.a, boundary="mirror")
    avg = (
        sum(
            vol.a[dz : dz + shape[0] - 1, dy : dy + shape[1] - 1, dx : dx + shape[2] - 1]
            for dz in (0, 1)
            for dy in (0, 1)
            for dx in (0, 1)
        )
        / 8.0
    )
    inner = (slice(0, -1),) * 3  # b's last layer lies outside the data
    err_fft = np.sqrt(np.mean((up.b[inner] - vol.b[inner]) ** 2))
    err_avg = np.sqrt(np.mean((avg - vol.b[inner]) ** 2))
    # The mirror's kink (a non-zero normal derivative at the faces) rings within a cell or two
    # of the faces: measured 0.26x the average's error over all cells, 0.06x two cells in.
    assert err_fft < 0.35 * err_avg, (err_fft, err_avg)
    deep = tuple(slice(2, n - 3) for n in shape)
    err_fft_deep = np.sqrt(np.mean((up.b[deep] - vol.b[deep]) ** 2))
    err_avg_deep = np.sqrt(np.mean((avg[deep] - vol.b[deep]) ** 2))
    assert err_fft_deep < 0.1 * err_avg_deep, (err_fft_deep, err_avg_deep)
    periodic = bcl.upsample_cc_to_bcc(vol.a, boundary="periodic")
    err_per = np.sqrt(np.mean((periodic.b[inner] - vol.b[inner]) ** 2))
    assert err_fft < 0.5 * err_per  # the periodic jump rings; mirror does not


def ml_errors(volume: bcl.BCCVolume) -> tuple[float, float]:
    """RMS error of each sub-lattice against the analytic signal, inner samples only."""
    ref = bcl.BCCVolume.from_function(bcl.signals.MarschnerLobb(), volume.shape, volume.bounds)
    inner = (slice(1, -1),) * 3
    return tuple(
        float(np.sqrt(np.mean((getattr(volume, s)[inner] - getattr(ref, s)[inner]) ** 2)))
        for s in "ab"
    )


def test_marschner_lobb_upsampled_vs_sampled_directly():
    cc = bcl.datasets.marschner_lobb_cc(64)
    up = bcl.upsample_cc_to_bcc(cc)
    err_a, _ = ml_errors(up)
    assert err_a < 1e-6  # a is the CC data itself
    # b over the same cells as the average: inner cells, not b's outside last layer
    err_b = float(
        np.sqrt(
            np.mean(
                (up.b[1:-2, 1:-2, 1:-2] - bcl.datasets.marschner_lobb(64).b[1:-2, 1:-2, 1:-2]) ** 2
            )
        )
    )
    direct = bcl.datasets.marschner_lobb(64)
    avg = (
        sum(
            cc.a[dz : dz + 63, dy : dy + 63, dx : dx + 63]
            for dz in (0, 1)
            for dy in (0, 1)
            for dx in (0, 1)
        )
        / 8.0
    )
    err_avg = float(np.sqrt(np.mean((avg[1:-1, 1:-1, 1:-1] - direct.b[1:-2, 1:-2, 1:-2]) ** 2)))
    print(f"ML 64^3: upsampled b RMS error {err_b:.5f}, 8-neighbour average {err_avg:.5f}")
    assert err_b < 0.5 * err_avg
    assert up.signal is cc.signal


def test_resampling_stores_29_percent_fewer_samples():
    cc = bcl.datasets.marschner_lobb_cc(64)
    rs = bcl.resample_cc_to_bcc(cc)
    assert rs.samples / cc.samples == pytest.approx(1 / np.sqrt(2), abs=0.02)
    assert rs.spacing[0] == pytest.approx(np.sqrt(2) * cc.spacing[0])
    err = ml_errors(rs)
    up = ml_errors(bcl.upsample_cc_to_bcc(cc))
    print(f"ML 64^3: resampled a/b RMS {err[0]:.5f}/{err[1]:.5f}, upsampled b {up[1]:.5f}")
    assert max(err) < 0.02
    lo, hi = rs.bounds[0]
    assert lo == cc.bounds[0][0] and hi <= cc.bounds[0][1] + 1e-9


def test_interpolation_matrix_reproduces_samples_and_shift():
    n = 12
    rng = np.random.default_rng(0)
    x = rng.random(n)
    for boundary in ("mirror", "periodic"):
        t = interpolation_matrix(n, np.arange(n, dtype=float), boundary)
        np.testing.assert_allclose(t @ x, x, atol=1e-5)
        half = interpolation_matrix(n, np.arange(n) + 0.5, boundary) @ x
        from bcl.conversion.fourier import shift_lines

        np.testing.assert_allclose(
            half, shift_lines(x[None, None, :], 2, boundary)[0, 0], atol=1e-5
        )


@pytest.mark.parametrize(
    "bad, words",
    [
        (np.zeros((4, 4)), "3D"),
        (np.zeros((0, 3, 3)), "empty"),
        (np.full((3, 3, 3), np.nan), "NaN"),
    ],
)
def test_bad_cc_input(bad, words):
    with pytest.raises(ValueError, match=words):
        bcl.upsample_cc_to_bcc(bad)


def test_unknown_boundary():
    with pytest.raises(ValueError, match="boundary"):
        bcl.upsample_cc_to_bcc(np.zeros((3, 3, 3)), boundary="zero")


@pytest.mark.parametrize("dtype", ["float32", "float64", "uint16"])
def test_a_raw_scan_of_any_sample_type_converts_in_memory(dtype, tmp_path):
    """A raw file read little-endian (float32 ones came back as '<f4' arrays, which once
    made the in-memory path refuse its own samples): `a` is the file's samples, `b` the
    half-shift of them, as bcl.conversion.fourier.half_shift gives from a float64 copy."""
    data = (np.random.default_rng(1).random((8, 10, 12)) * 1000).astype(dtype)
    raw = tmp_path / "scan.raw"
    data.tofile(raw)
    out = convert(raw, tmp_path / "o.bcc.zarr", shape=(12, 10, 8), dtype=dtype,
                      out_of_core=False)
    vol = bcl.load(out)
    np.testing.assert_array_equal(vol.a, data.astype(np.float32))
    want = half_shift(data.astype(np.float64))
    np.testing.assert_allclose(vol.b, want, rtol=1e-5, atol=1e-3)

"""16-bit samples (unorm16, half) against the float32 path, with bounds derived from each
precision's quantisation step; the renderer's skipping stays exact on the stored values."""
import numpy as np
import pytest

import bcl
import bcl.cli
from bcl.errors import DeviceError
from bcl.filters.registry import FILTERS, filters_for
from bcl.kernels import precision as prec
from bcl.kernels.storage import check_half_images
from support.cli import run_bcl
from support.coverage import one_per_storage_path, tiered
from support.tolerances import atol
from support.volumes import random_bcc

HALF_ROUNDOFF = 2.0**-11   # binary16's unit roundoff: |fl(x) - x| <= 2^-11 |x|


def sample_error_bound(volume, precision: str) -> float:
    """The largest error of one stored sample: half the unorm16 step (range / 65535), or the
    half roundoff of the largest |value|. Every filter's weights are non-negative and sum
    to one, so a reconstructed value is off by no more."""
    lo, hi = volume.value_range
    if precision == "unorm16":
        return (hi - lo) / prec.UNORM16_MAX / 2
    return HALF_ROUNDOFF * max(abs(lo), abs(hi))


def test_half_roundoff_is_binary16s():
    x = np.random.default_rng(3).uniform(-500, 500, 10_000)
    assert np.all(np.abs(x.astype(np.float16) - x) <= HALF_ROUNDOFF * np.abs(x))


def lattice_volume(name):
    """A random volume of the filter's lattice, off-centre values (offset matters)."""
    if FILTERS[name].lattice == "cc":
        rng = np.random.default_rng(2)
        return bcl.CCVolume(40 + 300 * rng.random((7, 9, 11)), spacing=(0.5, 0.7, 1.3))
    vol = random_bcc()
    return bcl.BCCVolume(40 + 300 * vol.a, 40 + 300 * vol.b, spacing=vol.spacing,
                         origin=vol.origin)


def inner_points(vol, count=1500, seed=4):
    (x0, x1), (y0, y1), (z0, z1) = vol.bounds
    return np.random.default_rng(seed).uniform((x0, y0, z0), (x1, y1, z1), (count, 3))


SAMPLED = filters_for("bcc") + filters_for("cc")   # FCC: test_fcc_filters
# Every filter with unorm16 in buffers; the other precision and storage pairs with one filter
# per storage path (support/coverage.py: what a precision changes is the storage's loads).
# First tier: one filter per storage path everywhere; the second: the other filters.
QUANTISED_CASES = tiered([(n, "unorm16", "buffer") for n in SAMPLED] + [
    (n, precision, storage) for precision in ("unorm16", "half") for storage in ("buffer", "image")
    if (precision, storage) != ("unorm16", "buffer") for n in one_per_storage_path(SAMPLED)],
    lambda case: case[0] in one_per_storage_path(SAMPLED))


@pytest.mark.parametrize("name, precision, storage", QUANTISED_CASES)
def test_sampled_values_within_the_quantisation_bound(name, precision, storage, device):
    vol = lattice_volume(name)
    pts = inner_points(vol)
    ref = bcl.sample(vol, pts, name, device=device, storage=storage)
    one_channel = storage == "image" and FILTERS[name].image_layout != "rg"
    if precision == "half" and one_channel:
        try:
            check_half_images(device, "the test")
        except DeviceError:   # the device misreads them: refused with a clear error
            with pytest.raises(DeviceError, match="precision='unorm16'"):
                bcl.sample(vol, pts, name, device=device, storage=storage, precision=precision)
            return
    got = bcl.sample(vol, pts, name, device=device, storage=storage, precision=precision)
    bound = sample_error_bound(vol, precision)
    err = np.abs(got.astype(np.float64) - ref)
    # float32 arithmetic of either path (relative to the values' scale) beside the bound
    rounding = 2 * atol(device, storage) * max(abs(v) for v in vol.value_range)
    assert err.max() <= bound + rounding, (err.max(), bound)
    assert err.max() > 0   # the 16-bit path really ran: the step is far above float32's


def test_unorm16_reaches_both_ends_and_half_refuses_what_it_cannot_hold():
    vol = lattice_volume("box-linear")
    enc = prec.encode(vol, "unorm16")
    u = np.concatenate([p.ravel() for p in enc.planes])
    assert u.min() == 0 and u.max() == prec.UNORM16_MAX
    big = bcl.BCCVolume(np.full((3, 3, 3), 1e5), np.zeros((3, 3, 3)))
    with pytest.raises(ValueError, match="unorm16"):
        prec.encode(big, "half")
    with pytest.raises(ValueError, match="expected one of"):
        bcl.sample(vol, np.zeros((1, 3)), precision="int8")


@pytest.mark.parametrize("precision", ["unorm16", "half"])
@pytest.mark.parametrize("mode", ["iso", "dvr"])
def test_skipping_changes_no_pixel_with_16_bit_samples(mode, precision, device):
    """The skipping grid comes from the values the device reads, so skipping stays exact."""
    vol = bcl.datasets.marschner_lobb(12)
    settings = dict(iso=0.5) if mode == "iso" else dict(
        tf=bcl.TransferFunction.from_colormap("viridis", [(0.45, 0), (0.6, 0.8)]))
    made = dict(mode=mode, device=device, storage="buffer", precision=precision)
    on_r = bcl.Renderer(vol, "box-linear", skipping=True, block_cells=2, **made)
    off_r = bcl.Renderer(vol, "box-linear", skipping=False, **made)
    cam = bcl.Camera((0.3, -4, 1.2), (0, 0, 0), (0, 0, 1), 30)
    on, off = (r.frame(cam, (24, 20), return_depth=True, **settings) for r in (on_r, off_r))
    np.testing.assert_array_equal(on[0], off[0])
    np.testing.assert_array_equal(on[1], off[1])
    assert on[0][..., 3].any()


def test_render_cli_takes_precision(tmp_path):
    out = tmp_path / "ml.png"
    assert bcl.cli.main(["render", "--size", "24x16", "--precision", "unorm16",
                         "--out", str(out)]) == 0
    assert out.stat().st_size > 0
    bad = run_bcl("render", "--precision", "fp8", "--out", str(out))
    last = bad.stderr.strip().splitlines()[-1]   # argparse's usage, then the error
    assert bad.returncode == 2 and "--precision" in last and "unorm16" in last, bad.stderr

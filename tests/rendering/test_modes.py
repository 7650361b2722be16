"""Modes dvr and mip against the independent numpy ray caster, and their conventions."""
import numpy as np
import pytest
from scipy import ndimage

import bcl
from bcl.filters.registry import FILTERS
from support.coverage import REPRESENTATIVE, filter_storage_cases, tiered
from support.render_reference import composite, maximum, pixel_directions

W, H = 48, 36          # non-square on purpose
CAMERA = bcl.Camera.orbit((0, 0, 0), azimuth=35, elevation=25, distance=6.0, fov=30)
DIRS = pixel_directions(CAMERA.eye, CAMERA.target, CAMERA.up, CAMERA.fov, W, H)
POINTS = [(0.3, 0.0), (0.5, 0.05), (0.7, 0.3)]
TF = bcl.TransferFunction.from_colormap("viridis", POINTS, samples=64)

# Float32 against float64, same sample distances and table: positions and values differ by
# about 1e-6, which moves each sample's opacity by at most ~1e-5 (the table's steepest slope
# is 1.5 per unit); over the ~130 samples of a ray that stays below 2e-4 (measured: 1.2e-5).
# A shifted sample (the midpoint rule instead of the segment's end) is off by ~1e-2.
SAME_SAMPLES = 2e-4


@pytest.fixture(scope="module")
def ml():
    return bcl.datasets.marschner_lobb(32)


def test_dvr_of_the_analytic_signal_matches_numpy_compositing(ml, device):
    step = 0.5 * min(ml.spacing)
    ref = composite(bcl.signals.marschner_lobb, CAMERA.eye, DIRS, ml.bounds, step, TF.table,
                    TF.value_range, step)
    img = bcl.render(ml, "analytic", mode="dvr", tf=TF, camera=CAMERA, size=(W, H),
                     early_termination=False, device=device)
    assert ref[..., 3].mean() > 0.2      # a real image, not an empty one
    np.testing.assert_allclose(img, ref, rtol=0, atol=SAME_SAMPLES)


def test_dvr_of_a_trilinear_cc_volume_matches_numpy_compositing(device, storage):
    cc = bcl.datasets.marschner_lobb_cc(24)

    def trilinear(x, y, z):   # scipy's, on the same samples, clamped at the border
        index = [(np.asarray(c) - o) / h
                 for c, o, h in zip((z, y, x), cc.origin[::-1], cc.spacing[::-1])]
        return ndimage.map_coordinates(cc.a.astype(np.float64), index, order=1, mode="nearest")

    step = 0.5 * min(cc.spacing)
    ref = composite(trilinear, CAMERA.eye, DIRS, cc.bounds, step, TF.table, TF.value_range, step)
    img = bcl.render(cc, "cc-trilinear", mode="dvr", tf=TF, camera=CAMERA, size=(W, H),
                     early_termination=False, device=device, storage=storage)
    assert ref[..., 3].mean() > 0.2
    tol = 1.5e-2 if (storage == "image" and device.is_gpu) else SAME_SAMPLES  # texture weights
    np.testing.assert_allclose(img, ref, rtol=0, atol=tol)


def test_mip_matches_the_sampled_and_the_dense_maximum(ml, device):
    """Same samples: float32 agreement. Dense sampling (step / 16): the sampled maximum is
    lower by at most (1/2) max|f''| (step / 2)^2, with |f''| <= 352 for Marschner-Lobb
    (alpha (2 pi fM pi / 2)^2 / (2 (1 + alpha)) from the rings, 1 from z): 0.045 here
    (measured 0.037); the ends of each ray are sampled exactly."""
    step = 0.5 * min(ml.spacing)
    img, depth = bcl.render(ml, "analytic", mode="mip", window=(0.5, 1.0), camera=CAMERA,
                            size=(W, H), return_depth=True, device=device)
    top, where = maximum(bcl.signals.marschner_lobb, CAMERA.eye, DIRS, ml.bounds, step)
    hit = np.isfinite(where)
    assert hit.mean() > 0.3
    grey = np.where(hit, np.clip(top, 0, 1), 0)   # window (0.5, 1): grey = value on [0, 1]
    np.testing.assert_allclose(img[..., 0], grey, rtol=0, atol=1e-5)
    np.testing.assert_array_equal(img[..., 0], img[..., 2])
    np.testing.assert_array_equal(img[..., 3], hit.astype(np.float32))
    np.testing.assert_allclose(depth[hit], where[hit], rtol=0, atol=1e-4)
    assert np.all(np.isinf(depth[~hit]))
    dense, _ = maximum(bcl.signals.marschner_lobb, CAMERA.eye, DIRS, ml.bounds, step / 16)
    below = np.clip(dense, 0, 1)[hit] - img[..., 0][hit]
    bound = 0.5 * 352 * (step / 2) ** 2
    assert below.max() <= bound and below.min() >= -1e-5


def test_mip_through_the_transfer_function(ml, device):
    img, depth = bcl.render(ml, "analytic", mode="mip", tf=TF, camera=CAMERA, size=(W, H),
                            return_depth=True, device=device)
    top, _ = maximum(bcl.signals.marschner_lobb, CAMERA.eye, DIRS, ml.bounds,
                     0.5 * min(ml.spacing))
    want = TF(np.where(np.isfinite(top), top, TF.value_range[0]))
    want = np.concatenate([want[..., :3] * want[..., 3:], want[..., 3:]], axis=-1)
    np.testing.assert_allclose(img, want, rtol=0, atol=1e-4)


def test_opacity_correction_keeps_the_image_when_the_step_halves(ml, device):
    """With correction, halving the step only refines the Riemann sum (measured mean change
    1.0e-3, then 4.4e-4 for the next halving); without it (opacities taken per step) the
    image darkens by about 20 times as much."""
    step = 0.5 * min(ml.spacing)
    tf = bcl.TransferFunction(TF.table, TF.value_range, reference_step=step)
    kw = dict(mode="dvr", camera=CAMERA, size=(W, H), device=device)
    coarse = bcl.render(ml, "analytic", tf=tf, step=step, **kw)
    fine = bcl.render(ml, "analytic", tf=tf, step=step / 2, **kw)
    per_step = bcl.TransferFunction(TF.table, TF.value_range, reference_step=step / 2)
    uncorrected = bcl.render(ml, "analytic", tf=per_step, step=step / 2, **kw)
    corrected_change = np.abs(fine - coarse).mean()
    assert corrected_change < 2e-3
    assert np.abs(uncorrected - coarse).mean() > 5 * corrected_change


@pytest.mark.parametrize("name", ["box-linear", "analytic"])
def test_early_termination_changes_no_pixel_beyond_the_light_left(ml, device, name):
    """A ray stops once its opacity reaches 0.99: what it leaves is at most the 1% of light
    still transmitted, times colours of at most 1."""
    kw = dict(mode="dvr", tf=TF, camera=CAMERA, size=(W, H), return_depth=True, device=device)
    on, depth_on = bcl.render(ml, name, **kw)
    off, depth_off = bcl.render(ml, name, early_termination=False, **kw)
    assert (on[..., 3] >= 0.99).mean() > 0.1       # it did stop rays
    assert np.abs(on - off).max() <= 0.01 + 1e-6
    np.testing.assert_array_equal(depth_on, depth_off)   # the first visible sample


def test_a_transparent_transfer_function_gives_the_background(ml, device):
    clear = bcl.TransferFunction(np.zeros((4, 4)), (0, 1))
    with pytest.warns(UserWarning, match="transparent"):
        img, depth = bcl.render(ml, "box-linear", mode="dvr", tf=clear, size=(20, 16),
                                return_depth=True, device=device)
    assert not img.any() and np.all(np.isinf(depth))
    # opaque only beyond the data range: the same
    beyond = bcl.TransferFunction.from_colormap("gray", [(2.0, 0), (3.0, 1)])
    with pytest.warns(UserWarning, match="transparent"):
        assert not bcl.render(ml, mode="dvr", tf=beyond, size=(20, 16), device=device).any()


BALL_C, BALL_R = (0.5, 0.3, -0.2), 0.3
FRONT = bcl.Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), fov=30)


@pytest.mark.parametrize("mode", ["dvr", "mip"])
def test_orientation_of_an_off_centre_ball(mode, device):
    """An off-centre bright ball seen from +z with y up appears right of centre (+x) and above
    it (row 0 at the top), where the camera convention puts its centre."""
    c = np.asarray(BALL_C)

    def ball(x, y, z):
        return np.clip(1 - np.sqrt((x - c[0])**2 + (y - c[1])**2 + (z - c[2])**2) / BALL_R, 0, 1)

    vol = bcl.BCCVolume.from_function(ball, (33, 33, 33), ((-1, 1),) * 3)
    tf = bcl.TransferFunction.from_colormap("gray", [(0.05, 0), (1.0, 1.0)])
    settings = dict(tf=tf) if mode == "dvr" else dict(window=(0.5, 1.0))
    img = bcl.render(vol, "box-linear", mode=mode, camera=FRONT, size=(W, H), device=device,
                     **settings)
    lum = img[..., 0]
    rows, cols = np.mgrid[:H, :W]
    t = np.tan(np.radians(FRONT.fov) / 2)
    dist = 5 - BALL_C[2]
    want_col = (BALL_C[0] / dist / (t * W / H) + 1) * W / 2 - 0.5
    want_row = (1 - BALL_C[1] / dist / t) * H / 2 - 0.5
    assert abs((lum * cols).sum() / lum.sum() - want_col) < 1.0
    assert abs((lum * rows).sum() / lum.sum() - want_row) < 1.0


# every filter in iso (the programs test_render builds), dvr and mip with the filters that
# stand for the others (and the analytic signal) in the first tier, the rest in the second
MODE_CASES = tiered(
    [(name, storage, mode) for mode in ("iso", "dvr", "mip")
     for name, storage in [*filter_storage_cases([n for n, f in FILTERS.items()
                                                  if f.lattice == "bcc"]),
                           ("analytic", "buffer")]],
    lambda case: case[2] == "iso" or case[0] in (*REPRESENTATIVE[:3], "analytic"))


@pytest.mark.parametrize("name, storage, mode", MODE_CASES)
def test_every_filter_renders_in_every_mode(name, mode, ml, device, storage):
    """Finite, premultiplied (colour <= alpha), alpha in [0, 1], depth inf exactly where
    nothing shows; and like the analytic rendering of the same mode: SSIM of the luminance
    above 0.7 (measured at 32^3 x 2 on PoCL: iso 0.78-0.85, the cubic B-splines lowest, as
    they blur the rings most; dvr 0.96-0.98; mip 0.94-0.97). Every filter on buffers, and
    images for one filter per storage path (support/coverage.py); the analytic signal reads
    no storage."""
    from skimage.metrics import structural_similarity

    settings = {"iso": {}, "dvr": dict(tf=TF), "mip": {}}[mode]
    kw = dict(mode=mode, camera=CAMERA, size=(W, H), return_depth=True, device=device,
              **settings)
    img, depth = bcl.render(ml, name, storage=storage, **kw)
    assert np.all(np.isfinite(img)) and not np.isnan(depth).any()
    assert img.min() >= 0 and img[..., 3].max() <= 1 + 1e-6
    assert np.all(img[..., :3] <= img[..., 3:] + 1e-6)
    assert np.array_equal(np.isinf(depth), img[..., 3] == 0)
    ref = bcl.render(ml, "analytic", **kw)[0]
    lum, ref_lum = img[..., :3].mean(axis=2), ref[..., :3].mean(axis=2)
    assert structural_similarity(lum, ref_lum, data_range=1.0) > 0.7


def test_dvr_gradient_shading_darkens_by_the_light_angle(ml, device):
    kw = dict(mode="dvr", tf=TF, camera=CAMERA, size=(W, H), device=device)
    flat = bcl.render(ml, "analytic", **kw)
    lit = bcl.render(ml, "analytic", shading=bcl.Shading(specular=0.0), **kw)
    np.testing.assert_allclose(lit[..., 3], flat[..., 3], atol=1e-6)   # opacity unchanged
    assert np.all(lit[..., :3] <= flat[..., :3] * 0.9 + 1e-6)    # ambient + diffuse <= 0.9
    assert lit[..., :3].mean() < 0.8 * flat[..., :3].mean()


def test_preintegrated_dvr_matches_numpy_segment_integration(ml, device):
    """Each segment's value linear between its end samples (clamped to the table's range),
    integrated by numpy from 64 subsamples per segment: the kernel's table is exact at its
    nodes (one per entry), bilinear between them, and scales the shorter last segment by the
    power law; measured max 2.8e-4 on this smooth table."""
    step = 0.5 * min(ml.spacing)
    ref = composite(bcl.signals.marschner_lobb, CAMERA.eye, DIRS, ml.bounds, step, TF.table,
                    TF.value_range, step, subsamples=64)
    img = bcl.render(ml, "analytic", mode="dvr", tf=TF, camera=CAMERA, size=(W, H),
                     early_termination=False, preintegrated=True, device=device)
    np.testing.assert_allclose(img, ref, rtol=0, atol=1e-3)


BAND = bcl.TransferFunction.from_colormap(
    "viridis", [(0.40, 0), (0.45, 0.0), (0.47, 0.6), (0.49, 0), (0.6, 0)], value_range=(0, 1))


def test_preintegration_matches_a_finer_step_on_a_narrow_band(ml, device):
    """A narrow opaque band (0.45-0.49) that point samples step over: against the converged
    image (point samples at step / 32), pre-integration at step s is closer than point
    sampling at s (measured RMS 0.020 vs 0.046) and at s / 2 about as close as point
    sampling at s / 4 (0.0069 vs 0.0062): it saves about half the steps
    (tools/preintegration_steps.py)."""
    step = 0.5 * min(ml.spacing)
    tf = bcl.TransferFunction(BAND.table, BAND.value_range, reference_step=step)
    kw = dict(mode="dvr", tf=tf, camera=CAMERA, size=(W, H), early_termination=False,
              device=device)
    fine = bcl.render(ml, "analytic", step=step / 32, **kw)

    def rms(k, pre):
        img = bcl.render(ml, "analytic", step=step / k, preintegrated=pre, **kw)
        return np.sqrt(((img - fine) ** 2).mean())

    assert rms(1, True) < 0.6 * rms(1, False)
    assert rms(2, True) < 1.3 * rms(4, False)


def test_renderer_modes_build_once_and_take_their_settings(ml, device, monkeypatch):
    import bcl.rendering.renderer as module

    r = bcl.Renderer(ml, "box-linear", mode="dvr", device=device)
    calls = []
    monkeypatch.setattr(module, "get_kernel", lambda *a, **k: calls.append(a))
    monkeypatch.setattr(module, "upload", lambda *a, **k: calls.append(a))
    for tf in (TF, TF, bcl.TransferFunction(TF.table, (0.2, 0.9))):
        r.frame(CAMERA, (16, 12), tf=tf)
    assert calls == []
    assert "dvr" in repr(r)

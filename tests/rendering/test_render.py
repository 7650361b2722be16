"""The ray caster against an independent numpy ray caster, and its conventions."""

import numpy as np
import pytest
from skimage.metrics import structural_similarity

import bcl
from bcl.filters.registry import filters_for
from support.coverage import filter_storage_cases, tiered
from support.render_reference import first_hit, pixel_directions

W, H = 72, 48          # non-square on purpose
ML_CAMERA = bcl.Camera.orbit((0, 0, 0), azimuth=35, elevation=25, distance=6.0, fov=30)


@pytest.fixture(scope="module")
def ml():
    return bcl.datasets.marschner_lobb(64)


@pytest.fixture(scope="module")
def analytic(ml, device):
    return bcl.render(ml, "analytic", camera=ML_CAMERA, size=(W, H), return_depth=True,
                      device=device)


def reference_depth(volume, camera, iso, fine_step, func):
    dirs = pixel_directions(camera.eye, camera.target, camera.up, camera.fov, W, H)
    return first_hit(func, camera.eye, dirs, volume.bounds, iso, fine_step)


def test_analytic_depth_matches_numpy_ray_caster(ml, analytic):
    _, depth = analytic
    step = 0.5 * min(ml.spacing)
    ref = reference_depth(ml, ML_CAMERA, 0.5, step / 10, bcl.signals.marschner_lobb)
    both = np.isfinite(depth) & np.isfinite(ref)
    assert (np.isfinite(depth) == np.isfinite(ref)).mean() > 0.995
    assert both.sum() > 0.2 * W * H
    close = np.abs(depth[both] - ref[both]) < 0.05 * step
    assert close.mean() > 0.98, f"only {close.mean():.3f} of pixels within 0.05 step"


@pytest.mark.parametrize("name, storage", filter_storage_cases(filters_for("bcc")))
def test_filters_agree_with_the_analytic_image(name, storage, ml, analytic, device):
    """Hit masks agree on at least 99% of pixels (measured 99.6-99.9% on PoCL) and the SSIM of
    the shaded luminance against the analytic rendering is above 0.85. At 64^3 x 2 the filters
    blur and alias ML's rings (the paper's Figure 3), so it is not 1: measured 0.93 (B-spline)
    to 0.96 (box spline) at this size and view. 0.85 still fails a mirrored image (0.70), a
    view 45 degrees off (0.67) and an upside-down one (0.39)."""
    img, depth = bcl.render(ml, name, camera=ML_CAMERA, size=(W, H), return_depth=True,
                            device=device, storage=storage)
    ref_img, ref_depth = analytic
    assert (np.isfinite(depth) == np.isfinite(ref_depth)).mean() > 0.99
    lum = img[..., :3].mean(axis=2)
    ref_lum = ref_img[..., :3].mean(axis=2)
    assert structural_similarity(lum, ref_lum, data_range=1.0) > 0.85


def ball(center, radius):
    c = np.asarray(center, float)
    return lambda x, y, z: radius - np.sqrt((x - c[0])**2 + (y - c[1])**2 + (z - c[2])**2)


BALL_C, BALL_R = (0.5, 0.3, -0.2), 0.3
FRONT = bcl.Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), fov=30)


@pytest.fixture(scope="module")
def ball_volume():
    return bcl.BCCVolume.from_function(ball(BALL_C, BALL_R), (33, 33, 33), ((-1, 1),) * 3)


@pytest.mark.parametrize("name", ["box-linear", "numpy-reference"])
def test_axes_up_and_image_orientation(name, ball_volume, device):
    """An off-centre ball seen from +z with y up: it must appear right of centre (+x) and
    above it (+y, row 0 at the top), round on a non-square image, where the convention says."""
    if name == "box-linear":
        img, depth = bcl.render(ball_volume, "box-linear", iso=0.0, camera=FRONT, size=(W, H),
                                return_depth=True, device=device)
        mask = np.isfinite(depth)
    else:   # the reference caster must agree, so both share one convention
        depth = reference_depth(ball_volume, FRONT, 0.0, 0.01, ball(BALL_C, BALL_R))
        mask = np.isfinite(depth)
    rows, cols = np.nonzero(mask)
    t = np.tan(np.radians(FRONT.fov) / 2)
    dist = 5 - BALL_C[2]
    x, y = BALL_C[0] / dist, BALL_C[1] / dist
    want_col = (x / (t * W / H) + 1) * W / 2 - 0.5
    want_row = (1 - y / t) * H / 2 - 0.5
    assert abs(cols.mean() - want_col) < 1.0 and abs(rows.mean() - want_row) < 1.0
    assert cols.mean() > W / 2 and rows.mean() < H / 2
    width, height = np.ptp(cols) + 1, np.ptp(rows) + 1
    assert abs(width - height) <= 2          # round, not stretched by the aspect ratio
    # the centre pixel's depth: eye to the near side of the ball
    r, c = int(round(want_row)), int(round(want_col))
    assert depth[r, c] == pytest.approx(
        np.linalg.norm(np.subtract(FRONT.eye, BALL_C)) - BALL_R, abs=0.02
    )


@pytest.mark.parametrize("name, storage", tiered(
    [(n, s) for n in filters_for("bcc") for s in ("buffer", "image")],
    lambda c: c in set(filter_storage_cases(filters_for("bcc")))))
def test_no_nan_and_depth_inf_only_on_misses(name, ml, device, storage):
    img, depth = bcl.render(
        ml, name, size=(40, 30), return_depth=True, device=device, storage=storage
    )
    assert not np.isnan(img).any() and not np.isnan(depth).any()
    miss = np.isinf(depth)
    assert np.all(img[miss] == 0) and np.all(img[~miss][:, 3] == 1)
    assert np.all(depth[~miss] > 0)


def test_early_termination_changes_no_pixel(ml, device, storage):
    kw = dict(camera=ML_CAMERA, size=(W, H), return_depth=True, device=device, storage=storage)
    a = bcl.render(ml, "box-linear", **kw)
    b = bcl.render(ml, "box-linear", early_termination=False, **kw)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def test_refinement_moves_depth_by_less_than_a_step(ml, device):
    step = 0.5 * min(ml.spacing)
    kw = dict(camera=ML_CAMERA, size=(W, H), return_depth=True, device=device)
    _, on = bcl.render(ml, "box-linear", refine=True, **kw)
    _, off = bcl.render(ml, "box-linear", refine=False, **kw)
    assert np.array_equal(np.isfinite(on), np.isfinite(off))
    hit = np.isfinite(on)
    diff = off[hit] - on[hit]
    assert np.all(diff >= -1e-5) and np.all(diff < step * 1.001)
    assert diff.max() > 0.1 * step  # refinement did something


def test_box_closes_cut_objects(device):
    """A volume that is >= iso everywhere renders as the solid box: every ray that enters hits
    at its entry point, shaded with the face normal."""
    vol = bcl.BCCVolume(np.ones((5, 5, 5)), np.ones((5, 5, 5)), spacing=0.5, origin=(-1, -1, -1))
    img, depth = bcl.render(
        vol, "box-linear", iso=1.0, camera=FRONT, size=(W, H), return_depth=True, device=device
    )
    dirs = pixel_directions(FRONT.eye, FRONT.target, FRONT.up, FRONT.fov, W, H)
    face = (5 - 1) / -dirs[H // 2, W // 2, 2]  # the z = 1 face
    assert depth[H // 2, W // 2] == pytest.approx(face, abs=1e-4)
    assert np.isfinite(depth).sum() > 0.1 * W * H


def test_cc_volume_renders_with_cc_trilinear(device):
    cc = bcl.datasets.marschner_lobb_cc(40)
    img = bcl.render(cc, camera=ML_CAMERA, size=(32, 24), device=device)
    assert img.shape == (24, 32, 4) and img[..., 3].any()


def test_camera_inside_and_looking_away(ml, device):
    inside = bcl.Camera(eye=(0, 0, 0.5), target=(0, 0, 1), up=(0, 1, 0), fov=60)
    img, depth = bcl.render(
        ml, "box-linear", camera=inside, size=(20, 20), return_depth=True, device=device
    )
    assert not np.isnan(depth).any()
    away = bcl.Camera(eye=(0, 0, 5), target=(0, 0, 10), up=(0, 1, 0))
    img = bcl.render(ml, "box-linear", camera=away, size=(20, 20), device=device)
    assert not img.any()


def test_bad_render_input(ml, device):
    with pytest.raises(ValueError, match="step"):
        bcl.render(ml, step=0, size=(8, 8), device=device)
    with pytest.raises(ValueError, match="step"):
        bcl.render(ml, step=-0.1, size=(8, 8), device=device)
    with pytest.raises(ValueError, match="size"):
        bcl.render(ml, size=(0, 8), device=device)
    with pytest.raises(bcl.DeviceError, match="image"):
        bcl.render(ml, size=(200_000, 200_000), device=device)
    with pytest.raises(ValueError, match="analytic"):
        bcl.render(ml, "box-cubic", size=(8, 8), device=device)
    with pytest.raises(ValueError, match="analytic signal"):
        bcl.render(bcl.BCCVolume(ml.a, ml.b), "analytic", size=(8, 8), device=device)
    with pytest.raises(ValueError, match="parallel"):
        bcl.Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 0, 1))
    with pytest.warns(UserWarning, match="outside the data range"):
        img = bcl.render(ml, iso=7.0, size=(8, 8), device=device)
    assert not img.any()


def test_renderer_frames_equal_one_call_renders(ml, device, storage):
    """The stateful renderer (built and uploaded once) gives the same pixels as bcl.render,
    frame after frame, for any camera and size."""
    r = bcl.Renderer(ml, "box-linear", device=device, storage=storage)
    assert r.value_range == (float(min(ml.a.min(), ml.b.min())), float(max(ml.a.max(), ml.b.max())))
    for cam, size in ((ML_CAMERA, (W, H)), (bcl.Camera.framing(ml.bounds, 120, -10), (20, 30)),
                      (ML_CAMERA, (W, H))):
        want = bcl.render(ml, "box-linear", camera=cam, size=size, device=device, storage=storage,
                          return_depth=True)
        got = r.frame(cam, size, return_depth=True)
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])


def test_renderer_builds_and_uploads_once(ml, device, monkeypatch):
    import bcl.rendering.renderer as module

    r = bcl.Renderer(ml, "bspline-linear", device=device, storage="buffer")
    calls = []
    monkeypatch.setattr(module, "get_kernel", lambda *a, **k: calls.append(a))
    monkeypatch.setattr(module, "upload", lambda *a, **k: calls.append(a))
    for _ in range(3):
        r.frame(ML_CAMERA, (16, 12))
    assert calls == []


@pytest.mark.parametrize("bad", [-5, 2.7, float("nan"), 65, True])
def test_refine_steps_must_be_a_small_whole_number(ml, device, bad):
    with pytest.raises(ValueError, match="refine_steps"):
        bcl.render(ml, size=(8, 8), refine_steps=bad, device=device)

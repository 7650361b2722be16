"""Named views (`bcl render --view`), framing by projected bounds, and the zoom.

The phantom has a bright blob at the patient's left and a dimmer one at their front, written
once in LPS and once in RAS world coordinates: the same anatomy must show the same way in
both. Sides are checked against the anatomical convention (anterior view: facing the
patient, their left on the image's right), framing against corners projected here by the
pixel convention's formula (docs/rendering.md), not by the camera's own code."""
import numpy as np
import pytest

import bcl
from bcl.rendering.views import VIEWS, view_direction
from support.cli import one_line, run_bcl

N = 24
LEFT_VALUE, FRONT_VALUE, BODY_VALUE = 1.0, 0.6, 0.25
# the patient's left and anterior as world vectors in each space (LPS: +x left, +y posterior)
SIDES = {"LPS": {"left": (1, 0, 0), "anterior": (0, -1, 0)},
         "RAS": {"left": (-1, 0, 0), "anterior": (0, 1, 0)}}
# where each marker shows on the image: (horizontal, vertical) side, +1 right / top, 0 centre
EXPECTED = {
    "anterior": {"left": (1, 0), "anterior": (0, 0)},
    "posterior": {"left": (-1, 0), "anterior": (0, 0)},
    "left": {"left": (0, 0), "anterior": (-1, 0)},
    "right": {"left": (0, 0), "anterior": (1, 0)},
    "superior": {"left": (-1, 0), "anterior": (0, 1)},   # from above, anterior up
    "inferior": {"left": (1, 0), "anterior": (0, 1)},    # from the feet, as an axial image
}


def phantom(space: str) -> bcl.BCCVolume:
    """A dim ball (the body) with a bright blob at the patient's left and a dimmer one at
    their front, on [-1, 1]^3, in `space`'s world coordinates."""
    h = 2.0 / (N - 1)

    def values(shift: float) -> np.ndarray:
        z, y, x = (np.mgrid[:N, :N, :N] + shift) * h - 1.0
        p = np.stack([x, y, z], axis=-1)
        out = np.where(np.linalg.norm(p, axis=-1) < 0.8, BODY_VALUE, 0.0)
        for name, value in (("left", LEFT_VALUE), ("anterior", FRONT_VALUE)):
            centre = 0.55 * np.array(SIDES[space][name], dtype=float)
            out = np.where(np.linalg.norm(p - centre, axis=-1) < 0.2, value, out)
        return out.astype(np.float32)

    vol = bcl.BCCVolume(values(0.0), values(0.5), spacing=(h, h, h), origin=(-1, -1, -1))
    vol.space = space
    return vol


def marker_side(img: np.ndarray, lo: float, hi: float) -> tuple[int, int]:
    """(horizontal, vertical) side of the pixels whose grey lies in (lo, hi): +1 right / top,
    -1 left / bottom, 0 within a tenth of the frame of its centre."""
    grey = img[..., 0]
    rows, cols = np.nonzero((grey > lo) & (grey < hi))
    assert len(rows) > 3, "the marker does not show"
    h, w = grey.shape
    dx, dy = cols.mean() + 0.5 - w / 2, h / 2 - (rows.mean() + 0.5)
    return tuple(0 if abs(d) < 0.1 * n else int(np.sign(d)) for d, n in ((dx, w), (dy, h)))


@pytest.mark.parametrize("space", ["LPS", "RAS"])
@pytest.mark.parametrize("view", VIEWS)
def test_named_views_show_the_patients_sides(space, view):
    vol = phantom(space)
    towards, up = view_direction(view, space)
    camera = bcl.Camera.fit(vol.bounds, towards, up)
    img = bcl.render(vol, mode="mip", camera=camera, size=(40, 40), window=(0.5, 1.0))
    # the window maps 0 .. 1 to grey 0 .. 1: each marker's grey is its value
    assert marker_side(img, 0.9, 1.01) == EXPECTED[view]["left"], (view, space, "left")
    if view not in ("anterior", "posterior"):   # else the front blob hides behind or before
        assert marker_side(img, 0.5, 0.7) == EXPECTED[view]["anterior"], (view, space)


def project(camera: bcl.Camera, points: np.ndarray, aspect: float) -> np.ndarray:
    """(x, y) of points in the frame's units (-1 .. 1 edge to edge), from the convention:
    f = normalize(target - eye), r = normalize(f x up), u = r x f, a point at direction
    f + x r + y u scaled by tan(fov/2) (and W/H for x)."""
    eye, target, up = (np.asarray(v, dtype=float) for v in (camera.eye, camera.target,
                                                            camera.up))
    f = (target - eye) / np.linalg.norm(target - eye)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    v = points - eye
    t = np.tan(np.radians(camera.fov) / 2)
    depth = v @ f
    return np.stack([(v @ r) / depth / (t * aspect), (v @ u) / depth / t], axis=-1)


def corners(bounds) -> np.ndarray:
    return np.array([[x, y, z] for x in bounds[0] for y in bounds[1] for z in bounds[2]],
                    dtype=float)


@pytest.mark.parametrize("seed", range(6))
def test_framing_puts_the_projected_bounds_at_85_percent(seed):
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-50, 50, 3)
    bounds = np.stack([lo, lo + rng.uniform(1, 300, 3)], axis=1)
    aspect = float(rng.choice([1.0, 16 / 9, 0.5]))
    az, el, fov = rng.uniform(-180, 180), rng.uniform(-80, 80), rng.uniform(10, 60)
    camera = bcl.Camera.framing(bounds, az, el, fov=fov, aspect=aspect)
    xy = project(camera, corners(bounds), aspect)
    assert np.abs(xy).max() == pytest.approx(0.85, abs=1e-9)


def test_zoom_and_fov_magnify_without_moving_the_eye():
    bounds = ((0, 290), (0, 290), (0, 240))
    camera = bcl.Camera.framing(bounds, 30, 20)
    base = np.abs(project(camera, corners(bounds), 1.0)).max()
    zoomed = camera.lens(zoom=2.0)
    narrow = camera.lens(fov=15.0)
    assert zoomed.eye == camera.eye and narrow.eye == camera.eye
    assert np.abs(project(zoomed, corners(bounds), 1.0)).max() == pytest.approx(2 * base)
    want = np.tan(np.radians(15)) / np.tan(np.radians(7.5))
    assert np.abs(project(narrow, corners(bounds), 1.0)).max() == pytest.approx(want * base)


def test_cli_anterior_view_matches_for_lps_and_ras_files(tmp_path):
    from bcl.files.images import read_image

    sides = []
    for space in ("LPS", "RAS"):
        path = tmp_path / f"{space}.bcc.zarr"
        bcl.save(phantom(space), path)
        out = tmp_path / f"{space}.png"
        done = run_bcl("render", str(path), "--view", "anterior", "--mode", "mip",
                       "--window", "0.5,1", "--size", "40x40", "--out", str(out))
        assert done.returncode == 0, done.stderr
        sides.append(marker_side(read_image(out), 0.9, 1.01))
    assert sides == [EXPECTED["anterior"]["left"]] * 2


def test_cli_bad_view_options_are_one_clear_line(tmp_path):
    vol = phantom("LPS")
    vol.space = None
    bcl.save(vol, tmp_path / "plain.bcc.zarr")
    done = run_bcl("render", str(tmp_path / "plain.bcc.zarr"), "--view", "left",
                   "--out", str(tmp_path / "x.png"))
    assert done.returncode == 2
    one_line(done.stderr, "records no orientation")
    assert not (tmp_path / "x.png").exists()
    done = run_bcl("render", "--view", "left", "--azimuth", "10", "--out",
                   str(tmp_path / "x.png"))
    assert done.returncode == 2
    one_line(done.stderr, "drop --azimuth")
    for zoom in ("0", "1e-300", "1e300"):   # 1e-300 made the field of view 180 degrees
        done = run_bcl("render", "--zoom", zoom, "--out", str(tmp_path / "x.png"))
        assert done.returncode == 2
        one_line(done.stderr, "zoom must be a factor in [0.001, 10000]")
    for option, value in (("--size", "0x16"), ("--size", "-5x16"), ("--azimuth", "inf"),
                          ("--elevation", "nan")):   # messages that named other things
        done = run_bcl("render", option, value, "--out", str(tmp_path / "x.png"))
        assert done.returncode == 2
        one_line(done.stderr, f"argument {option}")
        assert "at least 1 pixel" in done.stderr or "must be finite" in done.stderr
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("space", ["LPS", "RAS"])
def test_python_named_camera_is_the_clis_view(space, tmp_path):
    # bcl.Camera.named(vol, VIEW, zoom): the frame `bcl render --view VIEW --zoom Z` makes
    from bcl.files.images import read_image

    vol = phantom(space)
    camera = bcl.Camera.named(vol, "anterior", zoom=1.5)
    eye, target = np.asarray(camera.eye), np.asarray(camera.target)
    towards = (eye - target) / np.linalg.norm(eye - target)
    assert np.allclose(towards, SIDES[space]["anterior"], atol=1e-12)
    assert np.abs(project(camera, corners(vol.bounds), 1.0)).max() == pytest.approx(
        1.5 * 0.85, abs=1e-9)
    path, out = tmp_path / "v.bcc.zarr", tmp_path / "v.png"
    bcl.save(vol, path)
    done = run_bcl("render", str(path), "--view", "anterior", "--zoom", "1.5", "--mode",
                   "mip", "--window", "0.5,1", "--size", "40x40", "--out", str(out))
    assert done.returncode == 0, done.stderr
    img = bcl.render(vol, mode="mip", camera=camera, size=(40, 40), window=(0.5, 1.0))
    assert np.abs(read_image(out)[..., :3] - img[..., :3]).max() < 1 / 255 + 1e-6

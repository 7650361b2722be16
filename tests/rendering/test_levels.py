"""`bcl render FILE` on a file with a pyramid picks the level per frame (--level auto, the
default): the coarsest whose voxel covers at most a pixel where the volume comes nearest
the eye (docs/rendering.md, "Levels"), printed; --level K wins; a file without a pyramid
renders level 0. Marschner-Lobb 16^3 x 2 in 3 levels, 24 x 24, box-linear iso on buffers:
the program test_bricks.py and test_modes.py build, no new one."""
import numpy as np
import pytest

import bcl
from bcl.files.images import read_image
from bcl.rendering.camera import orbit_direction

SIZE = (24, 24)
LEVELS = 3
RENDER = ("--size", "24x24", "--filter", "box-linear", "--mode", "iso", "--iso", "0.5",
          "--storage", "buffer")


@pytest.fixture(scope="module")
def ml():
    return bcl.datasets.marschner_lobb(16)


@pytest.fixture(scope="module")
def path(ml, tmp_path_factory):
    p = tmp_path_factory.mktemp("levels") / "ml.bcc.zarr"
    bcl.save(ml, p, levels=LEVELS)
    return p


def expected_level(camera: bcl.Camera, bounds, spacing: float) -> int:
    """The rule, by brute force: the box's nearest point to the eye from a fine grid over
    its faces, a pixel's world size there from the projection of a step along the camera's
    up, and the largest k whose voxel 2^k * spacing is at most that (0 if none)."""
    eye = np.asarray(camera.eye, dtype=np.float64)
    lo, hi = np.array(bounds, dtype=np.float64).T
    t = np.linspace(0, 1, 201)
    faces = []
    for axis in range(3):
        u, v = np.meshgrid(t, t)
        for side in (lo[axis], hi[axis]):
            pts = np.empty(u.shape + (3,))
            others = [a for a in range(3) if a != axis]
            pts[..., axis] = side
            pts[..., others[0]] = lo[others[0]] + u * (hi[others[0]] - lo[others[0]])
            pts[..., others[1]] = lo[others[1]] + v * (hi[others[1]] - lo[others[1]])
            faces.append(pts.reshape(-1, 3))
    pts = np.concatenate(faces)
    nearest = pts[np.argmin(np.linalg.norm(pts - eye, axis=1))]
    forward = np.asarray(camera.target, dtype=np.float64) - eye
    forward /= np.linalg.norm(forward)
    up = np.asarray(camera.up, dtype=np.float64)
    up = up - (up @ forward) * forward
    up /= np.linalg.norm(up)
    depth = np.linalg.norm(nearest - eye)   # the distance, as seen straight on
    per_pixel = 2 * depth * np.tan(np.radians(camera.fov) / 2) / SIZE[1]
    k = int(np.floor(np.log2(per_pixel / spacing) + 1e-12)) if per_pixel >= spacing else 0
    return min(k, LEVELS - 1)


def render(path, tmp_path, capsys, *extra) -> tuple[np.ndarray, str]:
    import bcl.cli

    out = tmp_path / "f.png"
    assert bcl.cli.main(["render", str(path), *RENDER, "--out", str(out), *extra]) == 0
    return read_image(out), capsys.readouterr().out


def same_png(frame: np.ndarray, png: np.ndarray, tmp_path) -> None:
    """`frame` written as bcl render writes it is `png`, pixel for pixel."""
    bcl.write_image(frame, tmp_path / "want.png")
    np.testing.assert_array_equal(png, read_image(tmp_path / "want.png"))


def test_a_far_camera_draws_a_coarser_level_than_a_near_one(ml, path, tmp_path, capsys):
    """The fitted camera, one at 14 and one at 40 from the centre: each frame is the level
    the rule picks (computed here apart from bcl), printed, and equals that level's frame."""
    chosen = []
    for distance in (None, 14.0, 40.0):
        extra = () if distance is None else ("--distance", str(distance))
        png, printed = render(path, tmp_path, capsys, *extra)
        camera = bcl.Camera.fit(ml.bounds, orbit_direction(30.0, 20.0), (0, 0, 1), 30.0,
                                distance=distance)
        k = expected_level(camera, ml.bounds, min(ml.spacing))
        assert f"level {k} (of 0 to {LEVELS - 1}; auto:" in printed
        coarse = bcl.load(path, level=k)
        want = bcl.Renderer(coarse, "box-linear", mode="iso", storage="buffer").frame(
            camera, SIZE, iso=0.5)
        assert want[..., 3].any()
        same_png(want, png, tmp_path)
        chosen.append(k)
    assert chosen[0] < chosen[1] < chosen[2], chosen


def test_level_k_wins_and_a_file_without_a_pyramid_is_level_0(ml, path, tmp_path, capsys):
    """--level 0 on the far camera draws level 0 and prints no choice; so does a file of
    one level, with the default --level."""
    far = ("--distance", "40")
    png, printed = render(path, tmp_path, capsys, *far, "--level", "0")
    assert "auto" not in printed
    flat = tmp_path / "flat.bcc.zarr"
    bcl.save(ml, flat)
    flat_png, printed = render(flat, tmp_path, capsys, *far)
    assert "auto" not in printed
    camera = bcl.Camera.fit(ml.bounds, orbit_direction(30.0, 20.0), (0, 0, 1), 30.0,
                            distance=40.0)
    want = bcl.Renderer(ml, "box-linear", mode="iso", storage="buffer").frame(
        camera, SIZE, iso=0.5)
    assert want[..., 3].any()
    same_png(want, png, tmp_path)
    same_png(want, flat_png, tmp_path)


def test_a_level_that_is_not_one_is_a_one_line_error(path, tmp_path, capsys):
    """A word other than auto (argparse's exit 2) and a level the file lacks."""
    import bcl.cli
    from support.cli import one_line

    argv = ["render", str(path), *RENDER, "--out", str(tmp_path / "f.png"), "--level"]
    with pytest.raises(SystemExit) as exit:
        bcl.cli.main([*argv, "coarse"])
    assert exit.value.code == 2
    one_line(capsys.readouterr().err, "'coarse' is not a level (a whole number")
    assert bcl.cli.main([*argv, "7"]) == 2
    one_line(capsys.readouterr().err, "level 7 is not one of them")
    assert not (tmp_path / "f.png").exists()

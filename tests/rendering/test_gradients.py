"""The ray caster's `gradient` setting: 'analytic' shades with the filter's exact gradient
(BCL_EXACT_GRADIENT), 'central' with today's central differences.

Checked against independent float64 references: at iso hits (from the depth buffer) the
Blinn-Phong colour recomputed in numpy from the finite-difference gradient of each filter's
float64 reference (support/references.py), on a smooth field over an anisotropic lattice
(so the world-unit scaling counts); shaded dvr of a linear field, whose gradient is the
same constant everywhere for every filter that reproduces linear functions, against the
numpy compositor (support/render_reference.py) lit with that constant. 'central' is the
program built before the setting existed: no define of its own, the very kernel built with
the renderer's defines alone. Bad input goes through check_settings, and the viewer's `set`
message and camera files take the setting through the same declaration.

Program builds: iso with the exact gradient for bspline-linear and box-quintic on buffers and
fcc-trilinear on images (an FCC field: the cosets' gradients), iso exact and dvr shaded with
the exact gradient for box-linear. (Not the cubic B-splines:
their exact-gradient iso programs took 146 s of CPU each to compile with the suite's
-cl-opt-disable.)"""
import numpy as np
import pytest

import bcl
from bcl.kernels.programs import get_kernel
from bcl.kernels.structs import c_struct
from bcl.rendering.modes import EXACT_GRADIENT, MODES, check_settings
from bcl.rendering.renderer import SKELETON
from bcl.rendering.view import VIEW_DTYPE
from support.cli import render_refused
from support.coverage import FULL
from support.references import reference, world_to_index
from support.render_reference import composite, pixel_directions, surface_hits

W, H = 32, 24
SHADING = bcl.Shading()
CAMERA = bcl.Camera.orbit((0.0, 0.0, 0.0), azimuth=35, elevation=25, distance=2.5, fov=40)
STEP = 1e-4          # finite differences of the float64 reference, in cells of each axis
COLOUR_ATOL = 2e-3   # float32 gradients shade within ~1e-4 of the float64 reference's colour


def smooth(x, y, z):
    """A bumpy ellipsoid: 1 at the centre, below 0.5 on the box's faces (no caps)."""
    return (1.0 - (x / 0.9) ** 2 - (y / 0.8) ** 2 - (z / 0.7) ** 2
            + 0.08 * np.sin(4 * x) * np.cos(3 * y + z))


@pytest.fixture(scope="module")
def field():
    """12 x 13 x 11 samples per sub-lattice over [-1, 1]^3: anisotropic spacing."""
    return bcl.BCCVolume.from_function(smooth, (11, 13, 12), ((-1, 1),) * 3)


def reference_gradient(name, vol, p) -> np.ndarray:
    """(N, 3) world-unit gradient of filter `name`'s float64 reference at world points p:
    central differences STEP cells wide along each axis."""
    h = STEP * np.asarray(vol.spacing)
    cols = []
    for axis in range(3):
        e = np.zeros(3)
        e[axis] = h[axis]
        up, down = (reference(name, vol, world_to_index(p + s * e, vol.origin, vol.spacing))
                    for s in (1, -1))
        cols.append((up - down) / (2 * h[axis]))
    return np.stack(cols, axis=1)


def blinn_phong(rgb, g, d, s: bcl.Shading) -> np.ndarray:
    """(N, 3) as docs/rendering.md states it: a two-sided head light, diffuse |n . d|."""
    facing = np.abs(np.sum(g * d, axis=1)) / np.linalg.norm(g, axis=1)
    diffuse = np.minimum(facing, 1.0)
    lit = (rgb * (s.ambient + s.diffuse * diffuse[:, None])
           + s.specular * diffuse[:, None] ** s.shininess)
    return np.clip(lit, 0.0, 1.0)


@pytest.fixture(scope="module")
def fcc_field():
    """The same field on 9 x 10 x 8 samples per coset of an FCC lattice."""
    return bcl.FCCVolume.from_function(smooth, (8, 10, 9), ((-1, 1),) * 3)


# box-quintic in the second tier: its gradient program takes ~40 s to build at -O2; the FCC
# trilinear one too (on images: its buffer build inlines 8 reads per fetch, 24 fetches)
@pytest.mark.parametrize("name, storage", [
    ("bspline-linear", "buffer"), pytest.param("box-quintic", "buffer", marks=FULL),
    pytest.param("fcc-trilinear", "image", marks=FULL)])
def test_iso_shades_with_the_filters_exact_gradient(name, storage, field, fcc_field, device):
    if storage == "image" and not device.limits.image_support:
        pytest.skip(f"{device.name} has no images")
    field = fcc_field if bcl.FILTERS[name].lattice == "fcc" else field
    img, depth = bcl.render(field, name, iso=0.5, camera=CAMERA, size=(W, H), device=device,
                            gradient="analytic", return_depth=True, storage=storage)
    hit, d, p = surface_hits(CAMERA, depth, field.bounds)
    assert hit.mean() > 0.15
    want = blinn_phong(np.array(SHADING.color), reference_gradient(name, field, p), d,
                       SHADING)
    np.testing.assert_allclose(img[hit][:, :3], want, rtol=0, atol=COLOUR_ATOL)


# A linear field with the same share of its range along each axis (0.3 of a half-width
# each), and a table opaque in the top quarter of the range only: a corner of the box away
# from its lower faces, where the b sub-lattice has no layer beyond the box and the filter
# does not reproduce the field.
LINEAR = np.array([0.3, 0.375, 0.5])   # the field's gradient (world units)
TF_TABLE = np.array([[0.2, 0.3, 0.5, 0.0]] * 4 + [[0.6, 0.5, 0.2, 0.9]])


def test_shaded_dvr_of_a_linear_field_is_lit_by_its_gradient(device):
    """Every sample's normal is LINEAR, so each ray is lit by one factor: its shaded RGB is
    base * (the unshaded premultiplied RGB) + specular * alpha (no channel clips: the
    table's colours stay below (1 - specular) / base). (Central differences miss it by up
    to 0.013 here: half a spacing beyond the box's upper faces the filter is not linear.)"""
    def f(x, y, z):
        return LINEAR[0] * x + LINEAR[1] * y + LINEAR[2] * z

    vol = bcl.BCCVolume.from_function(f, (6, 7, 8), ((-1, 1), (-0.8, 0.8), (-0.6, 0.6)))
    lo, hi = vol.value_range
    tf = bcl.TransferFunction(TF_TABLE, (lo, hi))
    assert np.allclose(np.ptp(np.asarray(vol.bounds), axis=1) / 2 * LINEAR, 0.3)
    step = 0.05
    img = bcl.render(vol, "box-linear", camera=CAMERA, size=(W, H), device=device,
                     mode="dvr", tf=tf, shading=SHADING, gradient="analytic", step=step,
                     storage="buffer", early_termination=False)
    dirs = pixel_directions(CAMERA.eye, CAMERA.target, CAMERA.up, CAMERA.fov, W, H)
    plain = composite(f, CAMERA.eye, dirs, vol.bounds, step, TF_TABLE, (lo, hi),
                      0.5 * min(vol.spacing))
    d = dirs.reshape(-1, 3)
    diffuse = np.abs(d @ LINEAR) / np.linalg.norm(LINEAR)
    base = SHADING.ambient + SHADING.diffuse * diffuse
    extra = SHADING.specular * diffuse ** SHADING.shininess
    alpha = plain[..., 3].reshape(-1)
    want = base[:, None] * plain[..., :3].reshape(-1, 3) + extra[:, None] * alpha[:, None]
    assert alpha.max() > 0.3 and (alpha > 0.01).mean() > 0.05
    np.testing.assert_allclose(img[..., 3].reshape(-1), alpha, rtol=0, atol=2e-3)
    np.testing.assert_allclose(img[..., :3].reshape(-1, 3), want, rtol=0, atol=3e-3)


def test_central_is_the_program_built_without_a_gradient_define(field, device):
    """'central' adds no define: its kernel is the very one built with the renderer's
    defines alone (the program, and so the pixels, of before the setting existed);
    'analytic' builds another, which shades differently; the default is 'central'."""
    r = bcl.Renderer(field, "box-linear", device=device, storage="buffer")
    assert MODES["iso"].gradient_defines("central", False, r.filter) == ()
    assert MODES["iso"].gradient_defines("analytic", False, r.filter) == EXACT_GRADIENT
    central = r.frame(CAMERA, (W, H), iso=0.5, gradient="central")
    today = get_kernel(device, r.filter, r.storage, "bcl_render", skeleton=SKELETON,
                       defines=r._defines, generated=(c_struct(device, "bcl_view", VIEW_DTYPE),),
                       pieces=r.mode.pieces)
    assert r._kernel(False, False, "central").program == today.program
    assert np.array_equal(r.frame(CAMERA, (W, H), iso=0.5), central)
    exact = r.frame(CAMERA, (W, H), iso=0.5, gradient="analytic")
    assert np.abs(exact - central).max() > 0.01


@pytest.mark.parametrize("given, words", [
    ({"gradient": "sobel"}, "gradient must be one of 'analytic', 'central', got 'sobel'"),
    ({"gradient": 1}, "gradient must be one of 'analytic', 'central', not int"),
])
def test_bad_gradients_are_refused_by_the_declaration(given, words):
    with pytest.raises(ValueError, match=words):
        check_settings("iso", given)
    with pytest.raises(ValueError, match="gradient is a setting of modes 'iso' and 'dvr', "
                                         "not of mode 'mip'"):
        check_settings("mip", {"gradient": "central"})


@pytest.mark.parametrize("args, words", [
    (["--gradient", "sobel"], "gradient must be one of 'analytic', 'central', got 'sobel'"),
    (["--mode", "mip", "--gradient", "central"], "--gradient does not apply to --mode mip"),
])
def test_cli_bad_gradient_is_one_line(args, words, tmp_path, capsys):
    render_refused(args, words, tmp_path, capsys)


def test_the_viewer_and_its_snapshots_take_the_gradient_through_the_declaration():
    """A `set` message and a camera file (bcl render --camera) carry `gradient`, checked by
    the same declaration; mip has none."""
    pytest.importorskip("bcl.viewer.messages")
    from bcl.viewer.messages import BadMessage, parse
    from bcl.viewer.snapshot import _checked

    assert parse('{"type": "set", "gradient": "central"}').fields == {"gradient": "central"}
    assert parse('{"type": "set", "gradient": null}').fields == {"gradient": None}
    with pytest.raises(BadMessage, match="gradient must be one of 'analytic', 'central'"):
        parse('{"type": "set", "gradient": "sobel"}')
    camera = {"eye": [5, 0, 0], "target": [0, 0, 0]}
    replay = _checked({"camera": camera, "mode": "iso", "iso": 0.5, "gradient": "central"})
    assert replay["settings"] == {"iso": 0.5, "gradient": "central"}
    with pytest.raises(BadMessage, match="mode mip does not take gradient"):
        _checked({"camera": camera, "mode": "mip", "gradient": "central"})
    with pytest.raises(BadMessage, match="gradient must be one of"):
        _checked({"camera": camera, "mode": "iso", "gradient": 2})

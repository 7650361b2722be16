"""Curvature shading (iso, shading='curvature'): the principal curvatures k1 >= k2 at each hit
from the filter's exact gradient and Hessian, coloured by a 2D colormap over (k1, k2).

Quadrics make the check exact: the BCC cubic B-spline reproduces a quadratic up to a
constant (a symmetric kernel adds its second moments), so away from the faces (its reach,
2 cells) its gradient and Hessian are the field's own, and the level set of
1 - sum (x_i / a_i)^2 through any point is an ellipsoid of semi-axes proportional to a:
a sphere of radius |p| through p (k1 = k2 = 1 / |p|), and for unequal a_i, k1 != k2.
The curvatures are computed here by numpy's eigendecomposition of the full 3 x 3
-P H P / |g| (dropping the normal's eigenvector), not by the kernel's trace-and-norm
formula; the colour by the colormap as docs/rendering.md states it, written anew.

Program builds: the sample program is test_derivatives.py's counting build of
bspline-cubic's Hessian on images (none new); the render program is one new build,
bspline-cubic's curvature iso on buffers (its unshaded default variant is test_bricks.py's);
the refusals build nothing new (box-linear's iso on buffers is test_gradients.py's, the
CLI's box-linear iso that of the CLI tests)."""
import numpy as np
import pytest

import bcl
from bcl.filters.registry import get_filter
from bcl.filters.sampling import check_points, run_filter
from bcl.rendering.modes import check_settings
from support.cli import render_refused
from support.coverage import FULL
from support.references import reference, world_to_index
from support.render_reference import surface_hits
from support.tolerances import derivative_atol

FILTER = "bspline-cubic"
SHAPE = (16, 16, 16)            # samples per sub-lattice over [-1, 1]^3
BOX = ((-1.0, 1.0),) * 3
SPHERE, ELLIPSOID = (0.6, 0.6, 0.6), (0.7, 0.6, 0.5)   # semi-axes, within 1 - reach
W = H = 32
CAMERA = bcl.Camera.orbit((0.0, 0.0, 0.0), azimuth=35, elevation=25, distance=2.4, fov=40)
SCALE = 0.3        # curvature_scale: the ellipsoid's curvedness (1.4 to 4) times it spans
LINES_SCALE = 0.5  # with lines: k1 (1 to 2.9) times it crosses the lines' ramp (1 to 1.5)
FD_STEP = 1e-3     # cells: finite differences of the float64 reference (rounding ~1e-10)
# the kernel's float32 derivatives give k within ~1e-6 relative of the float64 reference's,
# so colours within ~1e-6 (measured 7.5e-7 on 357 hits); 1e-4 leaves a margin of 100
COLOUR_ATOL = 1e-4
K_ATOL = 1e-6      # the reference's finite differences: ~FD_STEP^2 x the third derivative
#                    (0 for a quadric) and 1e-16 / FD_STEP^2 rounding (measured 1.3e-7)

# the colormap as docs/rendering.md states it: shape index -1, -1/2, 0, 1/2, 1 (cup, valley,
# saddle, ridge, cap), linear in between; flat is this grey
SHAPE_COLOURS = np.array([[0.20, 0.35, 1.00], [0.10, 0.80, 0.90], [0.30, 0.85, 0.30],
                          [1.00, 0.85, 0.20], [1.00, 0.25, 0.15]])
GREY = 0.8
LIGHT = bcl.Shading()


def quadric(axes):
    def f(x, y, z):
        return 1.0 - (x / axes[0]) ** 2 - (y / axes[1]) ** 2 - (z / axes[2]) ** 2
    return f


def quadric_derivatives(axes, p) -> tuple[np.ndarray, np.ndarray]:
    """The field's exact gradient (N, 3) and Hessian (N, 3, 3) at world points p."""
    inv2 = 1.0 / np.asarray(axes, float) ** 2
    return -2.0 * p * inv2, np.broadcast_to(np.diag(-2.0 * inv2), (len(p), 3, 3))


def curvatures(g, h) -> np.ndarray:
    """(N, 2) k1 >= k2: the eigenvalues of -P H P / |g| (P = I - n n^T, n = g / |g|) but the
    one whose eigenvector is n."""
    n = g / np.linalg.norm(g, axis=1, keepdims=True)
    p = np.eye(3) - n[:, :, None] * n[:, None, :]
    m = -p @ h @ p / np.linalg.norm(g, axis=1)[:, None, None]
    values, vectors = np.linalg.eigh(m)
    normal = np.argmax(np.abs(np.einsum("nij,ni->nj", vectors, n)), axis=1)
    keep = np.ones(values.shape, bool)
    keep[np.arange(len(g)), normal] = False
    return np.sort(values[keep].reshape(-1, 2), axis=1)[:, ::-1]


def hessian_of(name, vol, p) -> tuple[np.ndarray, np.ndarray]:
    """Gradient (N, 3) and Hessian (N, 3, 3) in world units of filter `name`'s float64
    reference at world points p: central differences over the 3 x 3 x 3 stencil."""
    h = FD_STEP * np.asarray(vol.spacing)
    offsets = np.stack(np.meshgrid(*[(-1, 0, 1)] * 3, indexing="ij"), -1).reshape(-1, 3)
    vals = np.stack([reference(name, vol, world_to_index(p + o * h, vol.origin, vol.spacing))
                     for o in offsets], axis=1).reshape(-1, 3, 3, 3)
    at = lambda i, j, k: vals[:, i + 1, j + 1, k + 1]   # noqa: E731
    unit = np.eye(3, dtype=int)
    g = np.stack([(at(*unit[a]) - at(*-unit[a])) / (2 * h[a]) for a in range(3)], axis=1)
    hess = np.empty((len(p), 3, 3))
    for a in range(3):
        for b in range(3):
            ea, eb = unit[a], unit[b]
            if a == b:
                hess[:, a, a] = (at(*ea) - 2 * at(0, 0, 0) + at(*-ea)) / h[a] ** 2
            else:
                hess[:, a, b] = (at(*(ea + eb)) - at(*(ea - eb)) - at(*(eb - ea))
                                 + at(*(-ea - eb))) / (4 * h[a] * h[b])
    return g, hess


def colour(k, g, d, scale, lines=False) -> np.ndarray:
    """(N, 3): the colormap at (k1, k2), lit by the head light's ambient and diffuse terms
    (those of bcl.Shading()); with `lines`, black from k1 or -k2 = 1 / scale to 1.5 / scale."""
    k1, k2 = k[:, 0], k[:, 1]
    s = np.arctan2(k1 + k2, k1 - k2) / (np.pi / 2)
    x = 2.0 * (s + 1.0)
    hue = np.stack([np.interp(x, np.arange(5), SHAPE_COLOURS[:, c]) for c in range(3)], 1)
    mix = np.minimum(np.sqrt((k1 ** 2 + k2 ** 2) / 2) * scale, 1.0)[:, None]
    facing = np.abs(np.sum(g * d, axis=1)) / np.linalg.norm(g, axis=1)
    light = LIGHT.ambient + LIGHT.diffuse * np.minimum(facing, 1.0)
    dark = np.clip((np.maximum(k1, -k2) * scale - 1.0) / 0.5, 0.0, 1.0) * lines
    rgb = (GREY + mix * (hue - GREY)) * (1.0 - dark)[:, None]
    return np.clip(rgb * light[:, None], 0.0, 1.0)


@pytest.fixture(scope="module")
def ellipsoid():
    return bcl.BCCVolume.from_function(quadric(ELLIPSOID), SHAPE, BOX)


@pytest.mark.parametrize("axes", [SPHERE, ELLIPSOID])
def test_the_kernels_hessian_gives_the_quadrics_curvatures(axes, device):
    """bcl.sample's Hessian (derivatives=2) at points away from the centre and the faces:
    the curvatures of the level sets, k1 = k2 = 1 / |p| on the sphere's. Tolerance: by
    Weyl's inequality an eigenvalue moves at most by the norm of the matrix's change,
    here that of H (<= 3 x its entries' atol) and of P (the normal's, <= |H| |dg| / |g|),
    over |g| (support/tolerances.py's derivative atols)."""
    vol = bcl.BCCVolume.from_function(quadric(axes), SHAPE, BOX)
    rng = np.random.default_rng(7)
    p = rng.uniform(-0.6, 0.6, size=(400, 3))
    p = p[np.linalg.norm(p, axis=1) > 0.25][:200].astype(np.float32)
    got, _ = run_filter(vol, check_points(p), get_filter(FILTER), device, "image",
                        count_fetches=True, derivatives=2)
    p = p.astype(np.float64)   # the points the kernel took
    g = got[:, 1:4].astype(np.float64)
    hxx, hyy, hzz, hxy, hxz, hyz = got[:, 4:].astype(np.float64).T
    h = np.stack([hxx, hxy, hxz, hxy, hyy, hyz, hxz, hyz, hzz], axis=1).reshape(-1, 3, 3)
    want_g, want_h = quadric_derivatives(axes, p)
    want = curvatures(want_g, want_h)
    if axes == SPHERE:
        r = np.linalg.norm(p, axis=1)
        np.testing.assert_allclose(want, np.stack([1 / r, 1 / r], 1), rtol=1e-9)
    else:
        assert np.ptp(want[:, 0] - want[:, 1]) > 0.5   # k1 != k2 here
    _, tol_g, tol_h = derivative_atol(device, "image", 2, min(vol.spacing))
    size = np.linalg.norm(want_g, axis=1)
    norm_h = np.abs(np.linalg.eigvalsh(want_h)).max(axis=1)
    tol = (3 * tol_h + 2 * norm_h * np.sqrt(3) * tol_g / size) / size
    err = np.abs(curvatures(g, h) - want).max(axis=1)
    assert np.all(err <= tol), (err.max(), tol.min())


@FULL   # the second tier: its program (a Hessian at each hit) takes ~35 s to build at -O2
def test_curvature_shading_colours_each_hit_by_its_curvatures(ellipsoid, device):
    """At every hit (from the depth buffer) the colour recomputed in numpy from the float64
    reference filter's derivatives there; the hits span several hues (the ellipsoid's shape
    index varies), and their reference curvatures are the ellipsoid's own."""
    r = bcl.Renderer(ellipsoid, FILTER, device=device, storage="buffer")
    img, depth = r.frame(CAMERA, (W, H), iso=0.0, shading="curvature", curvature_scale=SCALE,
                         return_depth=True)
    hit, d, p = surface_hits(CAMERA, depth, ellipsoid.bounds)   # no caps
    assert hit.mean() > 0.2
    g, h = hessian_of(FILTER, ellipsoid, p)
    k = curvatures(g, h)
    np.testing.assert_allclose(k, curvatures(*quadric_derivatives(ELLIPSOID, p)), atol=K_ATOL)
    want = colour(k, g, d, SCALE)
    assert np.ptp(want, axis=0).max() > 0.2
    np.testing.assert_allclose(img[hit][:, :3], want, rtol=0, atol=COLOUR_ATOL)
    np.testing.assert_array_equal(img[hit][:, 3], 1.0)
    # ridge and valley lines: the same program; at this scale part of the hits are in them
    lined = r.frame(CAMERA, (W, H), iso=0.0, shading="curvature", curvature_scale=LINES_SCALE,
                    curvature_lines=True)
    dark = k[:, 0] * LINES_SCALE > 1.25
    assert 0.05 < dark.mean() < 0.95
    np.testing.assert_allclose(lined[hit][:, :3], colour(k, g, d, LINES_SCALE, lines=True),
                               rtol=0, atol=COLOUR_ATOL)


@pytest.mark.parametrize("volume, name", [(bcl.BCCVolume, "box-linear"),
                                          (bcl.FCCVolume, "fcc-trilinear")])
def test_a_filter_without_second_derivatives_is_refused(volume, name, device):
    """Naming the filters of the volume's lattice that have a Hessian (FCC: fcc-tricubic)."""
    lattice = volume.lattice
    small = volume.from_function(quadric(ELLIPSOID), (4, 4, 4), BOX)
    r = bcl.Renderer(small, name, device=device, storage="buffer")
    able = [n for n, f in bcl.FILTERS.items() if f.derivatives >= 2 and f.lattice == lattice]
    assert able
    with pytest.raises(ValueError, match=f"shading 'curvature' needs a filter with second "
                                         f"derivatives; filter '{name}' has none: use one "
                                         f"of {', '.join(able)}$"):
        r.frame(CAMERA, (8, 8), iso=0.0, shading="curvature")


@pytest.mark.parametrize("mode, given, words", [
    ("iso", {"shading": "bumps"}, "shading must be a bcl.Shading or 'curvature', got 'bumps'"),
    ("iso", {"shading": 1}, "shading must be a bcl.Shading or 'curvature', not int"),
    ("iso", {"curvature_scale": 0.0}, "curvature_scale must be a positive length"),
    ("dvr", {"shading": "curvature"}, "shading must be a bcl.Shading, not str"),
    ("dvr", {"curvature_scale": 1.0}, "curvature_scale is a setting of mode 'iso'"),
    ("iso", {"curvature_lines": 1}, "curvature_lines must be True or False, not int"),
])
def test_bad_curvature_settings_are_refused_by_the_declaration(mode, given, words):
    with pytest.raises(ValueError, match=words):
        check_settings(mode, given)


def test_curvature_takes_the_exact_gradient():
    from bcl.rendering.modes import gradient_kind

    with pytest.raises(ValueError, match="shading 'curvature' takes the filter's exact "
                                         "gradient and Hessian"):
        gradient_kind("central", get_filter(FILTER), "curvature")
    assert gradient_kind(None, get_filter(FILTER), "curvature") == "curvature"


@pytest.mark.parametrize("args, words", [
    (["--filter", "box-linear", "--shade", "curvature"],
     "shading 'curvature' needs a filter with second derivatives; filter 'box-linear'"),
    (["--mode", "dvr", "--shade", "curvature"], "--shade curvature applies to --mode iso only"),
    (["--shade", "curvature", "--curvature-scale", "-1"], "curvature_scale must be a positive"),
    (["--mode", "dvr", "--curvature-scale", "1"], "--curvature-scale does not apply to --mode"),
    (["--mode", "mip", "--curvature-lines"], "--curvature-lines does not apply to --mode mip"),
])
def test_cli_bad_curvature_shading_is_one_line(args, words, tmp_path, capsys):
    render_refused(args, words, tmp_path, capsys)

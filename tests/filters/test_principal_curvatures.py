"""bcl.principal_curvatures: k1 >= k2 and their directions e1, e2 from bcl.sample's
derivatives=2 rows. Checked on fields whose curvatures have a closed form, their rows made
analytically: an ellipsoid's implicit function (at the vertices the directions are the other
two axes, k = a_i / a_j^2; elsewhere k1 k2 and (k1 + k2) / 2 are the Gaussian and mean
curvatures' closed forms, and e1, e2 the extremes of the normal curvature -e.He / |g| found
by brute force over the tangent circle), a sphere's distance field (k1 = k2 = 1 / R); then
against curvature shading's own kernel function (cl/rendering/curvature.h, its trace-and-norm
formula run as it is) on rows bcl.sample gives.

Program builds: one new, tiny (curvature.h's function alone, no filter); bcl.sample's is
bspline-cubic's Hessian on buffers, which tests/filters/test_derivatives.py builds."""
import re

import numpy as np
import pyopencl as cl
import pytest

import bcl
from bcl.kernels.programs import read_source

ELLIPSOID = np.array([0.7, 0.6, 0.5])   # semi-axes, all different: no direction is free
EPS32 = float(np.finfo(np.float32).eps)


def rows(g: np.ndarray, h: np.ndarray) -> np.ndarray:
    """(N, 10) rows in bcl.sample's layout from gradients (N, 3) and Hessians (N, 3, 3)."""
    hessian = [h[:, 0, 0], h[:, 1, 1], h[:, 2, 2], h[:, 0, 1], h[:, 0, 2], h[:, 1, 2]]
    return np.column_stack([np.zeros(len(g)), g, *hessian])


def quadric_rows(axes, p) -> np.ndarray:
    """Rows of 1 - sum (x_i / a_i)^2 (inside: above 0) at points p."""
    inv2 = 1.0 / np.asarray(axes, float) ** 2
    return rows(-2.0 * p * inv2, np.broadcast_to(np.diag(-2.0 * inv2), (len(p), 3, 3)))


def on_ellipsoid(axes, count, seed=0) -> np.ndarray:
    u = np.random.default_rng(seed).normal(size=(count, 3))
    return u / np.linalg.norm(u, axis=1, keepdims=True) * axes


def check_frame(e1, e2, normal):
    """e1, e2 unit, orthogonal, tangent, and e1 x e2 = the unit normal."""
    for e in (e1, e2):
        np.testing.assert_allclose(np.linalg.norm(e, axis=1), 1.0, atol=1e-12)
        np.testing.assert_allclose(np.sum(e * normal, axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(e1 * e2, axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.cross(e1, e2), normal, atol=1e-12)


def test_at_an_ellipsoids_vertices_the_directions_are_its_axes():
    """At the vertex a_i x_i the normal curvatures along axes j and l are a_i / a_j^2 and
    a_i / a_l^2, the larger one k1."""
    p = np.vstack([np.diag(ELLIPSOID), -np.diag(ELLIPSOID)])
    k1, k2, e1, e2 = bcl.principal_curvatures(quadric_rows(ELLIPSOID, p))
    for row, point in enumerate(p):
        i = int(np.argmax(np.abs(point)))
        others = [j for j in range(3) if j != i]
        k = {j: ELLIPSOID[i] / ELLIPSOID[j] ** 2 for j in others}
        big, small = sorted(others, key=k.get, reverse=True)
        np.testing.assert_allclose([k1[row], k2[row]], [k[big], k[small]], rtol=1e-12)
        np.testing.assert_allclose(np.abs(e1[row]), np.eye(3)[big], atol=1e-12)
        np.testing.assert_allclose(np.abs(e2[row]), np.eye(3)[small], atol=1e-12)
    check_frame(e1, e2, -p / np.linalg.norm(p, axis=1, keepdims=True))


def test_elsewhere_on_an_ellipsoid_gaussian_mean_and_the_extremes_of_normal_curvature():
    a, b, c = ELLIPSOID
    p = on_ellipsoid(ELLIPSOID, 200)
    d = quadric_rows(ELLIPSOID, p)
    k1, k2, e1, e2 = bcl.principal_curvatures(d)
    h = np.sqrt(np.sum(p ** 2 / ELLIPSOID ** 4, axis=1))
    gaussian = 1.0 / ((a * b * c) ** 2 * h ** 4)
    mean = (a * a + b * b + c * c - np.sum(p ** 2, axis=1)) / (2 * (a * b * c) ** 2 * h ** 3)
    np.testing.assert_allclose(k1 * k2, gaussian, rtol=1e-10)
    np.testing.assert_allclose((k1 + k2) / 2, mean, rtol=1e-10)
    assert np.all(k1 >= k2) and np.ptp(k1 - k2) > 0.5
    g, hess = d[:, 1:4], np.diag(-2.0 / ELLIPSOID ** 2)
    size = np.linalg.norm(g, axis=1)
    check_frame(e1, e2, g / size[:, None])
    # brute force: the normal curvature over 20000 tangent directions from another basis
    # (Gram-Schmidt of a fixed vector), whose extremes are k1 and k2 (Euler) and lie along
    # e1 and e2, within the grid's angle where k1 - k2 leaves the direction well defined
    n = g / size[:, None]
    u = np.array([0.3, -0.5, 0.8]) - np.outer(n @ np.array([0.3, -0.5, 0.8]), np.ones(3)) * n
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(n, u)
    theta = np.linspace(0.0, np.pi, 20000, endpoint=False)
    e = np.cos(theta)[None, :, None] * u[:, None] + np.sin(theta)[None, :, None] * w[:, None]
    normal_curvature = -np.einsum("nti,ij,ntj->nt", e, hess, e) / size[:, None]
    top, bottom = normal_curvature.argmax(axis=1), normal_curvature.argmin(axis=1)
    np.testing.assert_allclose(normal_curvature.max(axis=1), k1, rtol=1e-6)
    np.testing.assert_allclose(normal_curvature.min(axis=1), k2, rtol=1e-6)
    distinct = k1 - k2 > 0.1
    assert distinct.mean() > 0.8
    along = np.arange(len(p))
    step = np.pi / len(theta)
    for got, best in ((e1, top), (e2, bottom)):
        cosine = np.abs(np.sum(got * e[along, best], axis=1))
        assert np.all(cosine[distinct] >= np.cos(step)), cosine[distinct].min()


@pytest.mark.parametrize("radius", [0.5, 2.0])
def test_a_spheres_distance_field_has_k_one_over_r_and_an_orthonormal_tangent_pair(radius):
    """R - |x|, the field docs/rendering.md names: at any |x| = r its level set is a sphere
    of radius r; on the sphere of radius R, k1 = k2 = 1 / R."""
    p = on_ellipsoid(np.full(3, radius), 50, seed=1)
    r = np.linalg.norm(p, axis=1)
    n = p / r[:, None]
    hess = -(np.eye(3) - n[:, :, None] * n[:, None, :]) / r[:, None, None]
    k1, k2, e1, e2 = bcl.principal_curvatures(rows(-n, hess))
    np.testing.assert_allclose(k1, 1 / radius, rtol=1e-12)
    np.testing.assert_allclose(k2, 1 / radius, rtol=1e-12)
    check_frame(e1, e2, -n)


def test_the_inside_holding_the_lower_values_flips_the_signs():
    p = on_ellipsoid(ELLIPSOID, 20, seed=2)
    d = quadric_rows(ELLIPSOID, p)
    k1, k2, e1, e2 = bcl.principal_curvatures(d)
    m1, m2, f1, f2 = bcl.principal_curvatures(-d)
    np.testing.assert_allclose([m1, m2], [-k2, -k1], rtol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(f1 * e2, axis=1)), 1.0, atol=1e-9)


def test_a_zero_gradient_has_no_surface():
    d = np.zeros((2, 10))
    d[1, 4:7] = 1.0    # a Hessian but no gradient
    k1, k2, e1, e2 = bcl.principal_curvatures(d)
    np.testing.assert_array_equal([k1, k2], 0.0)
    assert np.all(np.isnan(e1)) and np.all(np.isnan(e2))


@pytest.mark.parametrize("bad", [np.zeros((3, 4)), np.zeros(10), np.zeros((2, 10), int)])
def test_other_arrays_are_refused(bad):
    with pytest.raises(ValueError, match=r"derivatives must be an \(N, 10\) float array"):
        bcl.principal_curvatures(bad)


CURVATURE_KERNEL = """
__kernel void principal(__global const float *rows, __global float *k) {
    size_t i = get_global_id(0);
    float d[10];
    for (int c = 0; c < 10; ++c) d[c] = rows[10 * i + c];
    float k1, k2;
    bcl_principal_curvatures(d, &k1, &k2);
    k[2 * i] = k1;
    k[2 * i + 1] = k2;
}
"""


def kernel_curvatures(device, d: np.ndarray) -> np.ndarray:
    """(N, 2) k1, k2 of curvature.h's bcl_principal_curvatures, its text taken from the
    header as it is (with common.h's bcl_max), on float32 rows d."""
    header = read_source("rendering/curvature.h")
    function = re.search(r"inline void bcl_principal_curvatures\(.*?\n}\n", header, re.S)
    helper = re.search(r"inline float bcl_max\(.*?\n", read_source("common.h"))
    program = cl.Program(device.context, helper[0] + function[0] + CURVATURE_KERNEL).build()
    mf = cl.mem_flags
    d = np.ascontiguousarray(d, np.float32)
    out = np.empty((len(d), 2), np.float32)
    rows_buf = cl.Buffer(device.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=d)
    out_buf = cl.Buffer(device.context, mf.WRITE_ONLY, out.nbytes)
    program.principal(device.queue, (len(d),), None, rows_buf, out_buf)
    cl.enqueue_copy(device.queue, out, out_buf)
    return out


def test_the_same_k_as_curvature_shadings_kernel_on_bcl_samples_rows(device):
    """On a tiny ellipsoid volume through bspline-cubic. The kernel's float32 root
    sqrt(2F - T^2) = k1 - k2 takes the rounding of 2F - T^2, delta (a few eps32 times
    2F + T^2), to at most delta / (k1 - k2) (sqrt(delta) where k1 - k2 is smaller); the rest
    rounds to a few eps32 of |k|. 16 eps32 each: the largest error is 1/25 of that bound."""
    f = lambda x, y, z: 1.0 - (x / 0.7) ** 2 - (y / 0.6) ** 2 - (z / 0.5) ** 2  # noqa: E731
    vol = bcl.BCCVolume.from_function(f, (16, 16, 16), ((-1.0, 1.0),) * 3)
    rng = np.random.default_rng(3)
    p = rng.uniform(-0.6, 0.6, size=(400, 3))
    p = p[np.linalg.norm(p, axis=1) > 0.25][:200]
    d = bcl.sample(vol, p, "bspline-cubic", device=device, storage="buffer", derivatives=2)
    k1, k2, e1, e2 = bcl.principal_curvatures(d)
    assert np.ptp(k1 - k2) > 0.5   # k1 - k2 varies: the root far from 0 and near it
    got = kernel_curvatures(device, d)
    delta = 16 * EPS32 * (2 * (k1 ** 2 + k2 ** 2) + (k1 + k2) ** 2)
    tol = (delta / np.maximum(k1 - k2, np.sqrt(delta))
           + 16 * EPS32 * np.maximum(np.abs(k1), np.abs(k2)))
    err = np.abs(got - np.stack([k1, k2], axis=1)).max(axis=1)
    assert np.all(err <= tol), (err.max(), (err / tol).max())
    g = d[:, 1:4].astype(np.float64)
    check_frame(e1, e2, g / np.linalg.norm(g, axis=1, keepdims=True))


def test_a_row_with_a_non_finite_derivative_has_no_surface():
    rows = np.zeros((3, 10))
    rows[:, 1] = 1.0                      # a gradient along x, no curvature
    rows[1, 5] = np.nan                   # a NaN in the Hessian
    rows[2, 2] = np.inf                   # an infinite gradient
    with np.errstate(all="raise"):        # and no floating-point warning on the way
        k1, k2, e1, e2 = bcl.principal_curvatures(rows)
    assert (k1[0], k2[0]) == (0.0, 0.0) and np.isfinite(e1[0]).all()
    for out in (k1[1:], k2[1:], e1[1:], e2[1:]):
        assert np.isnan(out).all()

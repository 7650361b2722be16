"""Exact derivatives from the kernels (bcl.sample(..., derivatives=1 or 2)) against central
finite differences of each filter's independent float64 reference (support/references.py),
in world units on an anisotropic volume, away from the kinks of the piecewise-linear and
trilinear filters; their fetch counts per order from the counting build; and the bad input.

Program builds (30): one counting build on image storage per (filter, order) (22), which
gives both the counts and the values checked, the plain build on buffers for the
representative cases (REPRESENTATIVE, 5: both storages; the FCC gradients, 2, in the second
tier), and one user kernel through bcl.h.
Images first: a buffer build inlines 8 reads per linear fetch, which makes the 92- and
184-fetch Hessian builds take 10-35 s each to compile."""
import numpy as np
import pyopencl as cl
import pytest

import bcl
from bcl.filters.registry import fetch_only, get_filter
from bcl.filters.sampling import check_points, run_filter
from bcl.kernels import device_api
from support.coverage import REPRESENTATIVE as STANDING
from support.coverage import tiered
from support.references import index_to_world, reference, world_to_index
from support.tolerances import derivative_atol
from support.volumes import random_bcc, random_fcc

CASES = [(n, order) for n, f in bcl.FILTERS.items() for order in range(1, f.derivatives + 1)]

# Fetches per evaluation of the value with its derivatives (each counted by the counting
# build). The linear box spline: its 4 tetrahedron vertices (box-linear reads them as the
# ends of its 2 edges). The DC-spline: the 8 samples its dense cell's corners average.
# Trilinear, per sub-lattice: 2 fetches on the cell's faces across each
# axis, 6. Tricubic, per sub-lattice: 8 per partial derivative (2 per axis), 12 for a pure
# second one (3 along its axis): 4 x 8 = 32 with the gradient, 32 + 3 x 12 + 3 x 8 = 92 with
# the Hessian. The BCC ones twice that, the FCC ones four times. The quintic box spline: its
# 32 points, one each; the 7-direction quartic one: its 30; the FCC 6-direction one: its 16.
TRILINEAR, TRICUBIC = {1: 6}, {1: 32, 2: 92}
FETCHES = {("box-nearest", 1): 4, ("box-linear", 1): 4, ("dc-linear", 1): 8,
           ("cc-trilinear", 1): TRILINEAR[1],
           ("bspline-linear", 1): 2 * TRILINEAR[1], ("cwb-linear", 1): 2 * TRILINEAR[1],
           ("fcc-trilinear", 1): 4 * TRILINEAR[1], ("fcc-cwb-linear", 1): 4 * TRILINEAR[1]}
FETCHES |= {("cc-tricubic", k): TRICUBIC[k] for k in (1, 2)}
FETCHES |= {(n, k): 4 * TRICUBIC[k] for n in ("fcc-tricubic", "fcc-cwb-cubic") for k in (1, 2)}
FETCHES |= {(n, k): 2 * TRICUBIC[k] for n in ("bspline-cubic", "cwb-cubic") for k in (1, 2)}
FETCHES |= {(n, k): 32 for n in ("box-quintic", "box-quintic-nearest") for k in (1, 2)}
FETCHES |= {("box-quartic7", k): 30 for k in (1, 2)}
FETCHES |= {("fcc-box6", k): 16 for k in (1, 2)}

# Checked on buffers with the plain build too, where the tricubic and trilinear derivatives
# take their own paths (the 64 nearest samples of tricubic.h, the cell's 8 corners of
# sublattice.h, not the linear fetches of images): on one sub-lattice, and on BCC's b,
# offset by half a cell; every case on images with the
# counting build. The FCC gradients on buffers in the second tier (fcc-trilinear's 24 linear
# fetches inline 8 reads each: 40 s to compile; fcc-tricubic's on the 64-sample path).
REPRESENTATIVE = [("box-linear", 1), ("bspline-linear", 1), ("cc-tricubic", 1),
                  ("cc-tricubic", 2), ("bspline-cubic", 2)]
ON_BUFFERS = tiered([*REPRESENTATIVE, ("fcc-trilinear", 1), ("fcc-tricubic", 1)],
                    lambda case: case in REPRESENTATIVE)

# Points per case: the quintic and 7-direction references (3072 and about 5000 linear box
# spline evaluations per point, 19 points per Hessian) get few; each is cached on its points,
# so both quintic filters and both orders share one set of evaluations.
POINTS = {"box-quintic": 32, "box-quintic-nearest": 32, "box-quartic7": 32, "fcc-box6": 32}

STEP = 1e-4           # finite-difference step, in cells (each axis: STEP * its spacing)
KINK_MARGIN = 1e-3    # cells: C0 filters are checked this far from their pieces' faces


def volume_for(name):
    """Random samples on a small anisotropic lattice (spacing 0.5, 0.7, 1.3)."""
    vol = random_bcc(shape=(6, 7, 8), seed=3)
    return {"bcc": lambda: vol, "fcc": random_fcc,
            "cc": lambda: bcl.CCVolume(vol.a, spacing=vol.spacing, origin=vol.origin)}[
        bcl.FILTERS[name].lattice]()


def away_from_kinks(r) -> np.ndarray:
    """Rows of r (a-index units) farther than KINK_MARGIN from every plane where a C0 filter's
    gradient may jump: x_i in Z/2 (trilinear cells of both sub-lattices, the DC-spline's dense
    cells) and x_i +- x_j in Z (the BCC tetrahedral mesh of the box splines)."""
    def far(v):
        return np.abs(v - np.round(v)) > KINK_MARGIN

    keep = np.all(far(2 * r), axis=1)
    for i, j in ((0, 1), (0, 2), (1, 2)):
        keep &= far(r[:, i] + r[:, j]) & far(r[:, i] - r[:, j])
    return keep


def points(vol, n=300, seed=0):
    """float32 world points of a-index positions over the volume and a cell beyond it."""
    nz, ny, nx = vol.shape
    r = np.random.default_rng(seed).uniform(-1, [nx, ny, nz], size=(n, 3))
    return index_to_world(r, vol.origin, vol.spacing).astype(np.float32)


def finite_differences(name, vol, pts, order) -> np.ndarray:
    """(N, 4) or (N, 10): the reference's value and its central differences in world units,
    step STEP cells along each axis (float64: rounding ~1e-16 / STEP^2 = 1e-8)."""
    p = pts.astype(np.float64)
    h = STEP * np.asarray(vol.spacing)
    e = np.eye(3) * h

    def f(q):
        return reference(name, vol, world_to_index(q, vol.origin, vol.spacing))

    f0 = f(p)
    plus = [f(p + e[i]) for i in range(3)]
    minus = [f(p - e[i]) for i in range(3)]
    cols = [f0] + [(plus[i] - minus[i]) / (2 * h[i]) for i in range(3)]
    if order == 2:
        cols += [(plus[i] - 2 * f0 + minus[i]) / h[i] ** 2 for i in range(3)]
        for i, j in ((0, 1), (0, 2), (1, 2)):
            cross = (f(p + e[i] + e[j]) - f(p + e[i] - e[j]) - f(p - e[i] + e[j])
                     + f(p - e[i] - e[j]))
            cols.append(cross / (4 * h[i] * h[j]))
    return np.stack(cols, axis=1)


def compare(name, order, vol, pts, got, device, storage):
    f = bcl.FILTERS[name]
    keep = np.ones(len(pts), bool) if f.derivatives == 2 else away_from_kinks(
        world_to_index(pts, vol.origin, vol.spacing))
    assert keep.sum() > 0.8 * len(pts)
    want = finite_differences(name, vol, pts[keep], order)
    assert got.shape == (len(pts), 4 if order == 1 else 10) and got.dtype == np.float32
    tol = derivative_atol(device, storage, order, min(vol.spacing))
    np.testing.assert_allclose(got[keep, 0], want[:, 0], rtol=0, atol=tol[0])
    np.testing.assert_allclose(got[keep, 1:4], want[:, 1:4], rtol=0, atol=tol[1])
    if order == 2:
        np.testing.assert_allclose(got[keep, 4:], want[:, 4:], rtol=0, atol=tol[2])


# the first tier counts the filters that stand for the others, the CC tricubic (its
# Sigg-Hadwiger derivative weights), the FCC trilinear (the cosets' offsets per axis) and
# cosine-weighted linear (the FCC weights' product rule); the second tier every other filter
FIRST_TIER = (*STANDING, "cc-tricubic", "fcc-trilinear", "fcc-cwb-linear")


@pytest.mark.parametrize("name,order", tiered(
    CASES, lambda c: c[0] in FIRST_TIER and c != ("box-quintic", 2)))   # its Hessian: second
def test_counted_derivatives_match_finite_differences(name, order, device):
    """The counting build on images: its fetch count per evaluation, and its values."""
    vol = volume_for(name)
    pts = points(vol, POINTS.get(name, 300))
    got, counts = run_filter(vol, check_points(pts), get_filter(name), device, "image",
                             count_fetches=True, derivatives=order)
    assert np.all(counts == FETCHES[name, order])
    compare(name, order, vol, pts, got, device, "image")


@pytest.mark.parametrize("name,order", ON_BUFFERS)
def test_derivatives_match_finite_differences_on_buffers(name, order, device):
    vol = volume_for(name)
    pts = points(vol, POINTS.get(name, 300), seed=1)
    got = bcl.sample(vol, pts, name, device=device, storage="buffer", derivatives=order)
    compare(name, order, vol, pts, got, device, "buffer")


def test_every_case_has_a_fetch_count_and_the_representatives_exist():
    assert set(FETCHES) == set(CASES)
    assert set(REPRESENTATIVE) <= set(CASES)


@pytest.mark.parametrize("bad", [3, -1, 1.0, 1.5, "1", True, None])
def test_bad_orders_are_refused(bad):
    vol = volume_for("box-linear")
    with pytest.raises(ValueError, match="derivatives must be 0 .*, 1 .* or 2"):
        bcl.sample(vol, points(vol, 4), "box-linear", derivatives=bad)


@pytest.mark.parametrize("name", [n for n, f in bcl.FILTERS.items() if f.derivatives < 2])
def test_filters_without_second_derivatives_say_why(name):
    vol = volume_for(name)
    order = bcl.FILTERS[name].derivatives + 1
    with pytest.raises(ValueError, match=f"filter '{name}' cannot give derivatives={order}"):
        bcl.sample(vol, points(vol, 4), name, derivatives=order)


def test_a_filter_without_an_exact_derivative_refuses_it():
    """Never a silent finite difference: a filter whose kernel has none (the fetch-only bound)
    says so."""
    f = fetch_only(bcl.FILTERS["box-linear"])
    vol = volume_for("box-linear")
    with pytest.raises(ValueError, match="its kernel has no exact derivative"):
        bcl.sample(vol, points(vol, 4), f, derivatives=1)


USER_KERNEL = """
#include <bcl.h>
__kernel void gradients(BCL_VOLUME_KERNEL_TYPE vol, int4 dims, float2 quant, float4 origin,
                        float4 inv_spacing, __global const float *pts, __global float *out) {
    int g = get_global_id(0);
    bcl_volume v = bcl_volume_make(dims, quant, origin, inv_spacing);
    float d[4];
    bcl_box_linear_grad(vol, v, (float3)(pts[3 * g], pts[3 * g + 1], pts[3 * g + 2]), d);
    for (int k = 0; k < 4; ++k)
        out[4 * g + k] = d[k];
}
"""


def test_a_users_kernel_gets_the_gradient_in_world_units(device):
    """The device API (docs/kernel-api.md): bcl.h built with -DBCL_DERIVATIVES=1 gives
    bcl_<name>_grad, in world units."""
    vol = volume_for("box-linear")
    pts = points(vol, 64, seed=2)
    api = device_api("box-linear", "buffer", device)
    prog = cl.Program(device.context, USER_KERNEL).build(
        options=[*api.options, "-DBCL_DERIVATIVES=1"])
    mf = cl.mem_flags
    pts_buf = cl.Buffer(device.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=pts)
    out = np.empty((len(pts), 4), np.float32)
    out_buf = cl.Buffer(device.context, mf.WRITE_ONLY, out.nbytes)
    prog.gradients(device.queue, (len(pts),), None, *api.arguments(vol), pts_buf, out_buf)
    cl.enqueue_copy(device.queue, out, out_buf)
    compare("box-linear", 1, vol, pts, out, device, "buffer")


def test_float64_points_give_the_same_rows(device):
    """float64 points go through device buffers chunk by chunk (run_filter's copied path),
    float32 ones in place: both lay out the (N, 4) rows alike."""
    vol = volume_for("box-linear")
    pts = points(vol, 50, seed=3)
    in_place = bcl.sample(vol, pts, "box-linear", storage="buffer", derivatives=1)
    copied = bcl.sample(vol, pts.astype(np.float64), "box-linear", storage="buffer",
                        derivatives=1)
    np.testing.assert_allclose(copied, in_place, rtol=0, atol=1e-5)
    assert copied.shape == (50, 4)
    assert bcl.sample(vol, pts[:0], "box-linear", storage="buffer", derivatives=1).shape == (0, 4)

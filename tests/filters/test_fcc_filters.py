"""The FCC filters against independent references, each coset's fetch at its offset, and the
lattice checks between filters and volumes. Programs: each FCC filter, one per storage (the
counting builds are tests/filters/test_fetches.py's), and fcc-cwb-linear at lam = 0.5 on
buffers (the build its prefilter's stencil needs: tests/filters/test_prefilter_fcc.py)."""
import numpy as np
import pyopencl as cl
import pytest

import bcl
from bcl.filters.registry import filters_for
from bcl.kernels.storage import IMAGE_LAYOUTS
from support.references import FCC_OFFSETS, _trilinear, index_to_world, reference, world_to_index
from support.tolerances import atol
from support.volumes import random_bcc, random_fcc

FCC_FILTERS = filters_for("fcc")


def sample_at(volume, r, name, device, storage):
    """The filter at a-index positions r (as float32 world points), and r recomputed from
    those points, for the reference."""
    pts = index_to_world(r, volume.origin, volume.spacing).astype(np.float32)
    got = bcl.sample(volume, pts, name, device=device, storage=storage)
    return got, world_to_index(pts, volume.origin, volume.spacing)


@pytest.mark.parametrize("name", FCC_FILTERS)
def test_fcc_filter_matches_reference(name, device, storage):
    """Random points over the volume and a cell and a half beyond it (clamp-to-edge)."""
    vol = random_fcc()
    nz, ny, nx = vol.shape
    r = np.random.default_rng(5).uniform(-1.5, [nx + 0.5, ny + 0.5, nz + 0.5], size=(400, 3))
    got, r_exact = sample_at(vol, r, name, device, storage)
    assert got.dtype == np.float32 and np.all(np.isfinite(got))
    np.testing.assert_allclose(got, reference(name, vol, r_exact), rtol=0,
                               atol=atol(device, storage))


def test_cosine_weighted_fcc_at_lam_below_1_matches_reference(device):
    """The weights' amplitude reaches the kernel (the build the prefilter's stencil makes)."""
    vol = random_fcc(seed=4)
    r = np.random.default_rng(12).uniform(-1, np.array(vol.shape[::-1]), size=(300, 3))
    got, r_exact = sample_at(vol, r, "fcc-cwb-linear:lam=0.5", device, "buffer")
    np.testing.assert_allclose(got, reference("fcc-cwb-linear:lam=0.5", vol, r_exact),
                               rtol=0, atol=atol(device, "buffer"))


def lattice_points(volume) -> np.ndarray:
    """a-index positions of every point of coset 0, then 1, 2, 3."""
    k, j, i = (g.ravel() for g in np.meshgrid(*map(np.arange, volume.shape), indexing="ij"))
    return np.concatenate([np.stack([i, j, k], axis=1) + o for o in FCC_OFFSETS])


def test_cosine_weighted_fcc_linear_interpolates(device, storage):
    """At lam = 1 each coset's cosine weight is 1 on its own points and 0 on the others'."""
    vol = random_fcc(seed=13)
    assert bcl.FILTERS["fcc-cwb-linear"].interpolating
    got, _ = sample_at(vol, lattice_points(vol), "fcc-cwb-linear", device, storage)
    np.testing.assert_allclose(got, np.concatenate([p.ravel() for p in vol.planes]), rtol=0,
                               atol=atol(device, storage))


def test_each_coset_is_read_at_its_offset(device, storage):
    """One coset non-zero at a time: fcc-trilinear is a quarter of that coset's trilinear
    interpolant at its own index r - offset, so a coset read from the wrong plane or channel,
    or at the wrong shift, fails here by name."""
    full = random_fcc(seed=11)
    zero = np.zeros(full.shape)
    r = np.random.default_rng(6).uniform(0.0, np.array(full.shape[::-1]) - 1, size=(300, 3))
    for s in range(4):
        cosets = [full.planes[s] if t == s else zero for t in range(4)]
        vol = bcl.FCCVolume(*cosets, spacing=full.spacing, origin=full.origin)
        got, r_exact = sample_at(vol, r, "fcc-trilinear", device, storage)
        want = _trilinear(full.planes[s], r_exact - FCC_OFFSETS[s]) / 4
        np.testing.assert_allclose(got, want, rtol=0, atol=atol(device, storage),
                                   err_msg=f"coset {s}")


def test_registry_declares_lattices():
    assert FCC_FILTERS == ["fcc-trilinear", "fcc-tricubic", "fcc-cwb-linear", "fcc-cwb-cubic",
                           "fcc-box6"]
    assert all(f.lattice in bcl.LATTICES for f in bcl.FILTERS.values())
    assert not set(FCC_FILTERS) & set(filters_for("bcc") + filters_for("cc"))
    for name in FCC_FILTERS:   # their image layout holds an FCC volume
        assert IMAGE_LAYOUTS[bcl.FILTERS[name].image_layout][0] == "fcc"


@pytest.mark.parametrize("volume_of, name, have, want", [
    (random_bcc, "fcc-trilinear", "bcc", "fcc"),
    (lambda: bcl.CCVolume(random_bcc().a), "fcc-tricubic", "cc", "fcc"),
    (random_fcc, "box-linear", "fcc", "bcc"),
    (random_fcc, "cc-trilinear", "fcc", "cc"),
])
def test_a_filter_of_another_lattice_is_refused_naming_both(volume_of, name, have, want,
                                                            device):
    with pytest.raises(ValueError) as err:
        bcl.sample(volume_of(), np.zeros((2, 3)), name, device=device)
    message = str(err.value)
    assert f"lattice {want}" in message and f"lattice {have}" in message
    offered = message.rsplit(": ", 1)[1].split(", ")
    assert offered == filters_for(have)   # the filters of the volume's lattice, only those


def test_four_channel_images_are_rgba(device):
    """The FCC image holds coset s in channel s: never a two-channel format."""
    if not device.limits.image_support:
        pytest.skip(f"{device.name} has no images")
    fmt = device.check_image3d(4, 4, 4, 4, "an FCC test image")
    assert fmt.channel_order == cl.channel_order.RGBA


NAMED = """#include <bcl.h>
__kernel void named(BCL_VOLUME_KERNEL_TYPE vol, int4 dims, float2 quant, float4 origin,
                    float4 inv_spacing, __global const float *p, __global float *out) {
    int g = get_global_id(0);
    bcl_volume v = bcl_volume_make(dims, quant, origin, inv_spacing);
    out[g] = bcl_fcc_trilinear(vol, v, (float3)(p[3 * g], p[3 * g + 1], p[3 * g + 2]));
}
"""


def test_a_users_kernel_gets_the_coset_table_through_bcl_h(device, storage):
    """The device API's options carry the FCC coset table: a user's kernel over <bcl.h>
    gives bcl.sample's values."""
    api = bcl.kernels.device_api("fcc-trilinear", storage, device)
    assert "-DBCL_COSETS=4" in api.options
    vol = random_fcc()
    pts = np.random.default_rng(8).uniform(0, 5, (50, 3)).astype(np.float32)
    ctx, mf = device.context, cl.mem_flags
    out = np.empty(len(pts), np.float32)
    pts_buf = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=pts)
    out_buf = cl.Buffer(ctx, mf.WRITE_ONLY, out.nbytes)
    api.build(NAMED).named(device.queue, (len(pts),), None, *api.arguments(vol), pts_buf,
                           out_buf)
    cl.enqueue_copy(device.queue, out, out_buf)
    want = bcl.sample(vol, pts, "fcc-trilinear", device=device, storage=storage)
    np.testing.assert_allclose(out, want, rtol=0, atol=atol(device, storage))


def test_unorm16_rgba_image_is_within_the_quantisation_bound(device):
    """16-bit samples in the four-channel image: within half a quantisation step (scaled by
    the filter's weights, which sum to 1) of the float32 samples' values."""
    if not device.limits.image_support:
        pytest.skip(f"{device.name} has no images")
    vol = random_fcc()
    pts = np.random.default_rng(9).uniform(0, 4, (200, 3))
    exact = bcl.sample(vol, pts, "fcc-trilinear", device=device, storage="image")
    got = bcl.sample(vol, pts, "fcc-trilinear", device=device, storage="image",
                     precision="unorm16")
    lo, hi = vol.value_range
    np.testing.assert_allclose(got, exact, rtol=0,
                               atol=(hi - lo) / 65535 / 2 + atol(device, "image"))

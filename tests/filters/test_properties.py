"""Property-based tests (hypothesis): for any placement and any points, every filter is a
partition of unity, reproduces linear functions away from the faces, interpolates where the
registry says so, and is clamp-to-edge far outside; bad placements are refused."""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import bcl
from bcl.filters.registry import filters_for
from support.tolerances import atol

SETTINGS = settings(max_examples=12, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])
spacing = st.tuples(*[st.floats(0.05, 5.0)] * 3)
origin = st.tuples(*[st.floats(-1e3, 1e3)] * 3)
shape = st.tuples(*[st.integers(5, 9)] * 3)
BCC = filters_for("bcc")


def volume_of(value_of, shape, spacing, origin, lattice="bcc"):
    """A volume whose samples are value_of(world x, y, z) at its own lattice points."""
    nz, ny, nx = shape
    k, j, i = np.meshgrid(*map(np.arange, shape), indexing="ij")
    h, o = np.array(spacing), np.array(origin)

    def at(shift):
        return value_of(o[0] + h[0] * (i + shift), o[1] + h[1] * (j + shift),
                        o[2] + h[2] * (k + shift))
    if lattice == "cc":
        return bcl.CCVolume(at(0.0), spacing=spacing, origin=origin)
    return bcl.BCCVolume(at(0.0), at(0.5), spacing=spacing, origin=origin)


def inside(vol, margin_cells, n, seed):
    lo = np.array([b[0] for b in vol.bounds]) + margin_cells * np.array(vol.spacing)
    hi = np.array([b[1] for b in vol.bounds]) - margin_cells * np.array(vol.spacing)
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, 3))


@pytest.mark.parametrize("name", BCC + filters_for("cc"))
@SETTINGS
@given(shape=shape, spacing=spacing, origin=origin, c=st.floats(-10, 10),
       seed=st.integers(0, 2**16))
def test_partition_of_unity(name, shape, spacing, origin, c, seed, device):
    lattice = bcl.FILTERS[name].lattice
    vol = volume_of(lambda x, y, z: np.full(np.shape(x), c), shape, spacing, origin, lattice)
    far = np.array(spacing) * 40
    pts = np.random.default_rng(seed).uniform(np.array(origin) - far, np.array(origin) + far,
                                              size=(200, 3))
    got = bcl.sample(vol, pts, name, device=device, storage="buffer")
    np.testing.assert_allclose(got, c, rtol=0, atol=max(1.0, abs(c)) * atol(device, "buffer"))


@pytest.mark.parametrize("name", BCC + filters_for("cc"))
@SETTINGS
@given(shape=st.tuples(*[st.integers(7, 10)] * 3), spacing=spacing, origin=origin,
       g=st.tuples(*[st.floats(-2, 2)] * 3), seed=st.integers(0, 2**16))
def test_linear_reproduction(name, shape, spacing, origin, g, seed, device):
    f = bcl.FILTERS[name]

    def lin(x, y, z):   # relative to the origin: values of order 1 for every placement
        return 0.5 + g[0] * (x - origin[0]) / spacing[0] / 8 + g[1] * (y - origin[1]) / \
            spacing[1] / 8 + g[2] * (z - origin[2]) / spacing[2] / 8
    vol = volume_of(lin, shape, spacing, origin, f.lattice)
    pts = inside(vol, f.reach, 200, seed)
    got = bcl.sample(vol, pts, name, device=device, storage="buffer")
    np.testing.assert_allclose(got, lin(*pts.T), rtol=0, atol=4 * atol(device, "buffer"))


@pytest.mark.parametrize("name", [n for n in BCC if bcl.FILTERS[n].interpolating])
@SETTINGS
@given(shape=shape, spacing=spacing, origin=origin, seed=st.integers(0, 2**16))
def test_interpolation_where_the_registry_says_so(name, shape, spacing, origin, seed, device):
    rng = np.random.default_rng(seed)
    vol = bcl.BCCVolume(rng.random(shape), rng.random(shape), spacing=spacing, origin=origin)
    k, j, i = (rng.integers(0, n, 50) for n in shape)
    h, o = np.array(spacing), np.array(origin)
    for plane, shift in ((vol.a, 0.0), (vol.b, 0.5)):
        pts = o + h * (np.stack([i, j, k], axis=1) + shift)
        got = bcl.sample(vol, pts, name, device=device, storage="buffer")
        np.testing.assert_allclose(got, plane[k, j, i], rtol=0, atol=atol(device, "buffer"))


@SETTINGS
@given(shape=shape, spacing=spacing, origin=origin, seed=st.integers(0, 2**16),
       frac=st.tuples(*[st.floats(0, 1)] * 3))
def test_far_outside_nothing_changes_with_distance(shape, spacing, origin, seed, frac, device):
    """Beyond a corner, past every filter's reach, the clamp-to-edge extension is constant on
    each sub-lattice: moving a point whole cells further out changes no value."""
    rng = np.random.default_rng(seed)
    vol = bcl.BCCVolume(rng.random(shape), rng.random(shape), spacing=spacing, origin=origin)
    h = np.array(spacing)
    near = np.array(origin) - h * (6 + np.array(frac))
    further = near - 20 * h
    for name in BCC:
        got = bcl.sample(vol, [near, further], name, device=device, storage="buffer")
        assert abs(got[0] - got[1]) <= 4 * atol(device, "buffer"), (name, got)


@SETTINGS
@given(shape=shape, spacing=spacing, origin=origin, seed=st.integers(0, 2**16))
def test_save_load_round_trip(shape, spacing, origin, seed, tmp_path_factory):
    rng = np.random.default_rng(seed)
    vol = bcl.BCCVolume(rng.random(shape), rng.random(shape), spacing=spacing, origin=origin)
    path = tmp_path_factory.mktemp("rt") / "v.bcc.zarr"
    back = bcl.load(bcl.save(vol, path))
    assert back.spacing == vol.spacing and back.origin == vol.origin
    np.testing.assert_array_equal(back.a, vol.a)
    np.testing.assert_array_equal(back.b, vol.b)


@given(bad=st.one_of(st.just(0.0), st.floats(max_value=0.0), st.just(float("nan")),
                     st.just(float("inf"))))
def test_bad_spacing_is_refused(bad):
    with pytest.raises(ValueError, match="spacing"):
        bcl.BCCVolume(np.zeros((2, 2, 2)), np.zeros((2, 2, 2)), spacing=(1.0, bad, 1.0))

"""Volumes far from 0 keep their precision: the origin is subtracted in float64 on the host,
for sampling and for the renderer's rays (issue 13, item 8)."""
import numpy as np
import pytest

import bcl
from bcl.filters.registry import filters_for
from support.tolerances import atol

FAR = 1e5


@pytest.mark.parametrize("name", filters_for("bcc") + ["cc-trilinear"])
def test_linear_function_far_from_the_origin(name, device, storage):
    """A linear function at origin 1e5, spacing 0.1: float32 points would carry an error of
    about 0.004 (half an ulp at 1e5), 0.02 in the values; float64 subtraction leaves ~1e-6."""
    def lin(x, y, z):
        return 0.3 + 0.5 * (x - FAR) - 0.2 * (y - FAR) + 0.1 * (z - FAR)

    n, h = 10, 0.1
    bounds = [(FAR, FAR + h * (n - 1))] * 3
    cls = bcl.CCVolume if name == "cc-trilinear" else bcl.BCCVolume
    vol = cls.from_function(lin, (n, n, n), bounds)
    reach = h * bcl.FILTERS[name].reach
    pts = np.random.default_rng(8).uniform(FAR + reach, FAR + h * (n - 1) - reach, (2000, 3))
    got = bcl.sample(vol, pts, name, device=device, storage=storage)
    np.testing.assert_allclose(got, lin(*pts.T), rtol=0, atol=3 * atol(device, storage))


def test_huge_finite_points_are_not_called_nan(volume, device):
    with pytest.raises(ValueError, match="float32 range") as err:
        bcl.sample(volume, [[1e39, 0, 0]], device=device)
    assert "NaN" not in str(err.value)


def test_render_far_from_the_origin_matches_the_render_at_zero(device, storage):
    n, h = 12, 0.1
    rng = np.random.default_rng(9)
    a, b = rng.random((2, n, n, n))
    near = bcl.BCCVolume(a, b, spacing=h)
    far = bcl.BCCVolume(a, b, spacing=h, origin=(FAR, FAR, -FAR))
    cams = [bcl.Camera.framing(v.bounds, 30, 20) for v in (near, far)]
    (_, d0), (_, d1) = (bcl.render(v, iso=0.5, camera=c, size=(24, 24), return_depth=True,
                                   device=device, storage=storage)
                        for v, c in zip((near, far), cams))
    hit = np.isfinite(d0)
    assert hit.mean() > 0.3 and np.array_equal(hit, np.isfinite(d1))
    np.testing.assert_allclose(d1[hit], d0[hit], rtol=0, atol=1e-3 * h)


@pytest.mark.parametrize("name", filters_for("bcc") + filters_for("cc"))
def test_a_constant_near_float32s_largest_stays_finite(name, device, storage):
    """Every filter is a weighted mean of samples, so a constant 3e38 volume (within float32,
    whose largest is 3.4e38) samples to 3e38 everywhere; bspline-linear and bspline-cubic
    summed before halving and gave inf at every point."""
    value = np.float32(3e38)
    cls = bcl.CCVolume if name in filters_for("cc") else bcl.BCCVolume
    samples = [np.full((6, 6, 6), value)] * (2 if cls is bcl.BCCVolume else 1)
    vol = cls(*samples)
    pts = np.random.default_rng(4).uniform(-1, 7, (200, 3)) * np.asarray(vol.spacing)
    got = bcl.sample(vol, pts, name, device=device, storage=storage)
    np.testing.assert_allclose(got, np.full(len(pts), value, np.float64), rtol=1e-6)


def test_float64_points_are_converted_chunk_by_chunk(volume, device, monkeypatch):
    """float64 points become float32 relative points one launch's chunk at a time, never all
    at once (three whole copies made 10^8 points peak at 3.2x their size): with the chunk
    made 1024 points, no conversion sees more than 1024, every point is converted once, and
    the values are those of an unchunked run."""
    from bcl.filters import sampling

    rng = np.random.default_rng(6)
    lo, hi = np.asarray(volume.bounds).T
    pts = rng.uniform(lo, hi, (4500, 3))
    whole = bcl.sample(volume, pts, "box-linear", device=device)
    seen = []
    convert = sampling.relative_points
    monkeypatch.setattr(sampling, "CHUNK", 1024)
    monkeypatch.setattr(sampling, "relative_points",
                        lambda p, origin: seen.append(len(p)) or convert(p, origin))
    chunked = bcl.sample(volume, pts, "box-linear", device=device)
    assert max(seen) <= 1024 and sum(seen) == len(pts), seen
    np.testing.assert_array_equal(chunked, whole)

"""The viewer's camera math: a known drag gives a known camera (docs/viewer.md)."""
import math

import numpy as np
import pytest

import bcl
from bcl.viewer.orbit import DEGREES_PER_PIXEL, MAX_ELEVATION, ZOOM_LIMITS, Orbit

BOUNDS = ((-1, 1), (-1, 1), (-1, 1))


def test_framing_is_bcl_camera_framing():
    mine, theirs = Orbit.framing(BOUNDS).camera(), bcl.Camera.framing(BOUNDS)
    for name in ("eye", "target", "up"):
        assert np.allclose(getattr(mine, name), getattr(theirs, name), rtol=0, atol=1e-12)
    assert mine.fov == theirs.fov


def test_drag_right_and_down_turn_by_the_documented_angle():
    o = Orbit.framing(BOUNDS).drag(40, 10)
    assert o.azimuth == pytest.approx(30 - 40 * DEGREES_PER_PIXEL)
    assert o.elevation == pytest.approx(20 + 10 * DEGREES_PER_PIXEL)
    assert Orbit.framing(BOUNDS).drag(0, 1e4).elevation == MAX_ELEVATION
    assert -180 <= Orbit.framing(BOUNDS).drag(1e4, 0).azimuth < 180


def test_zoom_scales_the_distance_within_limits():
    o = Orbit.framing(BOUNDS)
    assert o.zoom(100).distance == pytest.approx(o.distance * math.exp(0.1))
    assert o.zoom(-1e5).distance == pytest.approx(o.distance * ZOOM_LIMITS[0])
    assert o.zoom(1e5).distance == pytest.approx(o.distance * ZOOM_LIMITS[1])


def test_pan_keeps_a_point_at_the_target_depth_under_the_pointer():
    """The old target, seen from the panned camera, lands dx pixels right and dy down."""
    o, height, dx, dy = Orbit.framing(BOUNDS), 200, 30.0, -12.0
    p = o.pan(dx, dy, height)
    f, r, u = p.camera().basis()
    v = np.asarray(o.target) - np.asarray(p.camera().eye)
    t = math.tan(math.radians(p.fov) / 2)
    col = (v @ r / (v @ f) / t + 1) * height / 2   # pixel of the old target (square image)
    row = (1 - v @ u / (v @ f) / t) * height / 2
    assert (col - height / 2, row - height / 2) == pytest.approx((dx, dy))

"""The frame budget: previews sized from the measured cost of the last ones, a bad budget
refused, and the frame header saying what a frame used."""
import json
import math

import pytest

import bcl
from bcl.viewer.budget import CHOICES, MEASURED, FrameBudget, check_fps
from bcl.viewer.core import REFINE_DIVISORS, REFINE_OVER_MS, Viewer
from bcl.viewer.messages import MIN_SIDE, parse
from support.cli import one_line, run_bcl


def send(session, **msg):
    session.handle(parse(json.dumps(msg)))


@pytest.fixture(scope="module")
def viewer():
    return Viewer(bcl.datasets.marschner_lobb(8), label="ML 8", fps=30)


def predicted(cost_ms_per_ray, size, choice, panes=1):
    """Brute force: the time a choice takes at a cost per ray (ray-steps at the base step)."""
    d, k = choice
    w, h = size
    return cost_ms_per_ray * panes * max(MIN_SIDE, w // d) * max(MIN_SIDE, h // d) / k


@pytest.mark.parametrize("cost", [1e-6, 1e-4, 4e-4, 1e-3, 1e-1])
def test_budget_picks_the_best_preview_predicted_to_fit(cost):
    budget = FrameBudget(30)
    for _ in range(3):
        budget.record(render_ms=cost * 1000, rays=1000, step_multiple=1)   # faked measurement
    fits = [c for c in CHOICES if predicted(cost, (512, 512), c) <= 1000 / 30]
    assert budget.choose((512, 512), MIN_SIDE) == (fits[0] if fits else CHOICES[-1])


def test_slow_frames_make_smaller_previews(viewer):
    s = viewer.session()
    viewer.budget.costs.clear()
    viewer.budget.record(render_ms=1.0, rays=512 * 512, step_multiple=1)   # fast: full size
    send(s, type="orbit", dx=3, dy=0)
    fast = s.take()
    for _ in range(5):
        viewer.budget.record(render_ms=2000.0, rays=512 * 512, step_multiple=1)   # slow
    send(s, type="orbit", dx=3, dy=0)
    slow = s.take()
    assert fast.size == (512, 512) and fast.step_multiple == 1
    assert slow.size[0] < fast.size[0] and slow.step_multiple > 1
    # the preview renders at that size and step, and its header says so
    frame = viewer.render(slow)
    h = frame.header
    assert (h["width"], h["height"]) == slow.size and h["preview"] and h["level"] == 0
    assert h["step"] == pytest.approx(0.5 * min(viewer.volume.spacing) * slow.step_multiple)
    assert h["budget_ms"] == pytest.approx(1000 / 30)


@pytest.mark.parametrize("fixed_ms, us_per_ray", [(5.0, 0.25), (20.0, 0.1), (0.0, 0.5)])
def test_budget_separates_a_frame_s_fixed_cost_from_its_cost_per_ray(fixed_ms, us_per_ray):
    """Frames costing a fixed part plus a part per ray, measured at several sizes: the
    prediction at any size is that line, so small previews do not make bigger ones look
    too slow (a cost per ray alone, from 64^2 previews, held the chest CT's drag at 64^2
    when 256^2 fitted the budget)."""
    budget = FrameBudget(30)
    cost = lambda rays, k=1: fixed_ms + 1e-3 * us_per_ray * rays / k   # noqa: E731
    for side in (64, 128, 64, 96, 64):
        budget.record(cost(side * side), side * side, 1)
    for rays, k in ((512 * 512, 1), (170 * 170, 1), (32 * 32, 4)):
        assert budget.predicted_ms(rays, k) == pytest.approx(cost(rays, k), rel=1e-9)
    # the choice: the best predicted by that line to fit, brute force over the choices
    fits = [(d, k) for d, k in CHOICES
            if cost(max(MIN_SIDE, 512 // d) ** 2, k) <= 1000 / 30]
    assert budget.choose((512, 512), MIN_SIDE) == (fits[0] if fits else CHOICES[-1])
    # frames all of one size after that keep the fixed part fitted before
    for _ in range(8):
        budget.record(cost(128 * 128), 128 * 128, 1)
    assert budget.predicted_ms(512 * 512, 1) == pytest.approx(cost(512 * 512), rel=1e-9)


def test_one_slow_frame_does_not_move_the_prediction():
    budget = FrameBudget(30)
    for side in (64, 128, 256, 64, 128, 256, 64):
        budget.record(4.0 + 1e-4 * side * side, side * side, 1)
    budget.record(900.0, 128 * 128, 1)   # a frame that waited on another process
    assert budget.predicted_ms(512 * 512, 1) == pytest.approx(4.0 + 1e-4 * 512 * 512,
                                                              rel=0.05)


@pytest.mark.parametrize("fps", [0, -5, math.nan, math.inf])
def test_bad_budget_is_refused(fps):
    with pytest.raises(ValueError, match="--fps must be a positive number"):
        check_fps(fps)


@pytest.mark.parametrize("fps", ["0", "nan"])
def test_bcl_view_refuses_a_bad_fps(fps):
    result = run_bcl("view", "--fps", fps, "--port", "0")
    assert result.returncode == 2
    one_line(result.stderr, "--fps must be a positive number")


def test_release_after_slow_previews_refines_quarter_half_full(viewer):
    s = viewer.session()
    viewer.budget.costs.clear()
    for _ in range(5):
        viewer.budget.record(render_ms=2000.0, rays=512 * 512, step_multiple=1)   # slow
    send(s, type="orbit", dx=3, dy=0)
    s.take()
    send(s, type="render", id=7)
    taken = [s.take() for _ in range(4)]
    assert [(r.size, r.preview, r.id) for r in taken[:3]] == [
        ((128, 128), True, 7), ((256, 256), True, 7), ((512, 512), False, 7)]
    assert taken[3] is None
    # new input drops the refinements still to come
    send(s, type="orbit", dx=3, dy=0)
    s.take()
    send(s, type="render")
    s.take()
    send(s, type="set", iso=0.3)
    assert s.take().size == (512, 512) and s.take() is None


def test_release_after_fast_previews_is_the_full_frame_at_once(viewer):
    s = viewer.session()
    viewer.budget.costs.clear()
    viewer.budget.record(render_ms=1.0, rays=512 * 512, step_multiple=1)
    send(s, type="orbit", dx=3, dy=0)
    s.take()
    send(s, type="render")
    assert s.take().size == (512, 512) and s.take() is None


def measured(viewer, ms_per_ray):
    """The budget's measure of frames costing `ms_per_ray` a ray (no fixed part)."""
    viewer.budget.costs.clear()
    viewer.budget.full.clear()
    viewer.budget.fixed_ms = 0.0
    for _ in range(5):
        viewer.budget.record(render_ms=ms_per_ray * 512 * 512, rays=512 * 512, step_multiple=1)


@pytest.mark.parametrize("ms_per_ray", [1e-4, 3e-4, 8e-4, 3e-3, 1e-1])
def test_release_refines_only_sharper_than_the_last_preview_and_only_when_slow(
        viewer, ms_per_ray):
    """The frames before the full one after release: none where the full frame is predicted
    within REFINE_OVER_MS (they would only delay it), else those of REFINE_DIVISORS sharper
    than the last preview shown (one at or below its sharpness shows nothing new)."""
    measured(viewer, ms_per_ray)
    s = viewer.session()
    send(s, type="set", size=[512, 512])
    s.take()
    send(s, type="orbit", dx=3, dy=0)
    shown = s.take().divisor
    send(s, type="render", id=9)
    chain = [s.take() for _ in range(len(REFINE_DIVISORS) + 2)]
    slow = ms_per_ray * 512 * 512 > REFINE_OVER_MS
    want = [512 // d for d in REFINE_DIVISORS if slow and d < shown] + [512]
    assert [r.size[0] for r in chain if r] == want
    assert [r.preview for r in chain if r] == [True] * (len(want) - 1) + [False]
    assert chain[len(want):] == [None] * (len(chain) - len(want))


@pytest.mark.parametrize("full_ms", [120.0, 250.0, 900.0])
def test_the_full_frame_after_release_is_predicted_from_full_frames(viewer, full_ms):
    """Coarse previews cost more per ray-step than full frames do (iso rays stop at the
    surface, so a step 4 times as long does not take a quarter of the time): the full frame
    after release is predicted from the full frames measured at its size, and refined only
    where those took over REFINE_OVER_MS."""
    viewer.budget.costs.clear()
    viewer.budget.full.clear()
    for _ in range(3):
        viewer.budget.record(full_ms, 512 * 512, 1, full=True)
    for side in (128, 170) * 4:   # previews at 4 times the step, on the line 2 ms plus
        # 4 us a ray-step: "1050 ms" at full size
        viewer.budget.record(2.0 + 4e-3 * side * side / 4, side * side, 4)
    assert viewer.budget.predicted_ms(512 * 512, 1) > 1000
    assert viewer.budget.predicted_full_ms(512 * 512) == full_ms
    s = viewer.session()
    send(s, type="set", size=[512, 512])
    s.take()
    send(s, type="orbit", dx=3, dy=0)
    s.take()
    send(s, type="render")
    sizes = [r.size[0] for r in iter(s.take, None)]
    assert (sizes == [512]) == (full_ms <= REFINE_OVER_MS) and sizes[-1] == 512


@pytest.mark.parametrize("ms_per_ray", [1e-5, 8e-4, 1e-1])
def test_a_moving_slider_gets_a_preview_then_the_full_frame(viewer, ms_per_ray):
    """A `set` with moving (a slider dragged) is answered as a drag is, by a preview the
    budget sizes, and its full frame follows unless newer input comes first."""
    measured(viewer, ms_per_ray)
    s = viewer.session()
    send(s, type="set", size=[512, 512])
    s.take()
    d, _ = viewer.budget.choose((512, 512), MIN_SIDE)
    send(s, type="set", iso=0.4, moving=True, id=3)
    first, then = s.take(), s.take()
    if d == 1:   # the full size fits the budget: the full frame at once
        assert (first.preview, first.size, then) == (False, (512, 512), None)
    else:
        assert first.preview and first.size == (512 // d, 512 // d) and first.id == 3
        assert (then.preview, then.size, then.state.iso) == (False, (512, 512), 0.4)
        assert s.take() is None
    # newer input drops the full frame still to come
    send(s, type="set", iso=0.45, moving=True)
    s.take()
    send(s, type="set", iso=0.5, moving=True)
    assert [r.state.iso for r in (s.take(), s.take()) if r] == [0.5] * (1 + (d != 1))


def test_the_fixed_part_outlives_a_switch_and_the_costs_do_not():
    """Frames of another program (`frame_of`) start the costs and full frames over; the
    fixed part, fitted from frames of two sizes, stays (the set-up and read-back of every
    filter)."""
    budget = FrameBudget(30)
    for side in (64, 128) * 4:
        budget.record(5.0 + 1e-3 * side * side, side * side, 1, full=True, frame_of="fast")
    assert budget.fixed_ms == pytest.approx(5.0)
    budget.record(5.0 + 1e-2 * 64 * 64, 64 * 64, 1, full=True, frame_of="slow")
    assert budget.fixed_ms == pytest.approx(5.0) and len(budget.costs) == 1
    assert budget.predicted_ms(128 * 128, 1) == pytest.approx(5.0 + 1e-2 * 128 * 128)
    assert budget.predicted_full_ms(128 * 128) == pytest.approx(5.0 + 1e-2 * 128 * 128)


@pytest.mark.parametrize("change, starts_over", [
    ({"filter": "dc-linear"}, True), ({"mode": "mip"}, True), ({"step": "finer"}, True),
    ({"iso": 0.45}, False)])
def test_a_switch_measures_full_frames_anew(viewer, change, starts_over):
    """After a switch of filter, mode or step the full frame after a gesture is predicted
    from the new frames only (the old ones took 2 s here), and previews from their cost;
    a new iso-value (every frame of a slider's drag) keeps what was measured."""
    if change.get("step") == "finer":
        change = {"step": 0.75 * viewer.default_step()}
    s = viewer.session()
    send(s, type="set", filter="box-linear", mode="iso", step=None, iso=0.5, size=[16, 16])
    viewer.render(s.take())
    for _ in range(MEASURED):
        viewer.budget.record(2000.0, 16 * 16, 1, full=True)   # slow frames of that state
    send(s, type="set", **change)
    header = viewer.render(s.take()).header
    predicted = viewer.budget.predicted_full_ms(16 * 16)
    if starts_over:
        assert predicted == header["render_ms"] and list(viewer.budget.costs) == [
            (header["render_ms"], 16 * 16)]
    else:
        assert predicted == 2000.0 and len(viewer.budget.costs) == MEASURED

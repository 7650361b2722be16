"""The viewer's core without a server: sessions, validation against the volume, newest-wins,
and frames whose pixels are bcl.render's."""
import json
import struct

import numpy as np
import pytest

import bcl
from bcl.rendering.presets import PRESETS
from bcl.rendering.views import VIEWS
from bcl.viewer import core
from bcl.viewer.budget import UNMEASURED
from bcl.viewer.core import Viewer
from bcl.viewer.messages import BadMessage, parse
from bcl.viewer.pixels import check_encoding, jpeg, rgba8
from support.coverage import FULL
from support.frames import jpeg_pixels, over_black8, psnr8, rgba8_pixels, straight_rgba8


@pytest.fixture(scope="module")
def viewer():
    return Viewer(bcl.datasets.marschner_lobb(16), label="ML 16")


def send(session, **msg):
    session.handle(parse(json.dumps(msg)))


def test_frame_bytes_are_straight_alpha_levels():
    """Translucent, transparent and out-of-range pixels as the page's ImageData holds them."""
    plain = np.random.default_rng(0).random((5, 7, 4)).astype(np.float32)
    plain[0, :3, 3] = 0.0                         # transparent: colour 0 whatever it was
    plain[1, :2] = [[1.5, -0.2, 0.5, 1.0], [0.2, 0.3, 0.4, 2.0]]   # clamped
    premultiplied = np.concatenate([plain[..., :3] * plain[..., 3:], plain[..., 3:]], axis=-1)
    data = rgba8(premultiplied)
    assert len(data) == 5 * 7 * 4
    got = np.frombuffer(data, np.uint8).reshape(5, 7, 4)
    np.testing.assert_array_equal(got, straight_rgba8(premultiplied))
    with pytest.raises(ValueError, match="shape"):
        rgba8(np.zeros((2, 3), np.float32))


def test_info_offers_every_filter_of_the_lattice_and_the_reference(viewer):
    info = viewer.info()
    assert [f["name"] for f in info["filters"]] == [
        *bcl.filters.registry.filters_for("bcc"), "analytic"]
    cwb = next(f for f in info["filters"] if f["name"] == "cwb-cubic")
    assert [p["name"] for p in cwb["params"]] == ["lam"]
    assert info["value_range"] == list(viewer.value_range)
    assert info["modes"] == list(core.MODES)


def test_each_session_has_its_own_camera(viewer):
    a, b = viewer.session(), viewer.session()
    send(a, type="orbit", dx=20, dy=0)
    assert a.state.orbit.azimuth == 20 and b.state.orbit.azimuth == 30


def test_newest_request_wins(viewer):
    s = viewer.session()
    for i in range(50):
        send(s, type="set", iso=0.2 + 0.01 * i, id=i)
    request = s.take()
    assert (request.id, request.state.iso, request.preview) == (49, pytest.approx(0.69), False)
    assert s.take() is None


def test_moves_ask_for_previews_and_render_for_the_full_frame(viewer):
    viewer.budget.costs.clear()   # no preview measured yet
    s = viewer.session()
    send(s, type="orbit", dx=3, dy=4)
    send(s, type="zoom", delta=10)
    r = s.take()
    assert r.preview and r.size == (512 // UNMEASURED[0],) * 2
    send(s, type="render")
    assert s.take().size == (512, 512)


@pytest.mark.parametrize("msg", [
    {"type": "set", "filter": "cc-trilinear"},         # the other lattice's
    {"type": "set", "filter": "nope"},
    {"type": "set", "filter": "cwb-cubic", "params": {"lam": 2}},
    {"type": "set", "params": {"lam": 0.5}},           # box-linear has no lam
    {"type": "set", "filter": "analytic", "params": {"lam": 0.5}},
    {"type": "set", "iso": 5},                         # outside the data range
    {"type": "set", "step": 1e-6},                     # too many steps
    {"type": "set", "mode": "mip", "step": 3.5e-5, "size": [1024, 1024]},   # below 1/64 h
    {"type": "set", "step": 0.0021, "size": [2048, 2048]},   # 6.9e9 samples: over 2e9
    {"type": "set", "step": 0.0021, "size": [1024, 1024], "panes": ["box-linear"] * 2},
    {"type": "set", "mode": "volume"},                 # not a mode
    {"type": "set", "tf": "rainbow"},                  # not a preset
    {"type": "set", "panes": ["box-linear"] * 3},      # 2 or 4
    {"type": "set", "panes": ["box-linear", "cc-trilinear"]},
    {"type": "set", "panes": ["box-linear", "cwb-cubic:lam=9"]},
])
def test_requests_this_volume_cannot_serve_are_refused_and_change_nothing(viewer, msg):
    s = viewer.session()
    before = s.state
    with pytest.raises(BadMessage):
        send(s, **msg)
    assert s.state == before and s.pending is None


def test_filter_parameters_reach_the_renderer(viewer):
    s = viewer.session()
    send(s, type="set", filter="cwb-cubic", params={"lam": 0.25})
    assert s.state.spec == "cwb-cubic:lam=0.25"
    send(s, type="set", filter="box-linear")
    assert s.state.params == ()


def _frame_pixels(frame):
    (n,) = struct.unpack(">I", frame.message()[:4])
    header = json.loads(frame.message()[4:4 + n])
    assert header == frame.header
    return rgba8_pixels(frame.message()[4 + n:], header)


def test_frames_are_bcl_render_with_the_same_camera(viewer):
    s = viewer.session()
    send(s, type="set", filter="dc-linear", iso=0.4, size=[48, 40])
    send(s, type="orbit", dx=-30, dy=12)
    send(s, type="render", id=3)
    frame = viewer.render(s.take())
    assert frame.header["id"] == 3 and (frame.header["width"], frame.header["height"]) == (48, 40)
    camera = bcl.Camera.orbit((0, 0, 0), 45.0, 26.0, s.state.orbit.distance)
    want = bcl.render(viewer.volume, "dc-linear", 0.4, camera, (48, 40))
    got = _frame_pixels(frame)
    assert (want[..., 3] > 0).mean() > 0.2       # the surface is in view
    np.testing.assert_array_equal(got, straight_rgba8(want))


def test_jpeg_is_the_premultiplied_colour_over_black():
    """A JPEG frame decodes (Pillow) to the frame's colour over black, clamped, within JPEG's
    loss at quality 85 (PSNR >= 35 dB on a smooth image); names outside the encodings are
    refused naming them."""
    y, x = np.mgrid[0:40, 0:48] / 48.0
    alpha = np.clip(1.2 - x - y, 0, 1)
    colour = np.stack([x, y, 0.5 + 0.5 * x * y], axis=-1)
    frame = np.concatenate([colour * alpha[..., None], alpha[..., None]], -1).astype(np.float32)
    frame[0, 0, :3] = [1.5, -0.2, 0.3]   # out of range: clamped
    got = jpeg_pixels(jpeg(frame), {"encoding": "jpeg", "width": 48, "height": 40})
    assert psnr8(got, over_black8(frame)) >= 35
    with pytest.raises(ValueError, match="rgba8, jpeg.*got 'png'"):
        check_encoding("png")


def test_jpeg_frames_are_bcl_render_over_black(viewer):
    """A session whose transport asks for JPEG (a client across a network) gets bcl.render's
    colour over black, as the header says."""
    s = viewer.session()
    s.encoding = "jpeg"
    send(s, type="set", filter="dc-linear", iso=0.4, size=[48, 40])
    frame = viewer.render(s.take())
    (n,) = struct.unpack(">I", frame.message()[:4])
    want = bcl.render(viewer.volume, "dc-linear", 0.4, bcl.Camera.framing(viewer.volume.bounds),
                      (48, 40))
    got = jpeg_pixels(frame.message()[4 + n:], frame.header)
    assert (want[..., 3] > 0).mean() > 0.2
    assert psnr8(got, over_black8(want)) >= 30   # a rendered surface: edges cost JPEG more


def test_renderer_cache_is_bounded(viewer):
    for name in viewer.filters[: core.RENDERER_CACHE + 2]:
        viewer.renderer(name)
    assert len(viewer._renderers) == core.RENDERER_CACHE


def _checked_frame(viewer, want, size=(40, 32), **msg):
    """The session's full frame at `size` after `set` msg, against `want` (a premultiplied
    bcl.render frame). The bytes are want's straight colour c and alpha a in 8 bits, so the
    premultiplied colour c a is within |dc| a + c |da| <= 1 level, alpha within half."""
    s = viewer.session()
    send(s, type="set", size=list(size), **msg)
    frame = viewer.render(s.take())
    np.testing.assert_array_equal(_frame_pixels(frame), straight_rgba8(want))
    got = _frame_pixels(frame) / 255.0
    assert np.abs(got[..., 3] - want[..., 3]).max() <= 0.5 / 255 + 1e-6
    assert np.abs(got[..., :3] * got[..., 3:] - want[..., :3]).max() <= 1 / 255 + 1e-6
    return frame


# the last: a setting the viewer names nowhere, set as its declaration allows
@pytest.mark.parametrize("mode, preset, window, declared", [
    ("dvr", "viridis band", None, {}), ("mip", "hot linear", None, {}),
    ("mip", None, [0.6, 0.5], {}), ("dvr", "viridis band", None, {"termination_opacity": 0.3}),
    ("iso", None, None, {"refine_steps": 1, "gradient_delta": 0.3})])
def test_each_mode_renders_what_bcl_render_does_with_the_same_settings(viewer, mode, preset,
                                                                       window, declared):
    # the percentile presets span the 0.5th to 99.5th percentile of a (numpy's, here)
    lo, hi = np.percentile(viewer.volume.a, (0.5, 99.5))
    p = PRESETS[preset] if preset else None
    settings = {"window": tuple(window)} if window else {} if mode == "iso" else {
        "tf": bcl.TransferFunction.from_colormap(
            p.colormap, [(lo + f * (hi - lo), a) for f, a in p.opacity], (lo, hi))}
    want = bcl.render(viewer.volume, "box-linear", camera=bcl.Camera.framing(
        viewer.volume.bounds), size=(40, 32), mode=mode, **settings, **declared)
    assert want[..., 3].max() > 0.2
    msg = {"mode": mode, **({"window": window} if mode == "mip" else {}),
           **({"tf": preset} if preset else {}), **declared}
    frame = _checked_frame(viewer, want, **msg)
    assert frame.header["state"]["mode"] == mode


@FULL   # the second tier: tests/rendering/test_curvature.py's program, built there
def test_curvature_shading_renders_and_replays_as_bcl_render_does(tmp_path, device):
    """iso's shading 'curvature' from the viewer: Renderer.frame's frame (bspline-cubic on
    buffers, the curvature render test's program: none new), and its snapshot replayed by
    `bcl render --camera` pixel for pixel."""
    from bcl.cli import main
    from bcl.viewer.snapshot import write_snapshot
    from support.png import decode_png

    bcl.save(bcl.datasets.marschner_lobb(16), tmp_path / "ml.bcc.zarr")
    vol = bcl.load(tmp_path / "ml.bcc.zarr")
    viewer = Viewer(vol, label="ML 16", device=device, storage="buffer")
    settings = dict(shading="curvature", curvature_scale=0.3, curvature_lines=True)
    want = bcl.Renderer(vol, "bspline-cubic", device=device, storage="buffer").frame(
        bcl.Camera.framing(vol.bounds), (32, 32), **settings)   # bcl.render has no lines
    hit = want[..., 3] > 0
    assert hit.mean() > 0.2 and np.ptp(want[hit][:, :3], axis=1).max() > 0.2   # not grey
    frame = _checked_frame(viewer, want, size=(32, 32), filter="bspline-cubic", **settings)
    assert frame.header["state"]["shading"] == "curvature"

    s = viewer.session()
    send(s, type="set", size=[32, 32], filter="bspline-cubic", **settings)
    send(s, type="orbit", dx=25, dy=-9)
    image, meta = write_snapshot(viewer, s.state, tmp_path / "view.png")
    assert json.loads(meta.read_text())["shading"] == "curvature"
    out = tmp_path / "again.png"
    assert main(["render", str(tmp_path / "ml.bcc.zarr"), "--camera", str(meta), "--storage",
                 "buffer", "--device", device.name, "--out", str(out)]) == 0
    np.testing.assert_array_equal(decode_png(out.read_bytes()), decode_png(image.read_bytes()))


def test_panes_tile_the_filters_and_measure_psnr_against_the_analytic_frame(viewer):
    names = ["box-linear", "dc-linear", "analytic", "bspline-linear"]
    camera = bcl.Camera.framing(viewer.volume.bounds)
    frames = {n: bcl.render(viewer.volume, n, 0.5, camera, (20, 16)) for n in names}
    f = [frames[n] for n in names]
    want = np.concatenate([np.concatenate(f[:2], axis=1), np.concatenate(f[2:], axis=1)])
    header = _checked_frame(viewer, want, panes=names).header
    panes = header["panes"]
    # the frame's render time is its panes' (tiling aside), the analytic reference apart
    assert header["reference_ms"] > 0
    assert header["render_ms"] >= sum(p["render_ms"] for p in panes)
    assert [(p["filter"], p["x"], p["y"]) for p in panes] == [
        (names[0], 0, 0), (names[1], 20, 0), (names[2], 0, 16), (names[3], 20, 16)]
    for p in panes:
        if p["filter"] == "analytic":
            assert p["psnr_db"] is None    # the reference itself
            continue
        # independent: numpy's PSNR of the (premultiplied) colour over black, peak 1
        img, ref = (f[..., :3] for f in (frames[p["filter"]], frames["analytic"]))
        mse = np.mean((img.astype(np.float64) - ref) ** 2)
        assert p["psnr_db"] == pytest.approx(10 * np.log10(1 / mse), rel=1e-6)


def _oriented(space):
    """A small volume recorded in scanner space `space` (None: no orientation)."""
    rng = np.random.default_rng(3)
    vol = bcl.BCCVolume(rng.random((6, 7, 8), np.float32), rng.random((6, 7, 8), np.float32),
                        spacing=(1.0, 0.8, 1.2), origin=(-3, 2, 1))
    vol.space = space
    return vol


def _angle(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    cos = np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b))
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


@pytest.mark.parametrize("space", ["LPS", "RAS"])
def test_a_view_message_sets_the_camera_of_camera_named(space):
    """Each named view's orbit camera looks the way bcl.Camera.named does (direction and the
    image's up; superior and inferior one degree off the pole, where the orbit stops), at the
    same target and distance."""
    vol = _oriented(space)
    viewer = Viewer(vol, label="oriented")
    assert viewer.info()["views"] == list(VIEWS)
    session = viewer.session()
    send(session, type="set", size=[64, 48])
    for name in VIEWS:
        send(session, type="view", name=name)
        got = session.state.orbit.camera()
        want = bcl.Camera.named(vol, name, fov=got.fov, aspect=64 / 48)
        tolerance = 1.0 + 1e-6 if name in ("superior", "inferior") else 1e-6
        (gf, _, gu), (wf, _, wu) = got.basis(), want.basis()
        assert _angle(gf, wf) <= tolerance, name
        assert _angle(gu, wu) <= tolerance, name
        np.testing.assert_allclose(got.target, want.target, atol=1e-9)
        np.testing.assert_allclose(np.linalg.norm(np.subtract(got.eye, got.target)),
                                   np.linalg.norm(np.subtract(want.eye, want.target)))
        assert session.take().preview is False


@pytest.mark.parametrize("space", [None, "unknown"])
def test_views_are_refused_without_an_lps_or_ras_space(space):
    viewer = Viewer(_oriented(space), label="plain")
    info = viewer.info()
    assert info["views"] == [] and "anatomical sides are unknown" in info["views_unavailable"]
    session = viewer.session()
    before = session.state
    with pytest.raises(BadMessage, match="anatomical sides are unknown"):
        send(session, type="view", name="anterior")
    assert session.state == before


def _tf_spec(viewer):
    """A transfer function file over the volume's data range, in from_dict's colormap form."""
    lo, hi = viewer.value_range
    return {"colormap": "viridis", "value_range": [lo, hi],
            "opacity": [[lo, 0.0], [lo + 0.4 * (hi - lo), 0.0], [hi, 0.8]]}


def test_a_loaded_transfer_function_renders_saves_and_snapshots_as_bcl_does(viewer, tmp_path):
    from bcl.viewer.snapshot import read_camera, write_snapshot

    spec = _tf_spec(viewer)
    tf = bcl.TransferFunction.from_dict(spec)
    s = viewer.session()
    send(s, type="set", size=[40, 32], mode="dvr")
    send(s, type="load_tf", text=json.dumps(spec, indent=1))
    frame = viewer.render(s.take())
    want = bcl.render(viewer.volume, "box-linear", camera=bcl.Camera.framing(
        viewer.volume.bounds), size=(40, 32), mode="dvr", tf=tf)
    assert want[..., 3].max() > 0.2 and frame.header["state"]["tf_loaded"] is True
    np.testing.assert_array_equal(_frame_pixels(frame), straight_rgba8(want))
    # save: the text TransferFunction.save writes, and no frame asked for
    answer = s.handle(parse(json.dumps({"type": "save_tf", "id": 9})))
    tf.save(tmp_path / "tf.json")
    assert answer["type"] == "tf" and answer["id"] == 9 and s.take() is None
    assert answer["json"] == (tmp_path / "tf.json").read_text()
    # a snapshot's camera file holds it, so bcl render --camera reproduces the frame
    _, meta = write_snapshot(viewer, s.state, tmp_path / "view.png")
    replay = read_camera(meta)
    np.testing.assert_array_equal(replay["settings"]["tf"].table, tf.table)
    # a preset replaces it
    send(s, type="set", tf="gray ramp")
    assert s.state.tf_loaded is None
    saved = json.loads(s.handle(parse('{"type": "save_tf"}'))["json"])
    np.testing.assert_array_equal(bcl.TransferFunction.from_dict(saved).table,
                                  viewer.transfer(s.state).table)


@pytest.fixture(scope="module")
def pyramid_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("pyramid") / "ml.bcc.zarr"
    bcl.save(bcl.datasets.marschner_lobb(16), path, levels=2)
    return path


def test_previews_over_the_budget_use_the_coarser_level_and_full_frames_the_file(
        pyramid_file):
    """While dragging, a reduced preview renders level 1 (what bcl.render gives on
    bcl.load(path, level=1), at its own default step: half its spacing); the full frame
    after it renders level 0 at level 0's."""
    full, coarse = bcl.load(pyramid_file), bcl.load(pyramid_file, level=1)
    viewer = Viewer(full, label="pyramid", coarse=coarse)
    s = viewer.session()
    send(s, type="set", filter="box-linear", iso=0.4, size=[64, 48])
    viewer.render(s.take())
    viewer.budget.costs.clear()                 # (the full frame was measured)
    send(s, type="orbit", dx=10, dy=4)          # unmeasured: a reduced preview
    request = s.take()
    assert request.preview and request.divisor > 1 and request.level == 1
    frame = viewer.render(request)
    camera = s.state.orbit.camera()
    assert frame.header["level"] == 1 and frame.header["step"] == 0.5 * min(coarse.spacing)
    want = bcl.render(coarse, "box-linear", 0.4, camera, request.size)
    assert (want[..., 3] > 0).mean() > 0.1
    np.testing.assert_array_equal(_frame_pixels(frame), straight_rgba8(want))
    send(s, type="render")
    while (request := s.take()).preview:        # refinements, if any, then the full frame
        assert request.level == 1
    frame = viewer.render(request)
    assert frame.header["level"] == 0 and frame.header["step"] == 0.5 * min(full.spacing)
    want = bcl.render(full, "box-linear", 0.4, camera, (64, 48))
    np.testing.assert_array_equal(_frame_pixels(frame), straight_rgba8(want))


def test_the_refinements_after_a_slow_gesture_render_the_coarser_level(pyramid_file):
    """Release after previews the budget found slow: the frames at 1/4 and 1/2 of each side
    render level 1 (bcl.render on bcl.load(path, level=1) at their size), the full frame
    level 0."""
    full, coarse = bcl.load(pyramid_file), bcl.load(pyramid_file, level=1)
    viewer = Viewer(full, label="pyramid", coarse=coarse)
    s = viewer.session()
    send(s, type="set", filter="box-linear", iso=0.4, size=[64, 64])
    viewer.render(s.take())
    viewer.budget.costs.clear()
    viewer.budget.full.clear()   # that frame's own time (slow only where it compiled)
    for _ in range(5):   # measured slow: the full frame is over the budget
        viewer.budget.record(render_ms=2000.0, rays=64 * 64, step_multiple=1, full=True)
    send(s, type="orbit", dx=10, dy=4)
    s.take()   # the cheapest preview: 1/8 of each side, so both refinements are sharper
    send(s, type="render")
    chain = [s.take() for _ in range(3)]
    assert [(r.size, r.level, r.preview) for r in chain] == [
        ((16, 16), 1, True), ((32, 32), 1, True), ((64, 64), 0, False)]
    camera = s.state.orbit.camera()
    for request, volume in zip(chain, (coarse, coarse, full)):
        frame = viewer.render(request)
        assert frame.header["level"] == request.level
        want = bcl.render(volume, "box-linear", 0.4, camera, request.size)
        np.testing.assert_array_equal(_frame_pixels(frame), straight_rgba8(want))


def test_a_preview_the_budget_takes_at_full_size_stays_on_level_0(pyramid_file):
    viewer = Viewer(bcl.load(pyramid_file), label="pyramid",
                    coarse=bcl.load(pyramid_file, level=1))
    viewer.budget.record(1e-6, 10**6, 1)   # measured: full size fits the budget
    s = viewer.session()
    send(s, type="orbit", dx=10, dy=4)
    request = s.take()
    assert (request.divisor, request.level) == (1, 0)
    # without a coarser level a reduced preview stays on level 0
    plain = Viewer(bcl.load(pyramid_file), label="no pyramid").session()
    send(plain, type="orbit", dx=10, dy=4)
    request = plain.take()
    assert request.divisor > 1 and request.level == 0


def test_bcl_view_reads_the_next_level_of_a_pyramid_file(pyramid_file, tmp_path):
    from bcl.cli import view
    from bcl.cli.main import parser

    def coarse(*argv):
        args = parser().parse_args(["view", *argv])
        return view.read_coarse(args, view.read_volume(args)[0])

    got = coarse(str(pyramid_file))
    np.testing.assert_allclose(got.spacing, 2 * np.asarray(bcl.load(pyramid_file).spacing))
    assert coarse(str(pyramid_file), "--level", "1") is None
    bcl.save(bcl.datasets.marschner_lobb(16), tmp_path / "one.bcc.zarr")
    assert coarse(str(tmp_path / "one.bcc.zarr")) is None

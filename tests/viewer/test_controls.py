"""The viewer's setting controls come from the modes' declarations: every declared setting is
offered (name, kind, range, default, modes) with no edit of the viewer, a `set` message of
it is checked by its declaration, it reaches the state and the renderer's keywords, and
snapshots carry it. No frame is rendered here (no program build)."""
import dataclasses
import json
from dataclasses import replace

import numpy as np
import pytest

import bcl
from bcl.rendering import modes as rendering_modes
from bcl.rendering.settings import Choice, Flag, Lighting, Number, Setting, Transfer, Window
from bcl.viewer.core import Viewer
from bcl.viewer.messages import BadMessage, parse
from bcl.viewer.snapshot import _checked, camera_json

KINDS = {Number: "number", Flag: "flag", Window: "window", Transfer: "transfer",
         Lighting: "lighting", Choice: "choice"}


@pytest.fixture(scope="module")
def viewer():
    return Viewer(bcl.datasets.marschner_lobb(8), label="ML 8")


def send(session, **msg):
    session.handle(parse(json.dumps(msg)))


def distinct_lightings(mode, name, candidates):
    """The JSON values of lighting `name` that give mode `mode` distinct frame settings
    (checked with the defaults filled in, as Renderer.frame does), the first of each
    (true before false: false is iso's default, Blinn-Phong)."""
    vol = bcl.datasets.marschner_lobb(4)
    seen, out = [], []
    for value in candidates:
        given = bcl.Shading() if value is True else None if value is False else value
        try:
            got = rendering_modes.check_settings(mode, {name: given}, vol)[name]
        except ValueError:
            continue
        if got not in seen:
            seen.append(got)
            out.append(value)
    return out


def test_every_declared_setting_is_offered_as_declared(viewer):
    """Brute force over the modes: each (setting, mode) pair is offered in that mode, with
    its declaration's kind and range and its default here; a lighting with the values that
    make distinct frames (iso: Blinn-Phong or curvature, never off; dvr: off or on)."""
    vol, stats = viewer.volume, viewer.volume.statistics
    offered = {c["name"]: c for c in viewer.info()["settings"]}
    styles = {v for m in rendering_modes.MODES.values() for s in m.settings
              if isinstance(s, Lighting) for v in s.styles}
    seen, first = set(), {}
    for mode in rendering_modes.MODES.values():
        for s in mode.settings:
            c = offered[s.name]
            seen.add(s.name)
            first.setdefault(s.name, s)   # the entry's words: its first mode's declaration
            assert mode.name in c["modes"] and c["kind"] == KINDS[type(s)]
            assert c["summary"] and c["range"] == first[s.name].range
            default = c["default"][mode.name]
            if isinstance(s, Transfer):     # the preset the viewer starts on
                assert default == viewer.default_state().tf
            elif isinstance(s, Window):
                assert default == pytest.approx(list(stats.window))
            elif isinstance(s, Lighting):
                assert default is (s.default is not None)
                assert set(c["values"][mode.name]) == set(distinct_lightings(
                    mode.name, s.name, [True, False, *sorted(styles)]))
            elif s.from_volume is not None:
                assert default == pytest.approx(s.from_volume(vol))
            else:
                assert default == s.default
    assert seen == set(offered)
    assert offered["shading"]["values"] == {"iso": [True, "curvature"], "dvr": [False, True]}
    for name in ("curvature_scale", "curvature_lines"):   # shown under curvature only
        assert offered[name]["shown_when"] == {"shading": "curvature"}
    assert offered["iso"]["shown_when"] is None
    # the gradient: a select of its choices in each mode that shades, shown under Blinn-Phong
    assert (offered["gradient"]["modes"], offered["gradient"]["choices"]) == (
        [m.name for m in rendering_modes.MODES.values() if m.shades], ["analytic", "central"])
    assert offered["gradient"]["shown_when"] == {"shading": True}
    iso = offered["iso"]   # iso shows nothing outside the data: its slider spans the data
    both = np.concatenate([vol.a.ravel(), vol.b.ravel()])   # both cosets' samples
    assert iso["slider"] == pytest.approx([both.min(), both.max()], rel=1e-6)
    assert offered["refine_steps"]["slider"] == [0, 64] and offered["step"]["slider"] is None


@dataclasses.dataclass(frozen=True)
class Choice(Setting):
    """A kind the viewer does not know: one of its `choices` (offered with them, as its
    declaration's JSON has them; sent as JSON, checked here)."""

    choices: tuple[str, ...] = ()

    @property
    def range(self) -> str:
        return " or ".join(map(repr, self.choices))

    def check(self, value):
        if value not in self.choices:
            raise self.refuse(value)
        return value


@pytest.fixture
def declared(monkeypatch):
    """Mode dvr with two settings declared only here, as a developer would add them."""
    knob = Number("test_knob", "a test-only knob", default=2, low=0, high=4, whole=True)
    choice = Choice("test_choice", "a test-only choice", default="near",
                    choices=("near", "far"))
    dvr = rendering_modes.MODES["dvr"]
    monkeypatch.setitem(rendering_modes.MODES, "dvr",
                        replace(dvr, settings=(*dvr.settings, knob, choice)))
    for s in (knob, choice):
        monkeypatch.setitem(rendering_modes.OWNERS, s.name, ("dvr",))
    return knob, choice


def test_a_setting_declared_in_a_mode_appears_in_the_viewer(viewer, declared):
    by_name = {c["name"]: c for c in viewer.info()["settings"]}
    knob, choice = by_name["test_knob"], by_name["test_choice"]
    assert (knob["kind"], knob["range"], knob["modes"], knob["default"], knob["slider"]) == (
        "number", "a whole number in [0, 4]", ["dvr"], {"dvr": 2}, [0, 4])
    assert (knob["low"], knob["high"], knob["whole"], knob["label"]) == (0, 4, True, "test knob")
    assert (choice["kind"], choice["range"], choice["default"], choice["choices"]) == (
        "choice", "'near' or 'far'", {"dvr": "near"}, ["near", "far"])

    s = viewer.session()
    send(s, type="set", mode="dvr", test_knob=3, test_choice="far")
    assert (s.state.to_json()["test_knob"], s.state.to_json()["test_choice"]) == (3, "far")
    assert viewer.settings(s.state)["test_knob"] == 3        # Renderer.frame's keywords
    with pytest.raises(BadMessage, match=r"test_knob must be a whole number in \[0, 4\]"):
        send(s, type="set", test_knob=5)
    with pytest.raises(BadMessage, match="test_choice must be 'near' or 'far'"):
        send(s, type="set", test_choice="up")
    send(s, type="set", test_knob=None)                       # null: the default again
    assert "test_knob" not in s.state.to_json()
    send(s, type="set", mode="iso")                          # iso has neither
    assert "test_choice" not in viewer.settings(s.state)


def test_the_other_settings_reach_the_renderer_and_the_snapshot(viewer):
    """Settings the viewer names nowhere (refine, refine_steps, gradient_delta; dvr's
    termination_opacity, preintegrated, shading): set by message, given to Renderer.frame,
    written into the camera file and read back as bcl render --camera takes them."""
    s = viewer.session()
    send(s, type="set", refine=False, refine_steps=3, gradient_delta=0.25)
    assert viewer.settings(s.state) == {"refine": False, "refine_steps": 3,
                                        "gradient_delta": 0.25, "iso": s.state.iso}
    send(s, type="set", mode="dvr", termination_opacity=0.5, preintegrated=True, shading=True)
    got = viewer.settings(s.state)
    assert (got["termination_opacity"], got["preintegrated"], got["shading"]) == (
        0.5, True, bcl.Shading())
    spec = json.loads(json.dumps(camera_json(s.state, viewer)))
    assert (spec["shading"], spec["preintegrated"], spec["termination_opacity"]) == (True, True,
                                                                                      0.5)
    replay = _checked(spec)["settings"]
    assert {k: replay[k] for k in ("shading", "preintegrated", "termination_opacity",
                                   "gradient_delta")} == {
        "shading": bcl.Shading(), "preintegrated": True, "termination_opacity": 0.5,
        "gradient_delta": 0.25}
    send(s, type="set", shading=False)                       # off: dvr's default, unshaded
    assert "shading" not in viewer.settings(s.state)


@pytest.mark.parametrize("msg, words", [
    ({"refine": 1}, "refine must be True or False"),
    ({"refine_steps": 2.5}, "refine_steps must be a whole number in [0, 64]"),
    ({"termination_opacity": 0}, "termination_opacity must be a number in (0, 1]"),
    ({"shading": "yes"}, "shading must be true (Blinn-Phong), false (the mode's default) or "
                         "'curvature', got 'yes'"),
    ({"shading": 1}, "shading must be true (Blinn-Phong)"),
    ({"gradient": "sobel"}, "gradient must be one of 'analytic', 'central', got 'sobel'"),
    ({"shading": "curvature"}, "shading 'curvature' needs a filter with second derivatives; "
                               "filter 'box-linear' has none: use one of bspline-cubic"),
    ({"gradient_delta": -1}, "gradient_delta must be a positive length"),
    ({"tf": ["gray ramp"]}, "tf must be a short string"),
    ({"tf": "sepia"}, "unknown transfer function preset 'sepia'"),
])
def test_a_bad_value_of_a_declared_setting_is_refused_naming_it(viewer, msg, words):
    s = viewer.session()
    before = s.state
    with pytest.raises(BadMessage) as err:
        send(s, type="set", **msg)
    assert words in str(err.value) and "\n" not in str(err.value)
    assert s.state == before


def test_curvature_shading_is_set_refused_and_snapshotted_as_declared(viewer):
    """iso's shading 'curvature' by message: with a filter that has second derivatives it
    reaches Renderer.frame's keywords and the camera file, read back as bcl render --camera
    takes it; with one that has none (the default, a switch to one, a pane of one)
    it is refused with the renderer's words and the state stays; dvr refuses it, and a
    switch to dvr leaves it (dvr unshaded), keeping curvature_scale for iso."""
    cubic = [n for n in viewer.filters if n != "analytic" and bcl.FILTERS[n].derivatives >= 2]
    linear = [n for n in viewer.filters if n != "analytic" and bcl.FILTERS[n].derivatives < 2]
    s = viewer.session()
    assert s.state.filter in linear
    needs = (f"shading 'curvature' needs a filter with second derivatives; filter "
             f"'{s.state.filter}' has none: use one of {', '.join(cubic)}")
    before = s.state
    with pytest.raises(BadMessage) as err:
        send(s, type="set", shading="curvature")            # box-linear, the default
    assert str(err.value) == needs and s.state == before

    send(s, type="set", filter=cubic[0], shading="curvature", curvature_scale=0.3,
         curvature_lines=True, gradient="analytic")
    assert viewer.settings(s.state) == {"shading": "curvature", "curvature_scale": 0.3,
                                        "curvature_lines": True, "gradient": "analytic",
                                        "iso": s.state.iso}
    assert s.state.to_json()["shading"] == "curvature"
    spec = json.loads(json.dumps(camera_json(s.state, viewer)))
    assert (spec["filter"], spec["shading"], spec["curvature_scale"]) == (cubic[0], "curvature",
                                                                          0.3)
    replay = _checked(spec)["settings"]
    assert {k: replay[k] for k in ("shading", "curvature_scale", "curvature_lines",
                                   "gradient")} == {
        "shading": "curvature", "curvature_scale": 0.3, "curvature_lines": True,
        "gradient": "analytic"}

    held = s.state
    for msg in ({"filter": linear[-1]}, {"panes": [cubic[0], linear[-1]]},
                {"gradient": "central"}):
        with pytest.raises(BadMessage, match="shading 'curvature'"):
            send(s, type="set", **msg)
        assert s.state == held, msg
    with pytest.raises(BadMessage, match=r"shading must be true \(Blinn-Phong\), false \(the "
                                         r"mode's default\), got 'curvature'"):
        _checked({"camera": spec["camera"], "mode": "dvr", "shading": "curvature"})

    send(s, type="set", mode="dvr")                          # dvr: unshaded, its default
    assert "shading" not in viewer.settings(s.state)
    with pytest.raises(BadMessage, match="shading must be a bcl.Shading, not str"):
        send(s, type="set", shading="curvature")
    send(s, type="set", shading=True, gradient="analytic")  # dvr's Blinn-Phong, exact gradient
    got = viewer.settings(s.state)
    assert (got["shading"], got["gradient"]) == (bcl.Shading(), "analytic")
    assert _checked(json.loads(json.dumps(camera_json(s.state, viewer))))["settings"][
        "gradient"] == "analytic"
    send(s, type="set", mode="iso")                          # Blinn-Phong: dvr's on
    assert viewer.settings(s.state)["shading"] == bcl.Shading()
    assert viewer.settings(s.state)["curvature_scale"] == 0.3


def test_panes_under_curvature_shading_have_no_analytic_reference(viewer):
    """The analytic signal has no second derivatives: beside panes shaded by curvature it is
    not rendered as the reference (no PSNR), and as a pane it is refused."""
    s = viewer.session()
    send(s, type="set", filter="bspline-cubic", shading="curvature",
         panes=["bspline-cubic", "cwb-cubic"])
    assert viewer.analytic and not viewer.renders(s.state, "analytic")
    assert viewer.renders(s.state, "cwb-cubic")
    with pytest.raises(BadMessage, match="filter 'analytic' has none"):
        send(s, type="set", panes=["bspline-cubic", "analytic"])

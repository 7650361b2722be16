"""A mode owns its settings: each declared once (bcl/rendering/modes.py), and the Python API,
`bcl render`'s options, the viewer's messages and the view struct all follow from it. The
cases are made from the declarations, so a new mode or setting is tested by being declared."""
import numpy as np
import pytest

import bcl
from bcl.rendering.modes import MODES, OWNERS, check_settings
from bcl.rendering.settings import (
    Choice,
    Flag,
    Lighting,
    Number,
    SettingTypeError,
    Transfer,
    Window,
)
from bcl.rendering.view import VIEW_DTYPE, view_struct

SETTINGS = [(mode, s) for mode in MODES.values() for s in mode.settings]
IDS = [f"{m.name}-{s.name}" for m, s in SETTINGS]


def wrong_type(setting):
    """A value of a type the setting never takes."""
    return {Number: "0.5", Flag: 1, Window: "0.5,1", Transfer: {"colormap": "gray"},
            Lighting: (0.1, 0.2), Choice: 1}[type(setting)]


def out_of_range(setting):
    """Values of the right type beyond the declared range (none for a type without one)."""
    if isinstance(setting, Number):
        below = setting.low if setting.low_open else np.nextafter(setting.low, -np.inf)
        beyond = [below, np.nextafter(setting.high, np.inf), np.nan]
        return beyond + ([setting.low + 0.5] if setting.whole else [])
    if isinstance(setting, Window):
        return [(0.5, 0.0), (0.5, -1.0), (np.inf, 1.0), (0.5,)]
    if isinstance(setting, Transfer):
        return ["no such preset"]
    if isinstance(setting, Choice):
        return ["no such choice", setting.choices[0].upper()]
    return []


@pytest.mark.parametrize("mode, setting", SETTINGS, ids=IDS)
def test_every_setting_refuses_a_wrong_type_naming_itself_and_its_range(mode, setting):
    with pytest.raises(SettingTypeError) as err:
        check_settings(mode.name, {setting.name: wrong_type(setting)})
    assert isinstance(err.value, ValueError)   # what callers catching bad input catch
    assert str(err.value).startswith(setting.name)
    if isinstance(setting, Number):
        assert setting.range in str(err.value)


@pytest.mark.parametrize("mode, setting", SETTINGS, ids=IDS)
def test_every_setting_refuses_values_beyond_its_range(mode, setting):
    for value in out_of_range(setting):
        with pytest.raises(ValueError) as err:
            check_settings(mode.name, {setting.name: value})
        if not isinstance(setting, Transfer):   # an unknown preset: the presets listed
            assert str(err.value).startswith(setting.name)
        if isinstance(setting, Number):
            assert setting.range in str(err.value)


@pytest.mark.parametrize("mode, setting", SETTINGS, ids=IDS)
def test_every_default_is_a_value_its_check_takes(mode, setting):
    ml = bcl.datasets.marschner_lobb(8)
    default = setting.default_for(ml)
    if default is not None:
        assert setting.check(default) == default


@pytest.mark.parametrize("mode", MODES.values(), ids=list(MODES))
def test_unknown_and_other_modes_settings_are_named(mode):
    names = ", ".join(s.name for s in mode.settings)
    with pytest.raises(ValueError, match=f"unknown setting 'colour' of mode '{mode.name}'; "
                                         f"its settings: {names}$"):
        check_settings(mode.name, {"colour": 1})
    own = {s.name for s in mode.settings}
    for name, owners in OWNERS.items():
        if name not in own:
            other = MODES[owners[0]].setting(name)
            with pytest.raises(ValueError, match=f"{name} is a setting of mode.*'{owners[0]}'"
                                                 f".*not of mode '{mode.name}'"):
                check_settings(mode.name, {name: wrong_type(other)})
            # asking nothing of it (None, or its default there) is no error
            assert check_settings(mode.name, {name: None}) == {}
            if other.default is not None:
                assert check_settings(mode.name, {name: other.default}) == {}


def test_defaults_fill_every_setting_and_mip_takes_one_of_window_and_tf():
    ml = bcl.datasets.marschner_lobb(8)
    for mode in MODES.values():
        assert set(check_settings(mode.name, {}, ml)) == {s.name for s in mode.settings}
    assert check_settings("mip", {}, ml)["window"] == ml.statistics.window
    tf = bcl.preset("gray ramp", ml)
    assert check_settings("mip", {"tf": tf}, ml)["window"] is None
    with pytest.raises(ValueError, match="not both"):
        check_settings("mip", {"tf": tf, "window": (0.5, 1.0)})


def test_the_api_refuses_through_the_same_check(device):
    """bcl.render of a bad setting: the declaration's own message (programs the bad-setting
    tests of test_transfer.py build already)."""
    ml = bcl.datasets.marschner_lobb(8)
    step = MODES["iso"].setting("step")
    with pytest.raises(ValueError) as err:
        bcl.render(ml, size=(8, 8), device=device, step=-1.0)
    assert str(err.value) == f"step must be {step.range}, got -1.0"
    with pytest.raises(ValueError, match="unknown setting 'colour' of mode 'mip'"):
        bcl.Renderer(ml, mode="mip", device=device).frame(size=(8, 8), colour=1)


def test_the_view_struct_holds_each_setting_in_its_named_field():
    """The fields as the kernel reads them, computed here from the documented meaning."""
    ml = bcl.datasets.marschner_lobb(8)
    iso = check_settings("iso", {"iso": 0.3, "refine": False, "step": 0.25}, ml)
    view = view_struct(MODES["iso"], iso, ml)
    assert (view["iso"][0], view["step"][0], view["refine_steps"][0]) == (
        np.float32(0.3), np.float32(0.25), 0)
    mip = check_settings("mip", {"window": (0.6, 0.5)}, ml)
    view = view_struct(MODES["mip"], mip, ml)
    np.testing.assert_array_equal([view["window_low"][0], view["window_scale"][0]],
                                  np.float32([0.6 - 0.25, 1 / 0.5]))
    assert view["window_tf"][0] == 0 and view.dtype == VIEW_DTYPE


def test_the_cli_option_and_the_viewer_message_share_the_declaration(tmp_path, capsys):
    """--iso's, --window's, --step's and --gradient's help state the range the viewer's
    message check refuses with, and a CLI value beyond it is refused by the same check (one
    `bcl: error:` line)."""
    pytest.importorskip("bcl.viewer.messages")
    from bcl.cli.main import parser
    from bcl.viewer.messages import BadMessage, parse

    render = next(a for a in parser()._actions if a.dest == "command").choices["render"]
    helps = {a.option_strings[0]: a.help for a in render._actions if a.option_strings}
    for option, mode, name, bad in (("--iso", "iso", "iso", "1e39"),
                                    ("--window", "mip", "window", "[0.5, 0]"),
                                    ("--step", "iso", "step", "-1"),
                                    ("--gradient", "iso", "gradient", '"sobel"')):
        setting = MODES[mode].setting(name)
        assert setting.range in " ".join(helps[option].split())
        assert option in setting.options
        with pytest.raises(BadMessage) as err:
            parse(f'{{"type": "set", "{name}": {bad}}}')
        assert str(err.value).startswith(name)
    with pytest.raises(BadMessage) as err:
        parse('{"type": "set", "iso": 1e39}')
    assert MODES["iso"].setting("iso").range in str(err.value)
    assert bcl.cli.main(["render", "--size", "8x8", "--out", str(tmp_path / "f.png"),
                         "--mode", "mip", "--no-refine"]) == 2
    assert "--no-refine does not apply to --mode mip" in capsys.readouterr().err


def test_bcl_render_takes_every_setting_of_every_mode():
    """bcl.render passes each mode's settings on to Renderer.frame: a setting missing from
    its keywords could be given to a Renderer but not to the one-call API."""
    import inspect

    params = inspect.signature(bcl.render).parameters
    missing = [name for name in OWNERS if name not in params]
    assert not missing, f"bcl.render lacks {missing}"

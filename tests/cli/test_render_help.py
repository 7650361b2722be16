"""`bcl render --help` lists the modes and each one's settings from their declarations, so a
setting declared in a mode is listed with no edit of the CLI."""
from dataclasses import replace

import pytest

import bcl.cli
from bcl.rendering import modes as rendering_modes
from bcl.rendering.settings import Number


def render_help(capsys) -> str:
    with pytest.raises(SystemExit) as end:
        bcl.cli.main(["render", "--help"])
    assert end.value.code == 0
    return capsys.readouterr().out


def sections(text: str) -> dict[str, str]:
    """The epilog cut at its headers ('  every mode:', '  --mode NAME: ...'): header's first
    word(s) -> the text under it."""
    out, key = {}, None
    for line in text[text.index("\nsettings ("):].splitlines()[1:]:
        if line.startswith("  ") and not line.startswith("    "):
            key = "every" if line.strip() == "every mode:" else line.split(":")[0].split()[1]
            out[key] = ""
        elif key is not None and line.startswith("    "):
            out[key] += " " + line.strip()
    return out


def test_help_lists_each_mode_with_its_own_settings(capsys):
    listed = sections(render_help(capsys))
    modes = list(rendering_modes.MODES.values())
    every = set.intersection(*({s.name for s in m.settings} for m in modes))
    assert set(listed) == {"every", *rendering_modes.MODES}
    for name in every:
        assert f"{name} (" in listed["every"]
    for mode in modes:
        for s in mode.settings:
            where = listed["every"] if s.name in every else listed[mode.name]
            # the options that set it, or Python only, then its summary's first words
            head = f"{s.name} ({', '.join(s.options) or 'Python only'}): {s.summary[:20]}"
            assert head in where, (mode.name, s.name)
        others = {s.name for m in modes if m is not mode for s in m.settings} - {
            s.name for s in mode.settings}
        assert not any(f" {n} (" in f" {listed[mode.name]}" for n in others), mode.name


def test_a_setting_declared_in_a_mode_is_listed(capsys, monkeypatch):
    knob = Number("test_knob", "a test-only knob", default=2, low=0, high=4, whole=True)
    mip = rendering_modes.MODES["mip"]
    monkeypatch.setitem(rendering_modes.MODES, "mip", replace(mip, settings=(*mip.settings, knob)))
    listed = sections(render_help(capsys))
    assert "test_knob (Python only): a test-only knob; a whole number in [0, 4]" in listed["mip"]
    assert "test_knob" not in listed["iso"] + listed["dvr"] + listed["every"]

"""Transfer functions: the table, its three sources, and bad input for the modes."""
import json

import matplotlib
import numpy as np
import pytest

import bcl
from bcl.rendering.transfer import TransferFunction


def test_from_colormap_takes_matplotlib_colours_and_interpolates_the_opacity():
    tf = TransferFunction.from_colormap("bone", [(10, 0.0), (20, 0.5), (40, 1.0)], samples=5)
    assert tf.value_range == (10.0, 40.0) and len(tf) == 5
    want = matplotlib.colormaps["bone"](np.linspace(0, 1, 5))[:, :3]
    np.testing.assert_allclose(tf.table[:, :3], want, atol=1e-7)
    # entries at 10, 17.5, 25, 32.5, 40
    np.testing.assert_allclose(tf.table[:, 3], [0, 0.375, 0.625, 0.8125, 1], atol=1e-7)
    # a wider range: the colormap spans it, the opacity is constant beyond its points
    wide = TransferFunction.from_colormap("gray", [(1, 0.2), (2, 0.4)], value_range=(0, 3),
                                          samples=4)
    np.testing.assert_allclose(wide.table[:, 3], [0.2, 0.2, 0.4, 0.4], atol=1e-7)


def test_lookup_is_linear_and_clamped():
    tf = TransferFunction([[0, 0, 0, 0], [1, 0.5, 0, 1]], (2.0, 4.0))
    np.testing.assert_allclose(tf([1.0, 2.0, 3.0, 4.0, 9.0])[:, [0, 1, 3]],
                               [[0, 0, 0], [0, 0, 0], [0.5, 0.25, 0.5], [1, 0.5, 1], [1, 0.5, 1]])


def test_preintegrated_table_of_constant_segments_is_the_point_table():
    """A segment whose value stays at an entry composites to that entry's colour and opacity
    corrected to the segment's length; one running across entries is their integral."""
    tf = TransferFunction.from_colormap("magma", [(0, 0.1), (1, 0.9)], samples=16)
    for ratio in (1.0, 0.5):
        table = tf.preintegrated(ratio)
        a = 1 - (1 - tf.table[:, 3].astype(float)) ** ratio
        diagonal = table[np.arange(16), np.arange(16)]
        np.testing.assert_allclose(diagonal[:, 3], a, atol=1e-6)
        np.testing.assert_allclose(diagonal[:, :3], tf.table[:, :3] * a[:, None], atol=1e-6)
    assert tf.preintegrated(1.0)[0, 15, 3] > tf.preintegrated(1.0)[0, 0, 3]
    with pytest.raises(ValueError, match="ratio"):
        tf.preintegrated(0.0)


def test_transparency_and_the_next_opaque_entry():
    tf = TransferFunction([[0, 0, 0, a] for a in (0, 0, 0.5, 0, 0, 0.2)], (0, 5))
    assert list(tf.next_opaque()) == [2, 2, 2, 5, 5, 5]
    assert tf.opaque_span() == (2, 5)
    assert tf.transparent_over(0.0, 1.0) and tf.transparent_over(3.0, 4.0)
    assert not tf.transparent_over(0.0, 1.5) and not tf.transparent_over(3.5, 4.5)
    assert not tf.transparent and TransferFunction(np.zeros((3, 4)), (0, 1)).transparent


@pytest.mark.parametrize("spec", [
    {"colormap": "viridis", "opacity": [[0.2, 0], [0.8, 0.6]], "samples": 32},
    {"colormap": "bone", "opacity": [[5, 0], [10, 1]], "value_range": [0, 20],
     "reference_step": 0.25},
    {"table": [[0, 0, 0, 0], [1, 1, 1, 0.5]], "value_range": [-1, 1]},
])
def test_json_files_load_and_round_trip(spec, tmp_path):
    path = tmp_path / "tf.json"
    path.write_text(json.dumps(spec))
    tf = TransferFunction.load(path)
    assert tf.reference_step == spec.get("reference_step")
    again = TransferFunction.load(tf.save(tmp_path / "again.json"))
    np.testing.assert_array_equal(again.table, tf.table)
    assert again.value_range == tf.value_range and again.reference_step == tf.reference_step


@pytest.mark.parametrize("table, value_range, words", [
    ([[0, 0, 0, 1.5], [0, 0, 0, 0]], (0, 1), r"\[0, 1\]"),
    ([[0, 0, 0, -0.1], [0, 0, 0, 0]], (0, 1), r"\[0, 1\]"),
    ([[0, 0, 0, 1]], (0, 1), "at least 2|2 to"),
    ([[0, 0, 0, np.nan], [0, 0, 0, 0]], (0, 1), "NaN"),
    ([[0, 0, 0], [0, 0, 0]], (0, 1), r"\(K, 4\)"),
    ([[0, 0, 0, 0], [0, 0, 0, 0]], (1, 1), "zero"),
    ([[0, 0, 0, 0], [0, 0, 0, 0]], (2, 1), "zero or negative"),
    ([[0, 0, 0, 0], [0, 0, 0, 0]], (0, np.nan), "finite"),
    ([[0, 0, 0, 0], [0, 0, 0, 0]], 5, r"\(lo, hi\)"),
])
def test_bad_tables(table, value_range, words):
    with pytest.raises(ValueError, match=words):
        TransferFunction(table, value_range)


@pytest.mark.parametrize("kw, words", [
    (dict(name="no-such-map", opacity=[(0, 0), (1, 1)]), "unknown colormap"),
    (dict(name="gray", opacity=[(0, 0)]), "at least 2"),
    (dict(name="gray", opacity=[(0, 0), (0, 1)]), "increase"),
    (dict(name="gray", opacity=[(0, 0), (1, 2)]), r"\[0, 1\]"),
    (dict(name="gray", opacity=[(0, 0), (np.nan, 1)]), "NaN"),
    (dict(name="gray", opacity=[(0, 0), (1, 1)], value_range=(3, 3)), "zero"),
    (dict(name="gray", opacity=[(0, 0), (1, 1)], samples=1), "samples"),
    (dict(name="gray", opacity=[(0, 0), (1, 1)], reference_step=0), "reference_step"),
])
def test_bad_colormap_transfer_functions(kw, words):
    with pytest.raises(ValueError, match=words):
        TransferFunction.from_colormap(**kw)


@pytest.mark.parametrize("text, words", [
    ("not json", "not JSON"),
    ("[1, 2]", "one JSON object"),
    ('{"colormap": "gray"}', "opacity"),
    ('{"colormap": "gray", "table": [], "opacity": []}', "not both"),
    ('{"table": [[0, 0, 0, 0], [1, 1, 1, 1]]}', "value_range"),
    ('{"colormap": "gray", "opacity": [[0, 0], [1, 1]], "colour": "red"}', "unknown"),
])
def test_bad_json_files_name_the_file_and_the_fault(text, words, tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(ValueError, match=words) as err:
        TransferFunction.load(path)
    assert "bad.json" in str(err.value)
    with pytest.raises(ValueError, match="cannot read"):
        TransferFunction.load(tmp_path / "missing.json")


TF = TransferFunction.from_colormap("gray", [(0.2, 0), (0.8, 0.5)])


@pytest.mark.parametrize("kw, words", [
    (dict(mode="volume"), "unknown mode 'volume'; valid modes: iso, dvr, mip"),
    (dict(mode="dvr", tf=TF, iso=0.5), "iso is a setting of mode 'iso'"),
    (dict(mode="iso", tf=TF), "tf is a setting of modes"),
    (dict(mode="dvr", tf=TF, window=(0.5, 1)), "window is a setting of mode 'mip'"),
    (dict(mode="mip", tf=TF, window=(0.5, 1)), "not both"),
    (dict(mode="mip", window=(0.5, 0)), "positive width"),
    (dict(mode="mip", window=(0.5,)), r"\(level, width\)"),
    (dict(mode="mip", window=(np.nan, 1)), "finite level"),
    (dict(mode="dvr", tf=TF, termination_opacity=0), "termination_opacity"),
    (dict(mode="dvr", tf=TF, termination_opacity=1.5), "termination_opacity"),
    (dict(mode="mip", tf=TF, preintegrated=True), "preintegrated is a setting of mode 'dvr'"),
])
def test_bad_mode_settings(kw, words, device):
    ml = bcl.datasets.marschner_lobb(8)
    with pytest.raises(ValueError, match=words):
        bcl.render(ml, size=(8, 8), device=device, **kw)


def test_tf_must_be_a_transfer_function(device):
    # a string is a preset's name (below); anything else that is not a table is refused
    with pytest.raises(TypeError, match="TransferFunction or a preset's name"):
        bcl.render(bcl.datasets.marschner_lobb(8), mode="dvr", tf={"colormap": "bone"},
                   size=(8, 8), device=device)


def test_step_tables_are_kept_for_a_few_ratios_and_stay_right():
    """A viewer's step slider asks for many ratios: only the last few tables are kept, and
    one made again equals the formula (1 - (1 - a)^ratio per entry)."""
    from bcl.rendering.transfer import CACHED_RATIOS

    tf = bcl.TransferFunction(np.array([[1, 0, 0, 0.0], [0, 1, 0, 0.5], [0, 0, 1, 1.0]]),
                              (0.0, 1.0))
    for ratio in (0.5, 1.5, 2.0, 2.5, 3.0, 3.5):
        tf.for_step(ratio)
    assert len(tf._for_step) <= CACHED_RATIOS
    np.testing.assert_allclose(tf.for_step(0.5)[:, 3], 1 - (1 - np.array([0, 0.5, 1.0])) ** 0.5,
                               rtol=1e-6)


@pytest.mark.parametrize("name", ["gray ramp", "ct skin"])
def test_bcl_preset_is_the_named_preset_in_the_volumes_units(name):
    # bcl.preset(NAME, vol) is `bcl render --tf NAME`'s table: the preset's spec evaluated
    # on the volume's statistics (the CT one on a volume marked CT, so no warning)
    import warnings

    from bcl.rendering.presets import PRESETS

    vol = bcl.datasets.ct_phantom()
    vol.modality = "ct"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tf = bcl.preset(name, vol)
    want = bcl.TransferFunction.from_dict(PRESETS[name].spec(vol.statistics))
    assert np.array_equal(tf.table, want.table) and tf.value_range == want.value_range
    assert tf.reference_step == want.reference_step
    if name == "ct skin":   # in HU: air hidden, soft tissue shown
        assert tf(-1000.0)[3] == 0 and tf(40.0)[3] > 0


def test_render_takes_a_presets_name_and_refuses_an_unknown_one():
    # tf="ct skin" in Python is `--tf "ct skin"`: the same frame as the preset's table
    from bcl.rendering.presets import PRESETS

    vol = bcl.datasets.ct_phantom(shape=(6, 24, 24))
    table = bcl.TransferFunction.from_dict(PRESETS["ct skin"].spec(vol.statistics))
    for mode in ("dvr", "mip"):
        by_name = bcl.render(vol, mode=mode, tf="ct skin", size=(16, 16))
        by_table = bcl.render(vol, mode=mode, tf=table, size=(16, 16))
        assert np.array_equal(by_name, by_table) and by_name[..., 3].max() > 0, mode
    with pytest.raises(ValueError, match="unknown preset 'viridis'.*gray ramp.*from_colormap"):
        bcl.render(vol, mode="dvr", tf="viridis", size=(8, 8))


@pytest.mark.parametrize("tf_range, warned", [
    ((-50.0, 90.0), True),      # a table in other units: 140 x the data's span
    ((2.0, 3.0), True),         # beside the data: every sample takes one end entry
    ((-1.0, 0.0), True),        # touching only at the data's edge
    ((0.3, 0.6), False),        # a narrow ramp inside the data
    ((-1.0, 2.0), False),       # a little wider than the data (3 x)
])
def test_a_transfer_function_for_other_data_is_named(tf_range, warned):
    from bcl.rendering.transfer import fit_to_data

    why = fit_to_data(tf_range, (0.0, 1.0))
    assert (why is not None) == warned
    if warned:
        assert f"{tf_range[0]:g}..{tf_range[1]:g}" in why and "0..1" in why


def test_render_warns_of_a_tf_file_in_other_units_and_still_renders(tmp_path):
    from support.cli import run_bcl

    vol = tmp_path / "ml.bcc.zarr"
    bcl.save(bcl.datasets.marschner_lobb(8), vol)
    spec = tmp_path / "tf.json"
    spec.write_text(json.dumps({"colormap": "bone", "opacity": [[-50, 0], [90, 1]]}))
    out = tmp_path / "o.png"
    done = run_bcl("render", str(vol), "--mode", "dvr", "--tf", str(spec), "--size", "16x16",
                   "--out", str(out))
    assert done.returncode == 0 and out.exists()
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bcl: warning: transfer function")
    assert "-50..90" in lines[0] and "other units" in lines[0]

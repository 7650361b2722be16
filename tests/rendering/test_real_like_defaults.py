"""Defaults on real-like data: a CT phantom in Hounsfield units with thick slices and an MRI
phantom with background noise (bcl.datasets), converted as a user converts a scan. What is
left out (iso, window, transfer function) must show the anatomy: the iso between the tissue
classes, a DVR neither empty nor a filled box, the HU presets on the right classes."""
import json
import re

import numpy as np
import pytest

import bcl
from bcl.cli.main import main
from bcl.lattice.statistics import PERCENTILES
from bcl.rendering.presets import PRESETS, offered
from support.cli import one_line

AIR, SOFT, LUNG, BONE = -1000.0, 40.0, -850.0, 1000.0     # class values (HU)
CONTRAST = 300.0                                          # a vessel with contrast agent
# which classes each CT preset makes visible (opacity > 0) and which it hides
SHOWS = {"ct bone": ({BONE}, {AIR, LUNG, SOFT}),
         "ct skin": ({SOFT, BONE}, {AIR}),
         "ct soft tissue": ({SOFT}, {AIR, LUNG, BONE}),
         "ct lung": ({LUNG}, {AIR, SOFT, BONE}),
         "ct vessels": ({CONTRAST, BONE}, {AIR, LUNG, SOFT})}
SIZE = (40, 40)


def between_class_variance(values: np.ndarray, thresholds: np.ndarray) -> np.ndarray:
    """Otsu's criterion w0 w1 (m0 - m1)^2 of each threshold t (class 0: samples <= t), over
    the samples themselves (sorted once, class sums by cumulative sums)."""
    v = np.sort(np.ravel(values).astype(np.float64))
    sums = np.concatenate([[0.0], np.cumsum(v)])
    k = np.searchsorted(v, thresholds, side="right")        # samples in class 0
    n = len(v)
    inside = (k > 0) & (k < n)
    k = np.clip(k, 1, n - 1)
    m0, m1 = sums[k] / k, (sums[n] - sums[k]) / (n - k)
    return np.where(inside, k * (n - k) / n**2 * (m0 - m1) ** 2, 0.0)


def is_otsus(values: np.ndarray, iso: float) -> bool:
    """`iso` splits the samples as well as the best of 1000 thresholds tried by brute force
    (the criterion is flat across a wide gap between classes, so compare it, not t)."""
    tries = np.linspace(values.min(), values.max(), 1002)[1:-1]
    best = between_class_variance(values, tries).max()
    return between_class_variance(values, np.array([iso]))[0] >= 0.995 * best


def bcl_cli(capsys, *args: str) -> tuple[int, str, str]:
    """`bcl ARGS` in this process (the kernels built once): (exit status, stdout, stderr)."""
    capsys.readouterr()
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def converted(tmp_path, phantom, modality: str):
    """The phantom as `bcl convert` makes it from a .npy scan (with its spacing)."""
    np.save(tmp_path / "scan.npy", phantom.a)
    out = tmp_path / "scan.bcc.zarr"
    assert main(["convert", str(tmp_path / "scan.npy"), str(out), "--spacing",
                 ",".join(f"{h:g}" for h in phantom.spacing), "--modality", modality]) == 0
    return out


@pytest.fixture(scope="module")
def ct_file(tmp_path_factory, device):
    return converted(tmp_path_factory.mktemp("ct"), bcl.datasets.ct_phantom(), "ct")


@pytest.fixture(scope="module")
def mr_file(tmp_path_factory, device):
    return converted(tmp_path_factory.mktemp("mr"), bcl.datasets.mri_phantom(), "mr")


@pytest.mark.parametrize("make, below, above", [
    (bcl.datasets.ct_phantom, AIR + 100, SOFT - 100),       # air | body
    (bcl.datasets.mri_phantom, 60.0, 300.0),                # background noise | brain
], ids=["ct", "mri"])
def test_the_default_iso_lands_between_the_tissue_classes(make, below, above):
    vol = make()
    stats = vol.statistics
    assert below < stats.iso < above
    assert is_otsus(vol.a, stats.iso)
    low, high = np.percentile(vol.a, PERCENTILES)
    assert stats.low == pytest.approx(low, abs=1e-3) and stats.high == pytest.approx(high,
                                                                                       abs=1e-3)
    assert stats.value_range == (float(vol.a.min()), float(vol.a.max()))


def test_marschner_lobb_keeps_its_iso_and_the_stent_gets_otsus(tmp_path):
    ml = bcl.datasets.marschner_lobb(12)
    assert ml.statistics.iso == 0.5
    bcl.save(ml, tmp_path / "ml.bcc.zarr")
    assert bcl.load(tmp_path / "ml.bcc.zarr").statistics.iso == 0.5
    stent = bcl.datasets.stent()
    assert is_otsus(stent.a, stent.statistics.iso)


def test_statistics_are_stored_at_conversion_and_computed_for_older_files(ct_file, tmp_path):
    import shutil

    import zarr

    attrs = json.loads((ct_file / "zarr.json").read_text())["attributes"]["bcl"]
    assert attrs["modality"] == "ct" and attrs["statistics"]["percentiles"] == list(PERCENTILES)
    stored = bcl.load(ct_file)
    assert stored.modality == "ct"
    old = tmp_path / "old.bcc.zarr"
    shutil.copytree(ct_file, old)
    group = zarr.open_group(str(old), mode="r+")
    group.attrs["bcl"] = {k: v for k, v in attrs.items() if k != "statistics"}
    again = bcl.load(old)
    assert again.statistics == stored.statistics


@pytest.mark.parametrize("field, value", [
    ("modality", "xray"), ("statistics", {"iso": 1}),
    ("statistics", {"value_range": [0, 1], "low": 2, "high": 3, "iso": 0}),
    ("statistics", {"value_range": [0, 1], "low": 0, "high": 1, "iso": float("nan")})])
def test_malformed_defaults_fields_are_damage(ct_file, tmp_path, field, value):
    import shutil

    import zarr

    bad = tmp_path / "bad.bcc.zarr"
    shutil.copytree(ct_file, bad)
    group = zarr.open_group(str(bad), mode="r+")
    group.attrs["bcl"] = {**group.attrs["bcl"], field: value}
    with pytest.raises(ValueError, match=f"is damaged: .*{field}"):
        bcl.load(bad)


def test_info_shows_range_percentiles_iso_and_modality(ct_file, capsys):
    a = bcl.load(ct_file).a
    code, out, err = bcl_cli(capsys, "info", ct_file)
    assert code == 0, err
    low, high = np.percentile(a, PERCENTILES)
    assert "modality            ct" in out
    assert f"{a.min():.6g} .. {a.max():.6g}" in out
    assert f"{low:.6g} / {high:.6g}" in out
    assert f"default iso         {bcl.load(ct_file).statistics.iso:.6g} HU" in out


def test_info_names_hounsfield_units_on_a_ct_only(ct_file, mr_file, capsys):
    # a CT's values are HU (the presets' unit); an MRI's have no unit to name
    for path, shows in ((ct_file, True), (mr_file, False)):
        code, out, err = bcl_cli(capsys, "info", path)
        values = next(x for x in out.splitlines() if "values of a" in x)
        assert code == 0 and (values.count(" HU") == 2) == shows and (" HU" in out) == shows


def coverage(img: np.ndarray) -> float:
    return float(np.mean(img[..., 3] > 0.05))


@pytest.mark.parametrize("which", ["ct", "mr"])
def test_the_default_dvr_is_neither_empty_nor_a_filled_box(which, ct_file, mr_file, device):
    vol = bcl.load(ct_file if which == "ct" else mr_file)
    camera = bcl.Camera.framing(vol.bounds, -90, 30)
    default = bcl.render(vol, camera=camera, size=SIZE, mode="dvr")
    opaque = bcl.TransferFunction(np.ones((2, 4)), (-1e9, 1e9))   # every sample: the box
    box = bcl.render(vol, camera=camera, size=SIZE, mode="dvr", tf=opaque)
    assert 0.03 * coverage(box) < coverage(default) < 0.8 * coverage(box)
    mip = bcl.render(vol, camera=camera, size=SIZE, mode="mip")   # the default window
    inside = box[..., 3] > 0.5
    assert np.ptp(mip[..., 0][inside]) > 0.5      # contrast inside: not one saturated grey


@pytest.mark.parametrize("name", list(SHOWS))
def test_hu_presets_show_their_classes(name):
    tf = PRESETS[name].transfer_function(bcl.datasets.ct_phantom().statistics)
    shown, hidden = SHOWS[name]
    assert all(tf(v)[3] > 0.01 for v in shown), [tf(v) for v in shown]
    assert all(tf(v)[3] == 0 for v in hidden), [tf(v) for v in hidden]
    assert tf.reference_step == 1.0      # per mm: the same image at every step


def test_a_ct_preset_means_the_same_at_every_step(ct_file, device):
    vol = bcl.load(ct_file)
    tf = PRESETS["ct skin"].transfer_function(vol.statistics)
    camera = bcl.Camera.framing(vol.bounds, -90, 30)
    coarse, fine = (bcl.render(vol, camera=camera, size=SIZE, mode="dvr", tf=tf, step=s)
                    for s in (0.6, 0.15))
    assert np.abs(coarse[..., 3] - fine[..., 3]).mean() < 0.02


def test_ct_presets_are_offered_on_a_ct_only():
    assert offered("ct")[0] == "ct bone" and "ct lung" in offered("ct")
    assert not any(n.startswith("ct ") for n in offered("mr") + offered(None))


def test_render_with_presets_by_name_and_a_ct_preset_on_an_mri_warns(mr_file, tmp_path,
                                                                     capsys, device):
    out = tmp_path / "f.png"
    code, _, err = bcl_cli(capsys, "render", mr_file, "--mode", "dvr", "--tf", "bone ramp",
                           "--size", "16x16", "--out", out)
    assert code == 0 and err == "" and out.is_file(), err
    out.unlink()
    with pytest.warns(UserWarning, match="Hounsfield units, for CT.*has modality mr"):
        code, _, err = bcl_cli(capsys, "render", mr_file, "--mode", "dvr", "--tf", "ct skin",
                               "--size", "16x16", "--out", out)
    assert code == 0 and out.is_file(), err


def test_an_unknown_preset_lists_the_presets(mr_file, tmp_path, capsys):
    code, _, err = bcl_cli(capsys, "render", mr_file, "--mode", "dvr", "--tf", "bone rampe",
                           "--size", "16x16", "--out", tmp_path / "f.png")
    assert code == 2
    one_line(err, "unknown transfer function 'bone rampe'")
    assert all(name in err for name in PRESETS)


def test_render_prints_the_iso_it_chose_and_takes_negative_settings(ct_file, tmp_path,
                                                                     capsys, device):
    out = tmp_path / "f.png"
    code, said, err = bcl_cli(capsys, "render", ct_file, "--size", "16x16", "--out", out)
    iso = bcl.load(ct_file).statistics.iso
    assert code == 0 and f"iso {iso:.6g} (Otsu" in said, err
    for args in (["--iso", "-500", "--azimuth", "-90"],
                 ["--mode", "mip", "--window", "-600,1600"],
                 ["--mode", "dvr", "--tf", "bone", "--opacity", "-600:0,300:0.8",
                  "--tf-range", "-1000,1500"]):
        out.unlink()
        code, _, err = bcl_cli(capsys, "render", ct_file, "--size", "16x16", "--out", out,
                               *args)
        assert code == 0 and out.is_file(), (args, err)


def test_render_says_which_values_the_default_window_spans(ct_file, tmp_path, capsys,
                                                           device):
    # "window L,W" alone reads as a range; the line names the order and the values it spans
    out = tmp_path / "f.png"
    code, said, err = bcl_cli(capsys, "render", ct_file, "--mode", "mip", "--size", "16x16",
                              "--out", out)
    a = np.asarray(bcl.load(ct_file).a, dtype=np.float64)
    lo, hi = np.percentile(a, PERCENTILES)
    level, width = (lo + hi) / 2, hi - lo
    assert code == 0, err
    line = next(x for x in said.splitlines() if x.startswith("window "))
    said_lw, said_span = re.fullmatch(r"window (\S+) \(level,width: [^,]*, (\S+); "
                                      r"--window sets it\)", line).groups()
    assert np.allclose([float(v) for v in said_lw.split(",")], [level, width], rtol=1e-5)
    assert np.allclose([float(v) for v in said_span.split("..")], [lo, hi], rtol=1e-5)


def test_the_viewer_starts_on_the_same_defaults_and_offers_the_modality_presets(
        ct_file, mr_file, device):
    from bcl.viewer.core import Viewer
    from bcl.viewer.messages import BadMessage, parse

    for path, first in ((ct_file, "ct bone"), (mr_file, "gray ramp")):
        vol = bcl.load(path)
        viewer = Viewer(vol, device=device)
        state = viewer.default_state()
        assert (state.iso, state.tf, state.window) == (vol.statistics.iso, first,
                                                       vol.statistics.window)
        assert list(viewer.info()["tf_presets"]) == offered(vol.modality)
    session = viewer.session()   # the MRI's: no preset in HU
    with pytest.raises(BadMessage, match="unknown transfer function preset 'ct bone'"):
        session.handle(parse(json.dumps({"type": "set", "tf": "ct bone"})))


def test_bcl_view_of_a_ct_scan_given_modality_offers_the_hu_presets(tmp_path, mr_file,
                                                                     device):
    # a NRRD or .npy CT records no modality: `bcl view SCAN --modality ct`, as `bcl convert`
    # takes it, makes the page start on `ct bone` with the HU presets
    from bcl.cli import view
    from bcl.cli.main import parser
    from bcl.viewer.core import Viewer

    np.save(tmp_path / "ct.npy", bcl.datasets.ct_phantom(shape=(6, 24, 24)).a)
    for given, path, first in ((["--modality", "ct"], tmp_path / "ct.npy", "ct bone"),
                               ([], tmp_path / "ct.npy", "gray ramp"),
                               (["--modality", "ct"], mr_file, "ct bone")):
        volume, _ = view.read_volume(parser().parse_args(["view", str(path), *given]))
        viewer = Viewer(volume, device=device)
        assert viewer.default_state().tf == first, (given, path)
        assert ("ct lung" in viewer.info()["tf_presets"]) == (first == "ct bone")


@pytest.mark.parametrize("mode", ["iso", "dvr", "mip"])
def test_a_constant_volume_still_gets_valid_defaults(mode, device):
    flat = bcl.CCVolume(np.full((4, 4, 4), 7.0))
    stats = flat.statistics
    assert stats.value_range == (7.0, 7.0) and stats.iso == 7.0 and stats.window[1] > 0
    img = bcl.render(flat, size=(8, 8), mode=mode)
    assert img.shape == (8, 8, 4) and np.all(np.isfinite(img))


@pytest.mark.parametrize("given, recorded", [(None, "ct"), ("other", "other")])
def test_a_dicom_series_records_its_modality_unless_told(tmp_path, given, recorded, capsys):
    from support.dicom import write_dicom_slices

    hu = bcl.datasets.ct_phantom((5, 12, 10)).a
    series = write_dicom_slices(tmp_path / "series", (hu + 1024) / 2, (0.6, 0.6, 5.0))
    out = tmp_path / "ct.bcc.zarr"
    code, _, err = bcl_cli(capsys, "convert", series, out,
                           *(["--modality", given] if given else []))
    assert code == 0, err
    vol = bcl.load(out)
    assert vol.modality == recorded
    # stored as uint16 pixels with slope 2: each value within a step of 2 HU
    assert vol.statistics.value_range == pytest.approx((hu.min(), hu.max()), abs=2.0)


def test_value_range_reads_slab_by_slab_any_array_like():
    """The exact range of a scan seen through an object that only indexes (out-of-core
    conversion's zarr view): no `.size`, read a few planes at a time, equal to numpy's."""
    from bcl.lattice.statistics import value_range

    class Planes:                       # indexes like zarr; records what it was asked for
        def __init__(self, a):
            self.a, self.shape, self.read = a, a.shape, []

        def __getitem__(self, index):
            self.read.append(index)
            return self.a[index]

    a = np.random.default_rng(3).normal(size=(9, 7, 5)).astype(np.float32)
    view = Planes(a)
    assert value_range(view, slab_samples=2 * 7 * 5) == (float(a.min()), float(a.max()))
    assert all(s.stop - s.start <= 2 for s in view.read) and len(view.read) == 5

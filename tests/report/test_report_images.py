"""The report's images in every mode (docs/report.md, "Images in every mode") against an
independent computation: the documented settings written out here from the docs' table,
the frames rendered here through bcl.render, PSNR from its formula in numpy, SSIM through
scikit-image directly; every filter and mode present; a wrong setting caught."""
import csv

import numpy as np
import pytest
from skimage.metrics import structural_similarity

import bcl
from bcl.report import measure as rep
from support.coverage import FULL
from support.report_settings import QUICK_FILTERS, documented, ml_volumes, volume_of

MODES = ("iso", "dvr", "mip")
# Frames are deterministic on a device and the report renders what bcl.render renders, so
# the two computations differ by float rounding of the metrics only (1e-12 here); a setting
# off by a few percent moves PSNR by tenths of a dB (test_a_wrong_setting_is_caught).
PSNR_ATOL_DB = 1e-3
SSIM_ATOL = 1e-5


def frame(name, mode, volumes, iso, size):
    """`name`'s frame of its lattice's volume of `volumes`, framed on the BCC one's bounds."""
    bcc = volumes["bcc"]
    camera = bcl.Camera.framing(bcc.bounds, azimuth=30, elevation=20)
    return bcl.render(volume_of(name, volumes), name, mode=mode, camera=camera, size=size,
                      **documented(mode, iso, bcc))


def over_black(rgba):
    """rgb + (1 - alpha) * black, the colour premultiplied; clipped to the data range 1."""
    return np.clip(rgba[..., :3] + (1.0 - rgba[..., 3:]) * 0.0, 0.0, 1.0).astype(np.float64)


def independent(img, ref):
    a, b = over_black(img), over_black(ref)
    psnr = 10.0 * np.log10(1.0 / np.mean((a - b) ** 2))
    return psnr, structural_similarity(b, a, data_range=1.0, channel_axis=2)


def disagreements(data, volumes, filters, modes):
    """(filter, mode, what) wherever the report's numbers differ from the independent ones."""
    size = tuple(data["settings"]["size"])
    out = []
    for mode in modes:
        ref = frame("analytic", mode, volumes, 0.5, size)
        for name in filters:
            psnr, ssim = independent(frame(name, mode, volumes, 0.5, size), ref)
            got = data["filters"][name]["images"][mode]["ml"]
            if abs(got["psnr_db"] - psnr) > PSNR_ATOL_DB:
                out.append((name, mode, f"PSNR {got['psnr_db']:.4f} != {psnr:.4f}"))
            if abs(got["ssim"] - ssim) > SSIM_ATOL:
                out.append((name, mode, f"SSIM {got['ssim']:.6f} != {ssim:.6f}"))
    return out


def test_every_filter_and_mode_appears(quick):
    out, data = quick
    filters = list(QUICK_FILTERS)
    assert list(data["filters"]) == filters
    assert list(data["datasets"]["ml"]["frame_settings"]) == list(MODES)
    assert list(data["datasets"]["stent"]["frame_settings"]) == list(MODES)  # for Table 2
    for name, f in data["filters"].items():
        assert list(f["images"]) == list(MODES), name
        for mode in MODES:
            cell = f["images"][mode]
            assert list(cell) == ["ml"], (name, mode)
            assert 10 < cell["ml"]["psnr_db"] < 80 and 0.5 < cell["ml"]["ssim"] < 1, (name, mode)
        # iso's numbers are also where they always were
        assert f["images"]["iso"]["ml"] == {"psnr_db": f["psnr_db"]["ml"], "ssim": f["ssim"]["ml"]}
    rows = list(csv.DictReader((out / "images.csv").open()))
    assert [(r["filter"], r["mode"]) for r in rows] == [(n, m) for n in filters for m in MODES]
    for r in rows:
        assert float(r["psnr_db"]) == pytest.approx(
            data["filters"][r["filter"]]["images"][r["mode"]]["ml"]["psnr_db"], rel=1e-12)
    md = (out / "report.md").read_text()
    section = md.split("## Images in every mode")[1].split("\n## ")[0]
    assert "magma" in section and "window level 0.5" in section
    for name in filters:
        line = next(x for x in section.splitlines() if x.startswith(f"| ML 64^3x2 | {name} |"))
        cells = line.strip("| ").split(" | ")[2:]
        assert len(cells) == 2 * len(MODES)
        for i, mode in enumerate(MODES):
            got = data["filters"][name]["images"][mode]["ml"]
            assert cells[2 * i] == f"{got['psnr_db']:.2f}"
            assert cells[2 * i + 1] == f"{got['ssim']:.3g}"
    for mode in ("dvr", "mip"):
        for name in ("analytic", *filters):
            assert (out / "frames" / f"ml_{mode}_{name}.png").stat().st_size > 0, (mode, name)


@pytest.mark.parametrize("mode", MODES)
def test_images_agree_with_an_independent_computation(quick, mode):
    _, data = quick
    assert disagreements(data, ml_volumes(), list(QUICK_FILTERS), [mode]) == []


@pytest.mark.parametrize("name", ["fcc-trilinear", pytest.param("cc-tricubic", marks=FULL)])
def test_prefiltered_images_agree_with_an_independent_computation(quick, name):
    """The prefiltered row's iso PSNR and SSIM ("What each lattice buys"): the frame of
    bcl.prefilter's coefficients, rendered here with the documented settings, against the
    analytic frame, the metrics computed here."""
    _, data = quick
    got = data["filters"][name]["prefiltered"]
    volumes = ml_volumes()
    lattice = bcl.FILTERS[name].lattice
    volumes[lattice] = bcl.prefilter(volumes[lattice], name, got["method"])
    size = tuple(data["settings"]["size"])
    psnr, ssim = independent(frame(name, "iso", volumes, 0.5, size),
                             frame("analytic", "iso", volumes, 0.5, size))
    assert got["psnr_db"]["ml"] == pytest.approx(psnr, abs=PSNR_ATOL_DB)
    assert got["ssim"]["ml"] == pytest.approx(ssim, abs=SSIM_ATOL)


def test_one_function_two_ways_gives_one_image(quick):
    """box-nearest and box-linear are the same function: the same numbers in every mode."""
    _, data = quick
    f = data["filters"]
    for mode in MODES:
        a, b = f["box-nearest"]["images"][mode]["ml"], f["box-linear"]["images"][mode]["ml"]
        assert a["psnr_db"] == pytest.approx(b["psnr_db"], abs=0.05), mode
        assert a["ssim"] == pytest.approx(b["ssim"], abs=1e-3), mode


def _premultiplied_twice(image, reference):
    from bcl.report.accuracy import image_errors

    return image_errors(*(np.concatenate([x[..., :3] * x[..., 3:], x[..., 3:]], axis=2)
                          for x in (image, reference)))


def _settings_changed(change):
    real = rep.frame_settings

    def tampered(ds):
        fs = real(ds)
        change(fs)
        return fs
    return tampered


def _no_reference_step(fs):
    del fs["dvr"]["tf"]["reference_step"]   # opacity per each volume's own default step


def _less_opacity(fs):
    fs["dvr"]["tf"]["opacity"] = [[v, 0.9 * a] for v, a in fs["dvr"]["tf"]["opacity"]]


def _wider_window(fs):
    fs["mip"]["window"][1] *= 1.05


def _analytic_steps_finer(monkeypatch):
    real = rep.Report.analytic_frame

    def analytic_frame(self, ds, mode="iso"):
        fs = self.data["datasets"][ds.key]["frame_settings"]
        if mode in ("dvr", "mip"):
            fs[mode]["step"] /= 2
        real(self, ds, mode)
        if mode in ("dvr", "mip"):
            fs[mode]["step"] *= 2
    monkeypatch.setattr(rep.Report, "analytic_frame", analytic_frame)


TAMPERS = {
    "CC opacity per its own step": lambda mp: mp.setattr(
        rep, "frame_settings", _settings_changed(_no_reference_step)),
    "opacity 0.27": lambda mp: mp.setattr(rep, "frame_settings", _settings_changed(_less_opacity)),
    "window 5% wider": lambda mp: mp.setattr(rep, "frame_settings",
                                             _settings_changed(_wider_window)),
    "analytic at half the step": _analytic_steps_finer,
    "colour premultiplied twice": lambda mp: mp.setattr(rep, "image_errors",
                                                        _premultiplied_twice),
}


@pytest.fixture(scope="module")
def small():
    """ML on a coarse lattice with its CC twin: quick to render, errors well above noise."""
    return {"bcc": bcl.datasets.marschner_lobb(24), "cc": bcl.datasets.marschner_lobb_cc(30)}


def small_images(device, small, filters):
    """The report's dvr and mip images of `small`, measured by the report's own tasks."""
    ds = rep.Dataset("ml", "ML 24^3x2", small["bcc"], 0.5, "coarse", twins={"cc": small["cc"]})
    r = rep.Report(device, [ds], filters, rep.Settings(size=(40, 40), frames=1, points=1))
    for task in r.tasks():   # the dvr and mip frames are the timed ones of Table 2
        if task.what.startswith(("analytic frame (dvr", "analytic frame (mip", "fps (dvr",
                                 "fps (mip")):
            task.run()
    return r.data


@pytest.mark.parametrize("tamper", [None, *TAMPERS])
def test_a_wrong_setting_is_caught(device, small, monkeypatch, tamper):
    """The report with one setting or step wrong disagrees with the independent computation
    (and the report as it is agrees): the check has teeth for each kind of mistake."""
    filters = ["box-linear", "cc-trilinear"]
    if tamper:
        TAMPERS[tamper](monkeypatch)
    data = small_images(device, small, filters)
    found = disagreements(data, small, filters, ["dvr", "mip"])
    if tamper is None:
        assert found == []
    else:
        assert found, f"{tamper} passed unnoticed"

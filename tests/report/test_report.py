"""`bcl report`: every cell filled by the measuring code, the accuracy numbers against an
independent computation, numbers that follow the data, bad input, Ctrl-C."""
import csv
import json

import numpy as np
import pytest

import bcl
from bcl.cli import main
from bcl.filters.prefilter import best_method
from bcl.filters.registry import PAPER_FILTERS
from bcl.kernels.opcount import count_tokens, functions
from bcl.report import measure as rep
from bcl.report.accuracy import image_errors
from bcl.report.files import write_report
from bcl.report.paper import TABLE1, TABLE2_FPS
from support.cli import interruptible_bcl
from support.coverage import FULL
from support.references import FETCHES, reference, world_to_index
from support.report_settings import ML_EDGES, QUICK_FILTERS, ml_volumes, volume_of

BCC_FILTERS = [n for n in QUICK_FILTERS if bcl.FILTERS[n].lattice == "bcc"]


def test_the_paper_tables_cover_the_paper_filters():
    assert set(TABLE1) == set(PAPER_FILTERS)
    assert all(set(row) == set(PAPER_FILTERS) for row in TABLE2_FPS.values())


def ml_points(n, seed):
    """The accuracy region written out by hand: [-1, 1]^3 shrunk by one spacing 2/63, the
    same seeded uniform draw."""
    h = 2.0 / 63.0
    return np.random.default_rng(seed).uniform(-1.0 + h, 1.0 - h, size=(n, 3))


def test_quick_fills_every_cell(quick):
    out, data = quick
    assert data["complete"] and not data["interrupted"]
    assert data["device"]["name"] == bcl.default_device().name
    assert data["settings"]["points"] >= 1_000_000
    for name, f in data["filters"].items():
        assert f["lookups"] == FETCHES[name]
        if name in TABLE1:
            assert f["lookups"] == TABLE1[name]["lookups"]
        assert f["lookups_range"] == [f["lookups"], f["lookups"]]
        assert f["lookups_storage"] == "image"   # the paper's texture lookups (PoCL has images)
        assert f["operations"]["lookups"] == f["lookups"]
        assert f["fps"]["ml"] > 0 and np.isfinite(f["fps"]["ml"])
        if bcl.FILTERS[name].lattice == "bcc":
            assert f["fps"]["stent"] > 0
        for key in ("rmse", "max_error", "psnr_db", "ssim"):
            assert np.isfinite(f[key]["ml"]), (name, key)
        assert 0 < f["gradient"]["ml"]["mean_deg"] < 90
        # ML at equal samples on its lattice: BCC 64^3 x 2, CC 81^3, FCC 51^3 x 4
        cosets = {"bcc": 2, "cc": 1, "fcc": 4}[bcl.FILTERS[name].lattice]
        assert f["samples"]["ml"] == cosets * ML_EDGES[bcl.FILTERS[name].lattice] ** 3, name
        # with and without its prefilter, where it has one; the prefiltered images measured
        method = best_method(name, bcl.default_device())
        assert f.get("prefiltered", {}).get("method") == method, name
        if method is not None:
            for key in ("rmse", "psnr_db", "ssim"):
                assert np.isfinite(f["prefiltered"][key]["ml"]), (name, key)
    # the cost ranking of the paper's Table 1: the B-spline is the cheapest by far
    ops = {n: f["operations"]["total"] for n, f in data["filters"].items()}
    assert ops["bspline-linear"] < min(ops["box-linear"], ops["box-nearest"], ops["dc-linear"])
    # the only cells left empty are the ones the report says it skipped, with their reason:
    # the stent has no CC or FCC twin
    others = [name for name in QUICK_FILTERS if bcl.FILTERS[name].lattice != "bcc"]
    assert [(s["filter"], s["dataset"]) for s in data["skipped"]] == [
        (name, "stent") for name in others]
    for name, s in zip(others, data["skipped"], strict=True):
        assert f"no {bcl.FILTERS[name].lattice.upper()} version" in s["reason"], s
    for name in ("report.md", "table1.csv", "table2.csv", "accuracy.csv", "fps.png", "error.png",
                 "error_images.png", "frames/ml_analytic.png", "frames/stent_box-linear.png"):
        assert (out / name).stat().st_size > 0, name


def test_tables_hold_the_json_numbers(quick):
    out, data = quick
    rows = list(csv.DictReader((out / "accuracy.csv").open()))
    prefiltered = {f"{n} prefiltered ({f['prefiltered']['method']})"
                   for n, f in data["filters"].items() if "prefiltered" in f}
    assert {r["filter"] for r in rows} == set(data["filters"]) | prefiltered
    for r in rows:
        name, _, rest = r["filter"].partition(" prefiltered")
        f = data["filters"][name]["prefiltered"] if rest else data["filters"][name]
        assert float(r["rmse"]) == pytest.approx(f["rmse"]["ml"], rel=1e-12)
    t2 = list(csv.DictReader((out / "table2.csv").open()))
    fps = {(r["dataset"], r["filter"]): r["fps"] for r in t2 if r["mode"] == "iso"}
    assert float(fps[("ML 64^3x2", "dc-linear")]) == pytest.approx(
        data["filters"]["dc-linear"]["fps"]["ml"]
    )
    md = (out / "report.md").read_text()
    assert f"{data['filters']['box-linear']['fps']['ml']:.2f}" in md
    assert f"{data['filters']['bspline-linear']['rmse']['ml']:.3g}" in md


@pytest.mark.parametrize("name", ["box-linear", "dc-linear", "fcc-trilinear",
                                  pytest.param("cc-tricubic", marks=FULL),
                                  pytest.param("bspline-linear", marks=FULL),
                                  pytest.param("cc-trilinear", marks=FULL)])
def test_accuracy_agrees_with_an_independent_computation(quick, name):
    _, data = quick
    vol = volume_of(name, ml_volumes())
    pts = ml_points(data["settings"]["points"], data["settings"]["seed"])
    values = reference(name, vol, world_to_index(pts, vol.origin, vol.spacing))
    err = values - bcl.signals.marschner_lobb(*pts.T)
    f = data["filters"][name]
    assert f["rmse"]["ml"] == pytest.approx(np.sqrt(np.mean(err**2)), rel=2e-3)
    assert f["max_error"]["ml"] == pytest.approx(np.abs(err).max(), abs=3e-4)


@pytest.mark.parametrize("name", ["bspline-linear", "fcc-trilinear"])
def test_gradient_error_agrees_with_an_independent_computation(quick, name):
    """Central differences (offset half the filter's volume's spacing) through the float64
    reference filter against the signal's own differences, over the first 200,000 points."""
    _, data = quick
    vol = volume_of(name, ml_volumes())
    pts = ml_points(data["settings"]["points"], data["settings"]["seed"])[:200_000]
    d = vol.spacing[0] / 2
    eye = np.eye(3) * d

    def through(func):
        return np.stack([(func(pts + e) - func(pts - e)) / (2 * d) for e in eye], axis=1)

    grad = through(
        lambda p: reference(name, vol, world_to_index(p, vol.origin, vol.spacing))
    )
    eps = 1e-6  # the true gradient by differencing the signal itself, not bcl's formula
    true = np.stack(
        [
            (bcl.signals.marschner_lobb(*(pts + e).T) - bcl.signals.marschner_lobb(*(pts - e).T))
            / (2 * eps)
            for e in np.eye(3) * eps
        ],
        axis=1,
    )
    norm = np.linalg.norm(true, axis=1)
    keep = norm >= 0.05 * norm.max()
    cos = np.sum(grad[keep] * true[keep], axis=1) / (
        np.linalg.norm(grad[keep], axis=1) * norm[keep]
    )
    mean = np.degrees(np.arccos(np.clip(cos, -1, 1))).mean()
    assert data["filters"][name]["gradient"]["ml"]["mean_deg"] == pytest.approx(mean, rel=0.03)


def test_ml_gradient_formula_matches_finite_differences():
    rng = np.random.default_rng(5)
    p = rng.uniform(-1, 1, size=(1000, 3))
    p[0] = (0.0, 0.0, 0.3)  # on the axis r = 0
    eps = 1e-6
    fd = np.stack(
        [
            (bcl.signals.marschner_lobb(*(p + e).T) - bcl.signals.marschner_lobb(*(p - e).T))
            / (2 * eps)
            for e in np.eye(3) * eps
        ],
        axis=1,
    )
    np.testing.assert_allclose(bcl.signals.MarschnerLobb().gradient(*p.T), fd, atol=1e-6)


def test_image_errors_match_the_textbook_formulas():
    rng = np.random.default_rng(2)
    ref = np.concatenate([rng.random((40, 50, 3)), np.ones((40, 50, 1))], axis=2)
    img = ref.copy()
    img[..., :3] = np.clip(img[..., :3] + rng.normal(0, 0.05, (40, 50, 3)), 0, 1)
    mse = np.mean((img[..., :3] - ref[..., :3]) ** 2)
    got = image_errors(img, ref)
    assert got["psnr_db"] == pytest.approx(10 * np.log10(1.0 / mse))
    assert image_errors(ref, ref)["ssim"] == pytest.approx(1.0)
    assert got["ssim"] < 0.99


def test_changing_the_data_changes_the_numbers(quick, device):
    """A coarser ML (40^3 x 2) must be measured as less accurate: nothing is a constant."""
    _, data = quick
    coarse = rep.Dataset("ml", "ML 40^3x2", bcl.datasets.marschner_lobb(40), 0.5, "coarser")
    r = rep.measure(
        device, [coarse], BCC_FILTERS, rep.Settings(size=(48, 48), frames=1, points=100_000),
        progress=False,
    )
    for name in BCC_FILTERS:
        new, old = r.data["filters"][name], data["filters"][name]
        assert new["rmse"]["ml"] > 1.5 * old["rmse"]["ml"]
        assert new["gradient"]["ml"]["mean_deg"] > old["gradient"]["ml"]["mean_deg"]
        assert new["ssim"]["ml"] != old["ssim"]["ml"]
        for mode in ("dvr", "mip"):
            assert new["images"][mode]["ml"]["psnr_db"] < old["images"][mode]["ml"]["psnr_db"]
        assert new["lookups"] == old["lookups"]  # a property of the filter, not of the data


def test_operation_counter_on_a_known_source():
    src = """
    inline float helper(float a, float b) { return a < b ? a * b : a - b; }  /* 3 ops: < ? * or - */
    float filt(BCL_VOLUME_PARAMS, float3 r) {
        // the comment's + - * are not code
        float s = helper(r.x, r.y) + helper(r.y, 2.0f);
        return fabs(s) * bcl_fetch_a(BCL_VOLUME_ARGS, r) + bcl_edge_b(BCL_VOLUME_ARGS, i, j, 0.5f);
    }
    """
    fns = functions(src)
    assert set(fns) == {"helper", "filt"}
    counts = count_tokens(fns["filt"], fns)
    # helper twice: 2 x (< ? * -) ; filt: + (s), * and + (return); fabs; two lookups
    assert counts["comparison"] == 4 and counts["arithmetic"] == 2 * 2 + 3
    assert counts["builtin"] == 1 and counts["lookups"] == 2


def test_operation_counter_multiplies_loops_out():
    src = """
    inline float twice(float a) { return 2.0f * a; }
    float filt(BCL_VOLUME_PARAMS, float3 r) {
        float s = 0.0f;
        for (int j = 0; j < 4; ++j) {
            for (int k = 1; k < 4; k++)
                s += twice(r.x) * bcl_fetch_a(BCL_VOLUME_ARGS, r);
        }
        for (int j = 2; j < 7; ++j) s += 1.0f;
        return s;
    }
    """
    fns = functions(src)
    assert set(fns) == {"twice", "filt"}
    counts = count_tokens(fns["filt"], fns)
    # 4 x 3 x (+= * and twice's *) + 5 x (+=); loop control not counted; 12 lookups
    assert counts["arithmetic"] == 12 * 3 + 5 and counts["comparison"] == 0
    assert counts["lookups"] == 12


@pytest.mark.parametrize("loop", ["for (int j = 0; j < n; ++j) s += 1.0f;",
                                  "while (s < 1.0f) s += 0.5f;"])
def test_operation_counter_refuses_loops_of_unknown_length(loop):
    fns = functions(f"float filt(float s, int n) {{ {loop} return s; }}")
    with pytest.raises(ValueError, match="cannot count"):
        count_tokens(fns["filt"], fns)


def test_device_that_cannot_hold_a_dataset_is_skipped(device, monkeypatch):
    small = bcl.Device(device.cl_device)
    from dataclasses import replace

    small.limits = replace(small.limits, max_mem_alloc=3 << 20)  # ML fits (2 MiB), a big one not
    big = rep.Dataset(
        "big",
        "big",
        bcl.BCCVolume(np.zeros((100, 100, 100)), np.ones((100, 100, 100))),
        0.5,
        "zeros and ones",
    )
    r = rep.measure(
        small,
        [big],
        ["bspline-linear"],
        rep.Settings(size=(16, 16), frames=1, storages=("buffer",)),
        progress=False,
    )
    assert r.data["complete"]
    reasons = [s["reason"] for s in r.data["skipped"] if s["dataset"] == "big"]
    assert reasons and "MiB" in reasons[0]
    assert r.data["filters"]["bspline-linear"]["fps"] == {}


def test_ctrl_c_leaves_what_was_finished(device, tmp_path, monkeypatch):
    calls = []
    real = rep.Report.accuracy

    def accuracy(self, name, ds, prefiltered=False):
        if calls:
            raise KeyboardInterrupt
        calls.append(name)
        real(self, name, ds, prefiltered)

    monkeypatch.setattr(rep.Report, "accuracy", accuracy)
    r = rep.measure(
        device,
        rep.load_datasets("ml"),
        ["bspline-linear", "dc-linear"],
        rep.Settings(size=(32, 32), frames=1),
        progress=False,
    )
    assert r.data["interrupted"] and not r.data["complete"]
    assert (
        "rmse" in r.data["filters"]["bspline-linear"]
        and "rmse" not in r.data["filters"]["dc-linear"]
    )
    write_report(r, tmp_path)
    assert "Incomplete" in (tmp_path / "report.md").read_text()
    assert json.loads((tmp_path / "report.json").read_text())["interrupted"]


def test_all_devices_writes_one_folder_each(tmp_path):
    assert (
        main(
            [
                "report",
                "--all-devices",
                "--datasets",
                "ml",
                "--filters",
                "bspline-linear",
                "--size",
                "16x16",
                "--frames",
                "1",
                "--out",
                str(tmp_path),
                "--no-progress",
            ]
        )
        == 0
    )
    folders = [p for p in tmp_path.iterdir() if p.is_dir()]
    assert len(folders) == len(bcl.list_devices())
    assert all((p / "report.json").is_file() for p in folders)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--datasets", "ml,nosuch"], "unknown dataset 'nosuch'; valid: ml, stent"),
        (["--filters", "box-linear,cubic"], "unknown filter 'cubic'; valid filters: box-nearest"),
        (["--storage", "texture"], "unknown storage 'texture'"),
        (["--frames", "0"], "must be positive"),
    ],
)
def test_bad_report_input(args, message, tmp_path, capsys):
    assert main(["report", "--quick", "--out", str(tmp_path / "r"), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "r" / "report.json").exists()


def test_a_file_on_another_lattice_is_refused_in_one_line(tmp_path, capsys):
    """--datasets PATH of an FCC file: the report's datasets are BCC volumes (their other
    lattices are twins the report makes), so one line naming the file and its lattice."""
    path = tmp_path / "fcc.bcc.zarr"
    bcl.save(bcl.datasets.marschner_lobb(4, lattice="fcc"), path)
    assert main(["report", "--quick", "--datasets", str(path), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert f"{path} holds a volume on the FCC lattice; the report needs a BCC volume" in err
    assert err.count("\n") == 1 and not (tmp_path / "r" / "report.json").exists()


def test_unwritable_report_folder(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    for out in (blocker, blocker / "sub"):
        assert main(["report", "--quick", "--out", str(out)]) == 2
        assert "cannot" in capsys.readouterr().err
    assert blocker.read_text() == "not a folder"


def test_ctrl_c_on_the_command_line(tmp_path):
    """SIGINT once the measuring has begun: exit 130, DIR holds the report of what was done."""
    import signal
    import subprocess

    proc = subprocess.Popen(
        interruptible_bcl("report", "--datasets", "ml", "--filters", "box-linear,dc-linear",
                          "--size", "256x256", "--frames", "20", "--out", str(tmp_path),
                          "--progress"),
        stderr=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    seen = ""
    while "fps" not in seen:  # the progress bar names the task it is on
        ch = proc.stderr.read(1)
        assert ch, f"report ended before it was interrupted: {seen[-300:]}"
        seen += ch
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-500:]
    assert "interrupted" in out
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["interrupted"] and not data["complete"]
    assert all(f["lookups"] > 0 for f in data["filters"].values())  # done before the signal
    assert "Incomplete" in (tmp_path / "report.md").read_text()


def test_prefiltered_cc_tricubic_agrees_with_scipy_spline_interpolation(quick):
    """The report's prefiltered cc-tricubic row against scipy's cubic spline interpolation of
    the same 81^3 grid (its own prefilter; 'reflect' extends the coefficients the way the
    kernel's clamp-to-edge does), at the report's own points."""
    from scipy.ndimage import map_coordinates

    _, data = quick
    cc = bcl.datasets.marschner_lobb_cc(81)
    pts = ml_points(data["settings"]["points"], data["settings"]["seed"])
    r = world_to_index(pts, cc.origin, cc.spacing)
    values = map_coordinates(cc.a.astype(np.float64), r[:, ::-1].T, order=3, mode="reflect")
    rmse = np.sqrt(np.mean((values - bcl.signals.marschner_lobb(*pts.T)) ** 2))
    got = data["filters"]["cc-tricubic"]["prefiltered"]
    assert got["method"] == "interpolating"
    assert got["rmse"]["ml"] == pytest.approx(rmse, rel=0.02)

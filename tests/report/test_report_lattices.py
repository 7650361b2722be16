"""The report's lattice sweep ("Error against samples on CC, BCC and FCC"): matched sample
counts, RMS errors against an independent float64 computation, the CSV, report.md and the
plot. A quick report's sweep tasks alone, for one filter of CC and of BCC (and so both FCC
ones), written out as `bcl report` writes its folder: the sample programs of those four
filters, which tests/filters builds too; the whole quick report (tests/report/conftest.py)
runs the same tasks for every filter."""
import csv
import warnings

import numpy as np
import pytest

import bcl
from bcl.filters.registry import filters_for
from bcl.report import lattices
from bcl.report.files import write_report
from bcl.report.measure import Report, Settings
from support.references import reference, world_to_index

QUICK_BCC_EDGES = [16, 32]          # the quick report's BCC edges, written out
COSETS = {"cc": 1, "bcc": 2, "fcc": 4}
FILTERS = ["cc-trilinear", "box-linear"]


@pytest.fixture(scope="module")
def sweep_report(tmp_path_factory, device):
    """(folder, report.json's data) of a quick report over FILTERS and no dataset, of which
    only the sweep ran."""
    with pytest.MonkeyPatch.context() as patch:   # a tenth of the points: seconds
        patch.setattr(lattices, "SWEEP_POINTS", 20_000)
        report = Report(device, [], FILTERS, Settings(quick=True))
    assert report.data["lattice_sweep"]["points"] == 20_000
    tasks = [t for t in report.tasks() if t.what == "lattice sweep"]
    assert [t.filter for t in tasks] == [*FILTERS, *filters_for("fcc")]
    for task in tasks:
        task.run()
    out = tmp_path_factory.mktemp("sweep")
    with warnings.catch_warnings():   # fps.png of no dataset has nothing to label
        warnings.simplefilter("ignore", UserWarning)
        write_report(report, out)
    return out, report.data


def test_every_filter_of_every_lattice_at_matched_counts(sweep_report):
    _, data = sweep_report
    sweep = data["lattice_sweep"]
    assert set(sweep["filters"]) == set(data["filters"]) | set(filters_for("fcc"))
    assert sweep["edges"]["bcc"] == QUICK_BCC_EDGES
    for name, f in sweep["filters"].items():
        lat = f["lattice"]
        assert lat == bcl.FILTERS[name].lattice
        assert f["samples"] == [COSETS[lat] * n**3 for n in f["edges"]]
        for n_bcc, samples in zip(QUICK_BCC_EDGES, f["samples"], strict=True):
            # about as many samples as BCC's (CC 20^3 = 8,000 and FCC 13^3 x 4 = 8,788
            # against 8,192): within 8%
            assert abs(samples / (2 * n_bcc**3) - 1) < 0.08, (name, samples)
        assert all(np.isfinite(f["rmse"])) and all(e > 0 for e in f["rmse"])


@pytest.mark.parametrize("name", ["cc-trilinear", "box-linear", "fcc-trilinear",
                                  "fcc-tricubic"])
def test_sweep_errors_agree_with_an_independent_computation(sweep_report, name):
    """At the first count: the float64 reference filter on the same signal, at the points
    drawn as the report states (its box written out: [-1, 1]^3 shrunk by the coarsest
    spacing, FCC's 2 / (13 - 1))."""
    _, data = sweep_report
    sweep = data["lattice_sweep"]
    f = sweep["filters"][name]
    vol = bcl.datasets.marschner_lobb(f["edges"][0], lattice=f["lattice"])
    margin = 2 / (13 - 1)
    assert sweep["box"] == pytest.approx([-1 + margin, 1 - margin], rel=1e-12)
    pts = np.random.default_rng(sweep["seed"]).uniform(-1 + margin, 1 - margin,
                                                       size=(sweep["points"], 3))
    values = reference(name, vol, world_to_index(pts, vol.origin, vol.spacing))
    err = values - bcl.signals.marschner_lobb(*pts.T)
    assert f["rmse"][0] == pytest.approx(np.sqrt(np.mean(err**2)), rel=2e-3)


def test_the_csv_the_markdown_and_the_plot_hold_the_sweep(sweep_report):
    out, data = sweep_report
    sweep = data["lattice_sweep"]
    rows = list(csv.DictReader((out / "lattices.csv").open()))
    assert len(rows) == sum(len(f["rmse"]) for f in sweep["filters"].values())
    for r in rows:
        f = sweep["filters"][r["filter"]]
        k = f["edges"].index(int(r["edge"]))
        assert float(r["rmse"]) == pytest.approx(f["rmse"][k], rel=1e-12)
        assert int(r["matched"]) == 2 * sweep["edges"]["bcc"][k] ** 3
    md = (out / "report.md").read_text().split("## Error against samples")[1]
    for k, n in enumerate(QUICK_BCC_EDGES):   # the best filter of each lattice, named
        line = next(x for x in md.splitlines() if x.startswith(f"- about {2 * n**3:,} "))
        for lat in COSETS:
            mine = {m: f["rmse"][k] for m, f in sweep["filters"].items() if f["lattice"] == lat}
            best = min(mine, key=mine.get)
            assert f"{lat.upper()} {best} (RMS {mine[best]:.3g}" in line
    assert (out / "lattices.png").stat().st_size > 0

"""Table 2 in every mode and the comparison sheets (issue 10, item 8): a cell for every
filter, dataset, mode and storage, positive and finite, the same in report.json,
table2.csv and report.md; each sheet's tiles are bcl.render's frames with the documented
settings, rendered here independently. Timings are not asserted."""
import csv

import numpy as np
import pytest

import bcl
from bcl.files.images import read_image
from support.report_settings import CAMERA, QUICK_FILTERS, documented, ml_volumes, volume_of

MODES = ("iso", "dvr", "mip")
LABEL_HEIGHT = 28   # labelled_sheet's band of names above the tiles
BACKGROUND = 0.08   # labelled_sheet's grey, under each premultiplied frame
# an 8-bit PNG rounds each channel to the nearest 1/255; the frames themselves are the same
# on a device (the report renders what bcl.render renders), so only float noise on top
PNG_ATOL = 0.5 / 255 + 1e-5
DATASETS = {"ml": "ML 64^3x2", "stent": "stent CT"}


def volumes(key):
    """The dataset's volumes by lattice (ML has a twin on CC and on FCC, the stent none) and
    its iso-value."""
    if key == "ml":
        return ml_volumes(), 0.5
    return {"bcc": bcl.datasets.stent()}, 10.0


def names(key):
    """The tiles of a dataset's sheet, in order: analytic where the signal is known, then the
    filters that have a volume to render."""
    lattices = ("bcc", "cc", "fcc") if key == "ml" else ("bcc",)
    return ["analytic"] * (key == "ml") + [
        n for n in QUICK_FILTERS if bcl.FILTERS[n].lattice in lattices]


def test_table2_has_every_filter_dataset_and_mode(quick):
    out, data = quick
    storages = data["settings"]["storages"]
    t2 = {(r["dataset"], r["mode"], r["storage"], r["filter"]): r["fps"]
          for r in csv.DictReader((out / "table2.csv").open())}
    md = (out / "report.md").read_text().split("## Table 2")[1].split("\n## ")[0]
    for key, label in DATASETS.items():
        for mode in MODES:
            for st in storages:
                row = f"| {label} | {mode} | {st} |"
                line = next(x for x in md.splitlines() if x.startswith(row))
                cells = line.strip("| ").split(" | ")[3:3 + len(data["filters"])]
                for name, cell in zip(data["filters"], cells, strict=True):
                    fps = data["filters"][name]["fps_by_mode"].get(mode, {}).get(st, {}).get(key)
                    if name in names(key):
                        assert fps > 0 and np.isfinite(fps), (key, mode, st, name)
                        assert float(t2[label, mode, st, name]) == pytest.approx(fps, rel=1e-12)
                        # two decimals, or three significant digits below 1 fps (a slow
                        # or loaded machine: 0.0686 would print as 0.07)
                        assert cell == (f"{fps:.2f}" if fps >= 1 else f"{fps:.3g}")
                    else:   # cc-*, fcc-* on the stent: no twin, said once under Skipped
                        assert fps is None and t2[label, mode, st, name] == "" and cell == "-"
    for name, f in data["filters"].items():   # iso's numbers are also where they always were
        assert f["fps_by_mode"]["iso"] == f["fps_by_storage"], name
        assert f["fps"] == f["fps_by_storage"][storages[0]], name


@pytest.mark.parametrize("key", DATASETS)
@pytest.mark.parametrize("mode", ["dvr", "mip"])
def test_sheet_tiles_are_the_documented_frames(quick, key, mode):
    out, data = quick
    size = tuple(data["settings"]["size"])
    vols, iso = volumes(key)
    bcc = vols["bcc"]
    assert data["datasets"][key]["iso"] == iso
    sheet = read_image(out / "sheets" / f"{key}_{mode}.png")
    tiles = names(key)
    assert sheet.shape[:2] == (LABEL_HEIGHT + size[1], len(tiles) * size[0])
    camera = bcl.Camera.framing(bcc.bounds, *CAMERA[key])
    for i, name in enumerate(tiles):
        img = bcl.render(volume_of(name, vols), name, mode=mode, camera=camera, size=size,
                         **documented(mode, iso, bcc))
        want = np.clip(img[..., :3] + (1 - img[..., 3:]) * BACKGROUND, 0, 1)
        tile = sheet[LABEL_HEIGHT:, i * size[0]:(i + 1) * size[0], :3]
        assert np.abs(tile - want).max() <= PNG_ATOL, (key, mode, name)


def test_table2_has_a_row_for_every_fcc_filter():
    """`--filters all` takes every filter of the registry, FCC's included (Table 2's FCC rows
    join as filters are added), in the registry's order."""
    from bcl.filters.registry import filters_for
    from bcl.report.measure import parse_filters

    every = parse_filters("all")
    assert sorted(every) == sorted(bcl.FILTERS)
    assert [n for n in every if bcl.FILTERS[n].lattice == "fcc"] == filters_for("fcc")
    assert filters_for("fcc")   # the registry holds FCC filters


def test_fcc_rows_time_ml_on_fcc(quick):
    """The FCC filter's Table 2 rows: ML on FCC at 51^3 x 4 samples in every mode, beside
    the BCC rows in the same group; none on the stent (no FCC twin)."""
    out, data = quick
    fcc = [n for n in data["filters"] if bcl.FILTERS[n].lattice == "fcc"]
    assert fcc
    rows = list(csv.DictReader((out / "table2.csv").open()))
    for name in fcc:
        assert data["filters"][name]["samples"] == {"ml": 4 * 51**3}
        mine = {(r["dataset"], r["mode"]): r["fps"] for r in rows if r["filter"] == name}
        for mode in MODES:
            assert float(mine[DATASETS["ml"], mode]) > 0, (name, mode)
            assert mine[DATASETS["stent"], mode] == "", (name, mode)

"""The report's tables, each declared once as its columns: the CSV header (`key`), the
markdown header (`title` and `unit`), how a markdown cell writes the number (`show`) and where
the value comes from (`get`). The CSV files and report.md are both made from these, so their
headers and numbers cannot disagree; the CSV keeps every value whole."""
from __future__ import annotations

import csv
import io
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

from .measure import IMAGE_MODES

MISSING = "-"


def number(value: Any, digits: int = 2) -> str:
    """A markdown cell: `digits` decimals, three significant digits below 1, `MISSING` for a
    value not measured; whole numbers with thousands separators; text as it is."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return MISSING
    if isinstance(value, float):
        if math.isinf(value):
            return "inf"
        return f"{value:.{digits}f}" if abs(value) >= 1 or value == 0 else f"{value:.3g}"
    return f"{value:,}" if isinstance(value, int) else str(value)


def ratio(value: float | None) -> str:
    """A ratio of two frame rates: always two decimals, so the ratios line up."""
    return MISSING if value is None else f"{value:.2f}"


def upper(value: str | None) -> str:
    return (value or "").upper()


class Entry(NamedTuple):
    """What one row is made from: a filter's record in report.json (`f`, named `name`), and
    where a table has them, its dataset (key and record), mode, storage and the same row's
    box-nearest frame rate."""
    name: str
    f: dict
    key: str = ""
    dataset: dict | None = None
    mode: str = ""
    storage: str = ""
    base_fps: float | None = None


@dataclass(frozen=True)
class Column:
    """One column of a table: `key` heads it in the CSV file, `title` (and `unit`) in
    report.md, where `show` writes its values; `get` takes the value from an `Entry`. A
    title may name `{storage}`, the report's first storage."""
    key: str
    title: str
    get: Callable[[Entry], Any]
    unit: str = ""
    show: Callable[[Any], str] = number

    def heading(self, data: dict) -> str:
        title = self.title.format(storage=data["settings"]["storages"][0])
        return f"{title} {self.unit}" if self.unit else title


@dataclass(frozen=True)
class Table:
    """A table of the report: its CSV file, its columns, and the entries of its rows."""
    csv_name: str
    columns: tuple[Column, ...]
    entries: Callable[[dict], Iterable[Entry]]

    def column(self, key: str) -> Column:
        return next(c for c in self.columns if c.key == key)

    def rows(self, data: dict) -> list[dict]:
        """The rows as {key: value}, in the columns' order (what the CSV holds)."""
        return [{c.key: c.get(e) for c in self.columns} for e in self.entries(data)]

    def csv(self, data: dict) -> str:
        """The CSV file: a header of the keys, then every row, a missing value empty (and
        nothing at all for a table without rows)."""
        rows, buf = self.rows(data), io.StringIO()
        if rows:
            writer = csv.writer(buf, lineterminator="\n")
            writer.writerow([c.key for c in self.columns])
            writer.writerows([("" if v is None else v) for v in r.values()] for r in rows)
        return buf.getvalue()

    def markdown(self, data: dict, rows: list[dict], keys: Sequence[str] | None = None
                 ) -> list[str]:
        """A markdown table of `rows` (from `rows`) in the columns `keys` (all by default)."""
        columns = [self.column(k) for k in keys] if keys else list(self.columns)
        return markdown_table([c.heading(data) for c in columns],
                              [[c.show(r[c.key]) for c in columns] for r in rows])


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    """Lines of a markdown table of cells already written."""
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(r) + " |" for r in rows)]


def _field(name: str) -> Callable[[Entry], Any]:
    return lambda e: e.f.get(name)


def _per_dataset(name: str) -> Callable[[Entry], Any]:
    """A measurement recorded per dataset: f[name][dataset key]."""
    return lambda e: e.f.get(name, {}).get(e.key)


def _gradient(stat: str, kind: str = "gradient") -> Callable[[Entry], Any]:
    """An angular error of the central-difference gradient ("gradient") or of the filter's
    exact one ("exact_gradient")."""
    return lambda e: e.f.get(kind, {}).get(e.key, {}).get(stat)


def _image(measure: str) -> Callable[[Entry], Any]:
    return lambda e: e.f["images"].get(e.mode, {}).get(e.key, {}).get(measure)


def _label(e: Entry) -> str:
    return e.dataset["label"]


def _filters(data: dict) -> list[Entry]:
    return [Entry(name, f) for name, f in data["filters"].items()]


def _fps_entries(data: dict) -> list[Entry]:
    """Per storage, dataset and mode (the modes each dataset has frame settings for), every
    filter, with box-nearest's frame rate in the same row."""
    out = []
    for storage in data["settings"]["storages"]:
        for key, ds in data["datasets"].items():
            for mode in ds["frame_settings"]:
                fps = {n: f["fps_by_mode"].get(mode, {}).get(storage, {}).get(key)
                       for n, f in data["filters"].items()}
                out += [Entry(name, data["filters"][name], key, ds, mode, storage,
                              fps.get("box-nearest")) for name in fps]
    return out


def _fps(e: Entry) -> float | None:
    return e.f["fps_by_mode"].get(e.mode, {}).get(e.storage, {}).get(e.key)


def _ratio_to_box_nearest(e: Entry) -> float | None:
    v = _fps(e)
    return v / e.base_fps if v and e.base_fps else None


def _accuracy_entries(data: dict) -> list[Entry]:
    """Per dataset with an analytic signal, every filter, then every prefiltered one."""
    out = []
    for key, ds in data["datasets"].items():
        if not ds["analytic"]:
            continue
        variants = list(data["filters"].items())
        variants += [(f"{n} prefiltered ({f['prefiltered']['method']})",   # its own images
                      {**f, "psnr_db": {}, "ssim": {}, **f["prefiltered"]})
                     for n, f in data["filters"].items() if "prefiltered" in f]
        out += [Entry(name, f, key, ds) for name, f in variants]
    return out


def _image_entries(data: dict) -> list[Entry]:
    """Per dataset with an analytic signal, every filter in every mode it was rendered in."""
    return [Entry(name, f, key, ds, mode)
            for key, ds in data["datasets"].items() if ds["analytic"]
            for name, f in data["filters"].items()
            for mode in IMAGE_MODES if mode in ds["frame_settings"]]


def _sweep_entries(data: dict) -> list[Entry]:
    """Per filter of the lattice sweep (bcl.report.lattices), one row per matched sample
    count: `f` holds that count's lattice, BCC count matched, samples, edge and error."""
    sweep = data.get("lattice_sweep", {})
    bcc = [2 * n**3 for n in sweep.get("edges", {}).get("bcc", [])]
    return [Entry(name, {"lattice": f["lattice"], "matched": m, "samples": s, "edge": n,
                         "rmse": e})
            for name, f in sweep.get("filters", {}).items()
            for m, n, s, e in zip(bcc, f["edges"], f["samples"], f["rmse"])]


DATASET = Column("dataset", "dataset", _label)
FILTER = Column("filter", "filter", lambda e: e.name)
MODE = Column("mode", "mode", lambda e: e.mode)

TABLE1 = Table("table1.csv", (
    FILTER,
    Column("lookups", "lookups (measured)", _field("lookups")),
    Column("lookups_in_source", "lookups in source",
           lambda e: e.f.get("operations", {}).get("lookups")),
    Column("arithmetic_ops", "arithmetic ops", lambda e: e.f.get("operations", {}).get("total")),
    Column("of_which_comparisons", "of which comparisons",
           lambda e: e.f.get("operations", {}).get("comparison")),
    Column("paper_lookups", "paper: lookups", lambda e: (e.f.get("paper") or {}).get("lookups")),
    Column("paper_complexity", "paper: complexity",
           lambda e: (e.f.get("paper") or {}).get("complexity")),
), _filters)

TABLE2 = Table("table2.csv", (
    DATASET,
    MODE,
    Column("storage", "storage", lambda e: e.storage),
    FILTER,
    Column("fps", "fps", _fps),
    Column("ratio_to_box_nearest", "ratios to box-nearest", _ratio_to_box_nearest, show=ratio),
), _fps_entries)

ACCURACY = Table("accuracy.csv", (
    DATASET,
    FILTER,
    Column("lattice", "lattice", _field("lattice"), show=upper),
    Column("lookups", "lookups", _field("lookups")),
    Column("samples", "samples", _per_dataset("samples")),
    Column("fps", "fps ({storage})", _per_dataset("fps")),
    Column("rmse", "RMS error", _per_dataset("rmse")),
    Column("max_error", "max error", _per_dataset("max_error")),
    Column("gradient_mean_deg", "gradient mean", _gradient("mean_deg"), unit="deg"),
    Column("gradient_rms_deg", "gradient RMS", _gradient("rms_deg"), unit="deg"),
    Column("gradient_p95_deg", "gradient p95", _gradient("p95_deg"), unit="deg"),
    Column("exact_gradient_mean_deg", "exact gradient mean",
           _gradient("mean_deg", "exact_gradient"), unit="deg"),
    Column("exact_gradient_rms_deg", "exact gradient RMS",
           _gradient("rms_deg", "exact_gradient"), unit="deg"),
    Column("exact_gradient_p95_deg", "exact gradient p95",
           _gradient("p95_deg", "exact_gradient"), unit="deg"),
    Column("psnr_db", "PSNR", _per_dataset("psnr_db"), unit="dB"),
    Column("ssim", "SSIM", _per_dataset("ssim")),
), _accuracy_entries)

IMAGES = Table("images.csv", (
    DATASET,
    FILTER,
    MODE,
    Column("psnr_db", "PSNR", _image("psnr_db"), unit="dB"),
    Column("ssim", "SSIM", _image("ssim")),
), _image_entries)

LATTICE_SWEEP = Table("lattices.csv", (
    FILTER,
    Column("lattice", "lattice", _field("lattice"), show=upper),
    Column("matched", "matched to BCC", _field("matched"), unit="samples"),
    Column("samples", "samples", _field("samples")),
    Column("edge", "samples per axis per coset", _field("edge")),
    Column("rmse", "RMS error", _field("rmse")),
), _sweep_entries)

TABLES = (TABLE1, TABLE2, ACCURACY, IMAGES, LATTICE_SWEEP)

"""Each report table is one column specification (bcl.report.tables) that both writers
follow: in the files `bcl report --quick` wrote, every CSV header is its columns' keys, every
markdown header their headings, and every number of report.md is the CSV's value written
the way its column says."""
import csv
import itertools

import pytest

from bcl.report.files import ACCURACY_KEYS, GROUP_KEYS, LATTICE_BUYS_KEYS
from bcl.report.tables import ACCURACY, IMAGES, LATTICE_SWEEP, TABLE1, TABLE2, TABLES


def parse(text: str):
    """A CSV cell back as the value it was written from: empty is None, then an int, a
    float (inf and nan included), or the text."""
    if text == "":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def csv_rows(out, table) -> tuple[list[str], list[dict]]:
    with (out / table.csv_name).open() as f:
        reader = csv.reader(f)
        header = next(reader)
        return header, [{k: parse(v) for k, v in zip(header, row, strict=True)}
                        for row in reader]


def md_tables(out, section: str) -> list[tuple[list[str], list[list[str]]]]:
    """The markdown tables (header, rows of cells) under the report.md heading that starts
    with `section`, in order."""
    text = (out / "report.md").read_text().split(f"\n## {section}")[1].split("\n## ")[0]
    tables = []
    for is_table, block in itertools.groupby(text.splitlines(), lambda x: x.startswith("|")):
        if is_table:
            cells = [x.strip("| ").split(" | ") for x in block]
            tables.append((cells[0], cells[2:]))    # after the header, its --- line
    return tables


def shown(table, data, keys, row: dict) -> list[str]:
    return [table.column(k).show(row[k]) for k in keys]


def headings(table, data, keys) -> list[str]:
    return [table.column(k).heading(data) for k in keys]


def test_every_csv_header_is_its_columns_keys(quick):
    out, data = quick
    for table in TABLES:
        header, rows = csv_rows(out, table)
        assert header == [c.key for c in table.columns], table.csv_name
        assert rows, table.csv_name          # the quick report fills every table


@pytest.mark.parametrize("table, section, keys", [
    (TABLE1, "Table 1", None),
    (ACCURACY, "Accuracy", ACCURACY_KEYS),
    (ACCURACY, "What each lattice buys", LATTICE_BUYS_KEYS),
    (LATTICE_SWEEP, "Error against samples", None),
])
def test_a_markdown_table_is_its_csv_rows_as_the_columns_write_them(quick, table, section,
                                                                      keys):
    out, data = quick
    keys = keys or [c.key for c in table.columns]
    _, rows = csv_rows(out, table)
    (header, cells), *_ = md_tables(out, section)
    assert header == headings(table, data, keys)
    assert cells == [shown(table, data, keys, r) for r in rows]


def test_table2_in_markdown_is_table2_csv_one_row_per_dataset_mode_and_storage(quick):
    out, data = quick
    _, rows = csv_rows(out, TABLE2)
    (header, cells), (paper_header, _) = md_tables(out, "Table 2")
    ratio = TABLE2.column("ratio_to_box_nearest")
    assert header == [*headings(TABLE2, data, GROUP_KEYS), *data["filters"],
                      ratio.heading(data)]
    assert paper_header[0] == TABLE2.column("dataset").heading(data)
    assert paper_header[-1] == ratio.heading(data)
    by_group = {tuple(line[:len(GROUP_KEYS)]): line for line in cells}
    assert len(by_group) * len(data["filters"]) == len(rows)
    for r in rows:
        line = by_group[tuple(shown(TABLE2, data, GROUP_KEYS, r))]
        i = list(data["filters"]).index(r["filter"])
        assert line[len(GROUP_KEYS) + i] == TABLE2.column("fps").show(r["fps"])
        assert line[-1].split(" / ")[i] == ratio.show(r["ratio_to_box_nearest"])


def test_images_in_markdown_are_images_csv_one_row_per_dataset_and_filter(quick):
    out, data = quick
    _, rows = csv_rows(out, IMAGES)
    (header, cells), = md_tables(out, "Images in every mode")
    modes = list(dict.fromkeys(r["mode"] for r in rows))
    measures = [IMAGES.column(k) for k in ("psnr_db", "ssim")]
    assert header == [*headings(IMAGES, data, ("dataset", "filter")),
                      *(f"{m} {c.heading(data)}" for m in modes for c in measures)]
    by_row = {tuple(line[:2]): line for line in cells}
    for r in rows:
        line = by_row[tuple(shown(IMAGES, data, ("dataset", "filter"), r))]
        for j, c in enumerate(measures):
            assert line[2 + 2 * modes.index(r["mode"]) + j] == c.show(r[c.key])


# "What each lattice buys": the measures its answer ranks, written out (higher is better?)
WINNER_MEASURES = {"rmse": False, "gradient_mean_deg": False, "gradient_rms_deg": False,
                   "gradient_p95_deg": False, "ssim": True, "lookups": False, "fps": True}


def test_each_lattice_buys_answers_from_its_own_numbers(quick):
    """Per measure, the answer names each lattice's best filter (prefiltered rows included)
    and the winning lattice, found here from accuracy.csv by brute force."""
    out, data = quick
    _, rows = csv_rows(out, ACCURACY)
    section = (out / "report.md").read_text().split("\n## What each lattice buys")[1]
    section = section.split("\n## ")[0]
    assert {r["lattice"] for r in rows} == {"bcc", "cc", "fcc"}
    for key, higher in WINNER_MEASURES.items():
        heading = ACCURACY.column(key).heading(data)
        line = next(x for x in section.splitlines()
                    if x.startswith(f"- **ML 64^3x2**, {heading} ("))
        sign = -1 if higher else 1
        best = {}
        for lat in ("bcc", "cc", "fcc"):
            mine = [r for r in rows if r["lattice"] == lat and r[key] is not None]
            best[lat] = min(sign * r[key] for r in mine)
            names = [r["filter"] for r in mine if sign * r[key] == best[lat]]
            assert any(f"{lat.upper()} {n} " in line for n in names), (key, lat, line)
        winner = min(best, key=best.get)
        assert f"**{winner.upper()}** wins" in line, (key, line)

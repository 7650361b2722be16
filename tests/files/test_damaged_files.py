"""bcl.load of a damaged BCC file: one ValueError naming what is wrong, never zeros, never a
traceback from `bcl render` (issue 13, items 7 and 11)."""
import json
from pathlib import Path

import numpy as np
import pytest

import bcl
import bcl.cli
from bcl.conversion.pipeline import convert
from support.corpus import DAMAGE, A, B, bcl_attr, good_file, other_values


@pytest.fixture
def good(tmp_path) -> Path:
    return good_file(tmp_path / "v.bcc.zarr")


@pytest.mark.parametrize("kind", DAMAGE)
def test_damaged_file_is_one_clear_error(kind, good, tmp_path, capsys):
    damage, words = DAMAGE[kind]
    damage(good)
    with pytest.raises(ValueError, match="damaged|memory|version") as err:
        bcl.load(good)
    assert words in str(err.value) and str(good) in str(err.value), err.value
    # bcl render says the same in one line, exit 2, and writes no image
    out = tmp_path / "f.png"
    assert bcl.cli.main(["render", str(good), "--out", str(out), "--size", "8x8"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("bcl: error:") and words in err, err
    assert not out.exists()


def test_every_chunk_is_written_even_all_zero_ones(tmp_path):
    """zarr skips chunks that are all the fill value; bcl writes them, so a missing chunk
    file always means damage."""
    zeros = np.zeros((70, 5, 6), np.float32)
    f = bcl.save(bcl.BCCVolume(zeros, zeros), tmp_path / "z.bcc.zarr")
    assert sorted(p.relative_to(f).as_posix() for p in f.rglob("c/*/*/*")) == [
        "a/0/c/0/0/0", "a/0/c/1/0/0", "b/0/c/0/0/0", "b/0/c/1/0/0"]
    assert bcl.load(f).value_range == (0.0, 0.0)


def test_out_of_core_conversion_writes_every_chunk_and_checksums(tmp_path):
    src = tmp_path / "s.npy"
    np.save(src, np.zeros((70, 5, 6), np.float32))
    out = tmp_path / "o.bcc.zarr"
    convert(src, out, out_of_core=True)
    assert len(list(out.rglob("c/*/*/*"))) == 4
    attrs = json.loads((out / "zarr.json").read_text())["attributes"]["bcl"]
    assert set(attrs["checksums"]) == {"a", "b"}
    other_values(out)
    with pytest.raises(ValueError, match="CRC-32"):
        bcl.load(out)


def test_good_files_load_and_older_files_without_checksums_too(good):
    vol = bcl.load(good)
    assert np.array_equal(vol.a, A) and np.array_equal(vol.b, B)
    bcl_attr(lambda a: a.pop("checksums"))(good)
    assert np.array_equal(bcl.load(good).b, B)

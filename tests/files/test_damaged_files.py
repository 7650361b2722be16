"""bcl.load of a damaged BCC file: one ValueError naming what is wrong, never zeros, never a
traceback from `bcl render` (issue 13, items 7 and 11)."""
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import zarr

import bcl
import bcl.cli
from bcl.conversion.pipeline import convert

RNG = np.random.default_rng(7)
A = RNG.random((70, 5, 6)).astype(np.float32)    # two chunks along z
B = RNG.random((70, 5, 6)).astype(np.float32)


@pytest.fixture
def good(tmp_path) -> Path:
    return bcl.save(bcl.BCCVolume(A, B, spacing=0.5), tmp_path / "v.bcc.zarr")


def edit_json(path: Path, change) -> None:
    meta = json.loads(path.read_text())
    change(meta)
    path.write_text(json.dumps(meta))


def bcl_attr(change):
    return lambda f: edit_json(f / "zarr.json", lambda m: change(m["attributes"]["bcl"]))


def first_chunk(f: Path, name: str = "a") -> Path:
    return f / name / "0" / "c" / "0" / "0" / "0"


def truncate(f):
    p = first_chunk(f)
    p.write_bytes(p.read_bytes()[:20])


def garbage(f):
    p = first_chunk(f)
    p.write_bytes(np.random.default_rng(1).bytes(len(p.read_bytes())))


def empty(f):
    first_chunk(f).write_bytes(b"")


def other_values(f):
    """A valid chunk holding other numbers: only the checksum can tell."""
    arr = zarr.open_group(str(f), mode="r+")["b/0"]
    arr[0:1] = arr[0:1] + 1


def huge(f):
    n = [100_000, 100_000, 100_000]
    bcl_attr(lambda a: a.update(shape=n))(f)
    for name in "ab":
        edit_json(f / name / "0" / "zarr.json", lambda m: m.update(shape=n))


def chunk_shape_zero(f):
    edit_json(f / "a" / "0" / "zarr.json", lambda m: m["chunk_grid"]["configuration"].update(
        chunk_shape=[0, 5, 6]))


def ngff(name: str, change):
    """Edit the OME-NGFF multiscales entry of sub-lattice `name` (version 2)."""
    return lambda f: edit_json(f / name / "zarr.json",
                               lambda m: change(m["attributes"]["ome"]["multiscales"]))


def transforms(ms):
    return ms[0]["datasets"][0]["coordinateTransformations"]


DAMAGE = {
    "missing chunk": (lambda f: first_chunk(f).unlink(), "1 of 2 chunk files of array 'a/0'"),
    "missing b/c": (lambda f: shutil.rmtree(f / "b" / "0" / "c"),
                    "2 of 2 chunk files of array 'b/0'"),
    "missing b": (lambda f: shutil.rmtree(f / "b"), "array 'b/0' is missing"),
    "lattice fcc": (bcl_attr(lambda a: a.update(lattice="fcc")), "lattice 'fcc'"),
    "wrong shape": (bcl_attr(lambda a: a.update(shape=[70, 5, 7])), "has shape [70, 5, 6]"),
    "truncated chunk": (truncate, "does not decode"),
    "garbage chunk": (garbage, "does not decode"),
    "empty chunk": (empty, "does not decode"),
    "other values": (other_values, "CRC-32"),
    "no lattice": (bcl_attr(lambda a: a.pop("lattice")), "no 'lattice'"),
    "no spacing": (bcl_attr(lambda a: a.pop("spacing")), "no 'spacing'"),
    "bad spacing": (bcl_attr(lambda a: a.update(spacing=[1, "x", 1])), "spacing [1, 'x', 1]"),
    "zero spacing": (bcl_attr(lambda a: a.update(spacing=[1, 0, 1])), "spacing must be positive"),
    "bad signal": (bcl_attr(lambda a: a.update(signal={"name": "marschner_lobb"})), "signal"),
    "signal a string": (bcl_attr(lambda a: a.update(signal="ml")), "signal 'ml'"),
    "version string": (bcl_attr(lambda a: a.update(version="2")), "whole number"),
    "chunk shape 0": (chunk_shape_zero, "array 'a/0'"),
    "huge shape": (huge, "GiB of memory"),
    "float64 array": (None, "holds float64"),
    # version 2: each sub-lattice's NGFF metadata must place it where the root says
    "b not shifted": (ngff("b", lambda ms: transforms(ms)[1].update(translation=[0, 0, 0])),
                      "sub-lattice 'b' disagrees with the root attributes: its OME-NGFF "
                      "translation (x, y, z) (0.0, 0.0, 0.0), but the bcl attribute gives "
                      "(0.25, 0.25, 0.25)"),
    "a scale": (ngff("a", lambda ms: transforms(ms)[0].update(scale=[1, 1, 1])),
                "scale (x, y, z) (1.0, 1.0, 1.0), but the bcl attribute gives (0.5, 0.5, 0.5)"),
    "a unit": (ngff("a", lambda ms: [ax.update(unit="meter") for ax in ms[0]["axes"]]),
               "unit 'meter', but the bcl attribute gives None"),
    "a rotated": (ngff("a", lambda ms: transforms(ms).append({"type": "rotation"})),
                  "coordinate transformation 'rotation' is not supported"),
    "two multiscales": (ngff("b", lambda ms: ms.append(dict(ms[0], name="copy"))),
                        "holds 2 multiscales images ('b', 'copy')"),
    "no ome": (lambda f: edit_json(f / "a" / "zarr.json", lambda m: m["attributes"].pop("ome")),
               "not an OME-NGFF image"),
}


@pytest.mark.parametrize("kind", DAMAGE)
def test_damaged_file_is_one_clear_error(kind, good, tmp_path, capsys):
    damage, words = DAMAGE[kind]
    if damage is None:      # an array of the wrong type, made by zarr itself
        group = zarr.open_group(str(good), mode="r+")["a"]
        del group["0"]
        group.create_array("0", data=A.astype(np.float64), chunks=(64, 5, 6))
    else:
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

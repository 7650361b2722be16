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


def _chunked(tmp_path) -> Path:
    """A version-2 file of 8 chunks per array and no checksums (so only the chunk check can
    see a missing chunk)."""
    rng = np.random.default_rng(8)
    vol = bcl.BCCVolume(rng.random((128, 70, 70), dtype=np.float32),
                        rng.random((128, 70, 70), dtype=np.float32))
    path = bcl.save(vol, tmp_path / "c.bcc.zarr")
    bcl_attr(lambda a: a.pop("checksums"))(path)
    return path


def test_a_missing_chunk_behind_a_linked_folder_is_still_missing(tmp_path):
    path = _chunked(tmp_path)
    elsewhere = tmp_path / "elsewhere"
    (path / "a" / "0" / "c").rename(elsewhere)
    (path / "a" / "0" / "c").symlink_to(elsewhere, target_is_directory=True)
    last = sorted(elsewhere.rglob("*"))[-1]
    last.unlink()
    with pytest.raises(ValueError, match="1 of 8 chunk files of array 'a/0' are missing"):
        bcl.load(path)


def test_stray_files_do_not_hide_or_miscount_missing_chunks(tmp_path):
    path = _chunked(tmp_path)
    folder = path / "b" / "0"
    (folder / ".DS_Store").write_bytes(b"x")
    (folder / "c" / "notes.txt").write_bytes(b"x")
    for chunk in sorted((folder / "c").rglob("*"))[-3:]:
        if chunk.is_file() and chunk.name != "notes.txt":
            chunk.unlink()
    missing = 8 - sum(1 for q in (folder / "c").rglob("*") if q.is_file()
                      and q.name != "notes.txt")
    with pytest.raises(ValueError, match=f"{missing} of 8 chunk files of array 'b/0'"):
        bcl.load(path)


def test_a_slab_too_large_for_memory_is_refused_before_reading(tmp_path, monkeypatch, capsys):
    """bcl info --check reads slab by slab: one slab of chunks (64 x 70 x 70 floats, 1.2 MiB)
    against 1 MiB free is refused, naming the chunking."""
    import bcl.memory as memory

    path = _chunked(tmp_path)
    monkeypatch.setattr(memory, "available_memory", lambda: 2**20)
    assert bcl.cli.main(["info", str(path), "--check"]) == 2
    assert "one slab of its chunks needs" in capsys.readouterr().err


def test_a_source_that_is_not_an_object_is_damage(tmp_path, capsys):
    path = _chunked(tmp_path)
    bcl_attr(lambda a: a.update(source=["scan.nrrd"]))(path)
    assert bcl.cli.main(["info", str(path)]) == 2
    assert "source ['scan.nrrd']" in capsys.readouterr().err


def _reads_in_flight() -> int:
    """Tasks still pending on zarr's I/O loop (zarr 3 reads a slab's chunks concurrently)."""
    import asyncio

    from zarr.core import sync

    async def count() -> int:
        return sum(1 for t in asyncio.all_tasks() if t is not asyncio.current_task()
                   and not t.done())
    return asyncio.run_coroutine_threadsafe(count(), sync.loop[0]).result(5)


def test_a_slab_of_undecodable_chunks_leaves_no_read_behind(tmp_path, caplog):
    """16 garbage chunks in one slab: the error comes with no read of the slab still in
    flight and none of their errors unretrieved (at exit asyncio printed up to 200 lines of
    `Task was destroyed but it is pending!` / `Future exception was never retrieved` after
    the one error line, in 1 of 12 `info --check` runs and 4 of 12 renders)."""
    import gc

    rng = np.random.default_rng(2)
    path = bcl.save(bcl.BCCVolume(*rng.random((2, 8, 256, 256))), tmp_path / "v.bcc.zarr")
    for chunk in (path / "a" / "0" / "c").rglob("*"):
        if chunk.is_file():
            chunk.write_bytes(rng.bytes(chunk.stat().st_size))
    left = []
    for _ in range(12):
        with pytest.raises(ValueError, match="does not decode"):
            bcl.load(path)
        left.append(_reads_in_flight())
    gc.collect()
    assert left == [0] * 12
    said = [r.getMessage() for r in caplog.records if r.name == "asyncio"]
    assert not said, said[:2]

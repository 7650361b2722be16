"""A reader never sees half of a replacement: `bcl.load` while another thread replaces the
file again and again (`save(force=True)`, the `bcl convert --force` swap) returns the old
volume or the new one, exactly, and never calls the file damaged; a damaged file still is."""
import threading

import numpy as np
import pytest

import bcl
from bcl.files.lattice_file import read
from bcl.files.lattice_file.metadata import open_file

LOADS = 200


def two_volumes():
    """Two 8^3 BCC volumes of the same shape and placement that differ in every sample, so
    only their samples (and the checksums) tell them apart."""
    rng = np.random.default_rng(19)
    return [bcl.BCCVolume(rng.random((8, 8, 8), np.float32), rng.random((8, 8, 8), np.float32))
            for _ in range(2)]


def replace_until(stop: threading.Event, path, volumes, saves: list) -> None:
    while not stop.is_set():
        bcl.save(volumes[len(saves) % 2], path, force=True)
        saves.append(1)


def test_loads_during_force_replacements_see_one_whole_file(tmp_path):
    volumes = two_volumes()
    path = bcl.save(volumes[0], tmp_path / "v.bcc.zarr")
    stop, saves = threading.Event(), []
    writer = threading.Thread(target=replace_until, args=(stop, path, volumes, saves))
    writer.start()
    failures, seen = [], [0, 0]
    try:
        for _ in range(LOADS):
            try:
                vol = bcl.load(path)
            except ValueError as exc:
                failures.append(str(exc))
                continue
            match = [np.array_equal(vol.a, v.a) and np.array_equal(vol.b, v.b)
                     for v in volumes]
            assert any(match), "a load returned neither volume"
            seen[match.index(True)] += 1
    finally:
        stop.set()
        writer.join()
    assert failures == [], f"{len(failures)} of {LOADS} loads failed: {failures[:3]}"
    assert len(saves) > 20 and min(seen) > 0, (len(saves), seen)   # the race was run


def test_a_damaged_file_is_still_damaged_not_reread_forever(tmp_path, monkeypatch):
    path = bcl.save(two_volumes()[0], tmp_path / "v.bcc.zarr")
    (path / "a" / "0" / "c" / "0" / "0" / "0").write_bytes(b"garbage")
    reads = []
    real = read._read_volume
    monkeypatch.setattr(read, "_read_volume", lambda *a: reads.append(1) or real(*a))
    with pytest.raises(ValueError, match="is damaged: a chunk of array 'a/0'"):
        bcl.load(path)
    assert len(reads) == 1


def test_each_write_has_its_own_generation(tmp_path):
    from bcl.conversion.pipeline import convert

    vol = two_volumes()[0]
    path = bcl.save(vol, tmp_path / "v.bcc.zarr")
    np.save(tmp_path / "scan.npy", vol.a)
    generations = [open_file(path).attrs["generation"]]
    bcl.save(vol, path, force=True)
    generations.append(open_file(path).attrs["generation"])
    for out_of_core in (False, True):         # the two paths of bcl convert --force
        convert(tmp_path / "scan.npy", path, out_of_core=out_of_core, force=True)
        generations.append(open_file(path).attrs["generation"])
    assert all(isinstance(g, str) and len(g) == 32 for g in generations)
    assert len(set(generations)) == len(generations), generations

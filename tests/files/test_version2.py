"""BCC file version 2 (issue 14): each sub-lattice an OME-NGFF 0.5 image that the NGFF JSON
schema accepts and ome-zarr opens at its documented world position; version 1 still loads;
`bcl upgrade` rewrites a version-1 file atomically, keeping every root attribute."""
import json
import os
from pathlib import Path

import numpy as np
import pytest
import zarr
from ome_zarr.io import parse_url
from ome_zarr.reader import Reader
from ome_zarr_models.v05.image import Image

import bcl
import bcl.cli
import bcl.files.upgrade
from support.ngff import validator
from support.v1file import crc, write_v1

RNG = np.random.default_rng(14)
SHAPE = (4, 5, 6)                         # (nz, ny, nx)
A = RNG.random(SHAPE).astype(np.float32)
B = RNG.random(SHAPE).astype(np.float32)
SPACING, ORIGIN = (0.5, 0.7, 1.3), (-1.2, 0.3, 2.0)   # (x, y, z)
# world (x, y, z) of sample [k=2, j=3, i=4], by hand: origin + spacing * (i, j, k), and for b
# origin + spacing * (i + 1/2, j + 1/2, k + 1/2)
WORLD_A = (-1.2 + 0.5 * 4, 0.3 + 0.7 * 3, 2.0 + 1.3 * 2)       # (0.8, 2.4, 4.6)
WORLD_B = (-1.2 + 0.5 * 4.5, 0.3 + 0.7 * 3.5, 2.0 + 1.3 * 2.5)  # (1.05, 2.75, 5.25)


@pytest.fixture
def v2(tmp_path) -> Path:
    vol = bcl.BCCVolume(A, B, spacing=SPACING, origin=ORIGIN)
    return bcl.save(vol, tmp_path / "v.bcc.zarr", unit="millimeter")


def attributes(path: Path) -> dict:
    return json.loads((path / "zarr.json").read_text())["attributes"]


def tree(path: Path) -> dict:
    """Every file under path with its bytes: to show that a folder was left as it was."""
    return {p.relative_to(path).as_posix(): p.read_bytes()
            for p in sorted(path.rglob("*")) if p.is_file()}


def test_each_sublattice_is_an_ngff_image_the_schema_and_ome_zarr_models_accept(v2):
    assert attributes(v2)["bcl"]["version"] == 2
    for name in "ab":
        errors = [e.message for e in validator("image").iter_errors(attributes(v2 / name))]
        assert errors == [], (name, errors)
        model = Image.from_zarr(zarr.open_group(str(v2 / name), mode="r"))  # arrays too
        axes = model.ome_attributes.multiscales[0].axes
        assert [(a.name, a.type, a.unit) for a in axes] == [
            ("z", "space", "millimeter"), ("y", "space", "millimeter"),
            ("x", "space", "millimeter")]


@pytest.mark.parametrize("name, world", [("a", WORLD_A), ("b", WORLD_B)])
def test_ome_zarr_opens_each_sublattice_at_its_world_position(v2, name, world):
    (node,) = list(Reader(parse_url(str(v2 / name)))())
    data = np.asarray(node.data[0])
    np.testing.assert_array_equal(data, A if name == "a" else B)
    (transforms,) = node.metadata["coordinateTransformations"]
    scale = next(t["scale"] for t in transforms if t["type"] == "scale")
    shift = next(t["translation"] for t in transforms if t["type"] == "translation")
    zyx = np.asarray(shift) + np.asarray(scale) * np.array([2, 3, 4])   # index [k, j, i]
    np.testing.assert_allclose(zyx[::-1], world, rtol=0, atol=1e-12)


def test_a_cc_file_is_one_ngff_image(tmp_path):
    f = bcl.save(bcl.CCVolume(A, spacing=SPACING, origin=ORIGIN), tmp_path / "c.bcc.zarr")
    assert sorted(p.name for p in f.iterdir()) == ["a", "zarr.json"]
    assert list(validator("image").iter_errors(attributes(f / "a"))) == []
    assert np.array_equal(bcl.load(f).a, A)


def test_an_unknown_unit_is_refused_naming_the_allowed_ones(tmp_path):
    with pytest.raises(ValueError, match="'mm' is not an OME-NGFF space unit.*millimeter"):
        bcl.save(bcl.CCVolume(A), tmp_path / "c.bcc.zarr", unit="mm")
    assert not (tmp_path / "c.bcc.zarr").exists()


def test_version_1_files_still_load(tmp_path):
    f = write_v1(tmp_path / "old.bcc.zarr", {"a": A, "b": B}, SPACING, ORIGIN)
    vol = bcl.load(f)
    assert np.array_equal(vol.a, A) and np.array_equal(vol.b, B)
    assert vol.spacing == SPACING and vol.origin == ORIGIN
    cc = write_v1(tmp_path / "cc.bcc.zarr", {"a": A}, checksums=False)
    assert isinstance(bcl.load(cc), bcl.CCVolume)


def test_shipped_stent_volume_still_loads():
    assert bcl.datasets.stent().lattice == "bcc"


EXTRA = {"space": "LPS", "direction": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
         "a_later_key": {"kept": [1, 2]}, "signal": None}


def test_upgrade_rewrites_in_place_keeping_samples_and_every_root_key(tmp_path, capsys):
    f = write_v1(tmp_path / "old.bcc.zarr", {"a": A, "b": B}, SPACING, ORIGIN, chunk=3,
                 **EXTRA)
    before = attributes(f)["bcl"]
    assert bcl.cli.main(["upgrade", str(f)]) == 0
    assert capsys.readouterr().out.strip() == f"upgraded {f} to version 2"
    after = attributes(f)["bcl"]
    assert len(after.pop("generation")) == 32 and "generation" not in before   # a new write
    assert after == {**before, "version": 2}            # every key kept, unknown ones too
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.bcc.zarr"]   # no leftovers
    assert zarr.open_group(str(f), mode="r")["a/0"].chunks == (3, 3, 3)
    vol = bcl.load(f)
    assert np.array_equal(vol.a, A) and np.array_equal(vol.b, B)
    (node,) = list(Reader(parse_url(str(f / "b")))())
    (transforms,) = node.metadata["coordinateTransformations"]
    assert transforms[1]["translation"][::-1] == pytest.approx(
        (-1.2 + 0.25, 0.3 + 0.35, 2.0 + 0.65))          # origin + spacing / 2
    assert bcl.cli.main(["upgrade", str(f)]) == 0       # twice: nothing to do
    assert "already version 2; nothing to do" in capsys.readouterr().out


def test_upgrade_records_checksums_an_old_file_lacked(tmp_path):
    f = write_v1(tmp_path / "old.bcc.zarr", {"a": A, "b": B}, checksums=False)
    assert bcl.files.upgrade.upgrade(f) is True
    assert attributes(f)["bcl"]["checksums"] == {"a": crc(A), "b": crc(B)}


def test_upgrade_keeps_the_old_file_intact_until_the_new_one_is_complete(tmp_path,
                                                                          monkeypatch):
    f = write_v1(tmp_path / "old.bcc.zarr", {"a": A, "b": B}, SPACING, ORIGIN)
    old = tree(f)
    seen = []

    def fail_at_the_end(arr, step):       # called once the new arrays are written
        seen.append(attributes(f)["bcl"]["version"])     # the name still holds version 1
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(bcl.files.upgrade, "checksum", fail_at_the_end)
    with pytest.raises(OSError, match="disk full"):
        bcl.files.upgrade.upgrade(f)
    assert seen == [1]
    assert tree(f) == old                                  # byte for byte as it was
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.bcc.zarr"]


def not_bcl_zarr(p: Path) -> None:
    zarr.open_group(str(p), mode="w-").create_array("a", shape=(2, 2, 2), dtype="f4")


def damaged_v1(p: Path) -> None:
    write_v1(p, {"a": A, "b": B})
    chunk = p / "b" / "c" / "0" / "0" / "0"
    chunk.write_bytes(chunk.read_bytes()[:10])


def with_extra_file(p: Path) -> None:
    write_v1(p, {"a": A, "b": B})
    (p / "notes.txt").write_text("mine")


REFUSED = {
    "a plain folder": (lambda p: p.mkdir(), "not a bcl volume file"),
    "a zarr group of another tool": (not_bcl_zarr, "not a bcl volume file"),
    "a file": (lambda p: p.write_text("hello"), "not a bcl volume file"),
    "missing": (lambda p: None, "no such volume file"),
    "damaged": (damaged_v1, "does not decode"),
    "other things inside": (with_extra_file, "holds other things too (notes.txt)"),
}


@pytest.mark.parametrize("kind", REFUSED)
def test_upgrade_refuses_anything_but_an_intact_bcl_file_and_changes_nothing(kind, tmp_path,
                                                                            capsys):
    make, words = REFUSED[kind]
    p = tmp_path / "x.bcc.zarr"
    make(p)
    old = tree(p) if p.is_dir() else None
    assert bcl.cli.main(["upgrade", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("bcl: error:") and words in err, err
    if old is not None:
        assert tree(p) == old
    assert [q.name for q in tmp_path.iterdir()] == (["x.bcc.zarr"] if os.path.lexists(p)
                                                    else [])


def test_upgrade_refuses_a_symbolic_link(tmp_path, capsys):
    real = write_v1(tmp_path / "real.bcc.zarr", {"a": A, "b": B})
    link = tmp_path / "link.bcc.zarr"
    link.symlink_to(real)
    assert bcl.cli.main(["upgrade", str(link)]) == 2
    assert "symbolic link" in capsys.readouterr().err
    assert attributes(real)["bcl"]["version"] == 1 and link.is_symlink()

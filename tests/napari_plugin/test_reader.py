"""The napari reader plugin (bcl/napari/), without a display: its npe2 manifest validates,
npe2 finds it through the installed entry point and reads a BCC file into layers `a` and `b`
(an FCC file into c0..c3) that sit where the lattice puts them. napari's own layers check
the placement where napari is installed (it is heavy: `bcl[napari]`, not the test extra).
The folder is not named `napari`: on the tests' path it would pass for the package."""
import subprocess
import sys
from pathlib import Path

import npe2
import numpy as np
import pytest

import bcl
from bcl.napari.reader import get_reader
from support.v1file import write_v1

RNG = np.random.default_rng(5)
SHAPE = (4, 5, 6)
A = RNG.random(SHAPE).astype(np.float32)
B = RNG.random(SHAPE).astype(np.float32)
SPACING, ORIGIN = (0.5, 0.7, 1.3), (-1.2, 0.3, 2.0)                  # (x, y, z)
# world (z, y, x), napari's order, of sample [k=2, j=3, i=4], by hand
WORLD = {"a": (2.0 + 1.3 * 2, 0.3 + 0.7 * 3, -1.2 + 0.5 * 4),
         "b": (2.0 + 1.3 * 2.5, 0.3 + 0.7 * 3.5, -1.2 + 0.5 * 4.5)}


@pytest.fixture
def bcc_file(tmp_path) -> Path:
    vol = bcl.BCCVolume(A, B, spacing=SPACING, origin=ORIGIN)
    return bcl.save(vol, tmp_path / "v.bcc.zarr", unit="millimeter")


def test_npe2_validate_passes_on_the_installed_manifest():
    run = subprocess.run([sys.executable, "-m", "npe2", "validate", "bcl", "--imports"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and "valid" in run.stdout, run.stdout + run.stderr
    manifest = npe2.PluginManifest.from_distribution("bcl")
    (reader,) = manifest.contributions.readers
    assert reader.accepts_directories and reader.filename_patterns == ["*.bcc.zarr"]


def read_with_npe2(path: Path) -> dict:
    """napari's route to a reader: the plugin manager, the manifest, the command."""
    pm = npe2.PluginManager.instance()
    pm.discover()
    layers = npe2.read([str(path)], stack=False, plugin_name="bcl")
    return {kwargs["name"]: (data, kwargs, kind) for data, kwargs, kind in layers}


def world(kwargs: dict, index) -> np.ndarray:
    return np.asarray(kwargs["translate"]) + np.asarray(kwargs["scale"]) * np.asarray(index)


def test_reader_gives_layers_a_and_b_at_their_world_positions(bcc_file):
    layers = read_with_npe2(bcc_file)
    assert sorted(layers) == ["a", "b"]
    for name, want in (("a", A), ("b", B)):
        data, kwargs, kind = layers[name]
        assert kind == "image" and kwargs["units"] == ("millimeter",) * 3
        np.testing.assert_array_equal(np.asarray(data), want)
        np.testing.assert_allclose(world(kwargs, (2, 3, 4)), WORLD[name], rtol=0, atol=1e-12)


def test_napari_layers_place_the_samples_where_the_lattice_does(bcc_file):
    layers_module = pytest.importorskip("napari.layers", reason="napari not installed "
                                        "(pip install 'bcl[napari]')")
    for name, (data, kwargs, _) in read_with_npe2(bcc_file).items():
        layer = layers_module.Image(data, **kwargs)
        np.testing.assert_allclose(layer.data_to_world((2, 3, 4)), WORLD[name], atol=1e-12)


def test_version_1_cc_and_coefficient_files_open_too(tmp_path):
    old = read_with_npe2(write_v1(tmp_path / "old.bcc.zarr", {"a": A, "b": B}, SPACING, ORIGIN))
    np.testing.assert_allclose(world(old["b"][1], (2, 3, 4)), WORLD["b"], atol=1e-12)
    cc = read_with_npe2(bcl.save(bcl.CCVolume(A, spacing=SPACING, origin=ORIGIN),
                                 tmp_path / "cc.bcc.zarr"))
    assert list(cc) == ["a"] and cc["a"][1]["units"] == ("pixel",) * 3
    coef = bcl.BCCVolume(A, B, coefficients_for="cwb-cubic:lam=0.25")
    names = read_with_npe2(bcl.save(coef, tmp_path / "k.bcc.zarr"))
    assert sorted(names) == ["a (coefficients for cwb-cubic:lam=0.25)",
                             "b (coefficients for cwb-cubic:lam=0.25)"]


# FCC's cosets, written out from the lattice's definition: units of h, (x, y, z)
FCC_OFFSETS = {"c0": (0.0, 0.0, 0.0), "c1": (0.0, 0.5, 0.5), "c2": (0.5, 0.0, 0.5),
               "c3": (0.5, 0.5, 0.0)}


def test_an_fcc_file_gives_four_layers_at_their_cosets_positions(tmp_path):
    """c0..c3, each at origin + h * offset (napari's z, y, x), its samples as saved."""
    cosets = [RNG.random(SHAPE).astype(np.float32) for _ in FCC_OFFSETS]
    vol = bcl.FCCVolume(*cosets, spacing=SPACING, origin=ORIGIN)
    layers = read_with_npe2(bcl.save(vol, tmp_path / "f.bcc.zarr", unit="millimeter"))
    assert sorted(layers) == sorted(FCC_OFFSETS)
    for (name, offset), want in zip(FCC_OFFSETS.items(), cosets, strict=True):
        data, kwargs, kind = layers[name]
        assert kind == "image" and kwargs["units"] == ("millimeter",) * 3
        np.testing.assert_array_equal(np.asarray(data), want)
        translate = [o + h * d for o, h, d in zip(ORIGIN, SPACING, offset)][::-1]
        np.testing.assert_allclose(kwargs["translate"], translate, rtol=0, atol=1e-12)
        np.testing.assert_allclose(kwargs["scale"], SPACING[::-1], rtol=0, atol=0)


def test_other_paths_are_left_to_other_readers(tmp_path):
    import zarr
    zarr.open_group(str(tmp_path / "plain.zarr"), mode="w-")
    np.save(tmp_path / "x.npy", A)
    for p in (tmp_path / "plain.zarr", tmp_path / "x.npy", tmp_path / "none.bcc.zarr"):
        assert get_reader(str(p)) is None
    assert get_reader([str(tmp_path / "a"), str(tmp_path / "b")]) is None


def test_a_damaged_file_is_one_clear_error(bcc_file):
    (bcc_file / "b" / "zarr.json").write_text("{}")
    with pytest.raises(ValueError, match="is damaged"):
        get_reader(str(bcc_file))(str(bcc_file))


@pytest.mark.parametrize("kind", ["fifo", "missing"])
def test_a_chunk_that_is_no_regular_file_is_refused_when_the_file_is_opened(tmp_path, kind):
    """napari reads chunks lazily, later: a FIFO chunk blocked that read forever. The reader
    checks every chunk of every level at once, as bcl.load does, and names the damage."""
    import os

    path = tmp_path / "v.bcc.zarr"
    bcl.save(bcl.datasets.marschner_lobb(8), path, levels=2)
    chunk = next(p for p in sorted((path / "b" / "1").rglob("*")) if p.is_file()
                 and p.name != "zarr.json")
    chunk.unlink()
    if kind == "fifo":
        os.mkfifo(chunk)
    with pytest.raises(ValueError, match=r"1 of \d+ chunk files of array 'b/1' are missing"):
        get_reader(str(path))(str(path))

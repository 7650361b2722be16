"""What `bcl.save` puts on disk, field by field and file by file, against the layout as
docs/conversion.md describes it, spelled out here from the volume's own numbers (zarr's JSON
read as JSON, CRC-32s computed with zlib): a BCC file with a two-level pyramid and a CC file.
It pins the files, so that moving the code that writes them cannot change a byte of them."""
import json
import zlib
from pathlib import Path

import numpy as np
import pytest

import bcl

RNG = np.random.default_rng(57)
SPACING, ORIGIN = (0.5, 0.75, 1.25), (1.0, -2.0, 3.5)        # (x, y, z)
CONVENTION = ("a[k, j, i] at origin + spacing * (i, j, k); "
              "b[k, j, i] at origin + spacing * (i + 1/2, j + 1/2, k + 1/2)")
ROOT_KEYS = ["format", "version", "lattice", "shape", "spacing", "origin", "unit", "dtype",
             "convention", "source", "signal", "content", "coefficients_for"]


def meta(path: Path) -> dict:
    return json.loads((path / "zarr.json").read_text())


def crc(data: np.ndarray) -> str:
    return f"{zlib.crc32(np.ascontiguousarray(data, '<f4').tobytes()):08x}"


def files_under(path: Path) -> list[str]:
    return sorted(p.relative_to(path).as_posix() for p in path.rglob("*") if p.is_file())


def expected_image(name: str, offset: float, levels: int, unit: str | None) -> dict:
    """The OME-NGFF 0.5 image of one sub-lattice: per level k, scale spacing * 2^k and the
    translation of its sample [0, 0, 0], both (z, y, x)."""
    axes = [{"name": a, "type": "space", **({"unit": unit} if unit else {})} for a in "zyx"]
    datasets = []
    for k in range(levels):
        h = [s * 2**k for s in SPACING]
        datasets.append({"path": str(k), "coordinateTransformations": [
            {"type": "scale", "scale": h[::-1]},
            {"type": "translation",
             "translation": [o + offset * s for o, s in zip(ORIGIN, h)][::-1]}]})
    return {"version": "0.5",
            "multiscales": [{"name": name, "axes": axes, "datasets": datasets}]}


def expected_array(shape) -> dict:
    """A float32 array in one chunk (the shapes here are under bcl's 64^3 chunks), Blosc zstd
    level 5 with byte shuffle, axes named z, y, x."""
    return {"shape": list(shape), "data_type": "float32",
            "chunk_grid": {"name": "regular", "configuration": {"chunk_shape": list(shape)}},
            "chunk_key_encoding": {"name": "default", "configuration": {"separator": "/"}},
            "fill_value": 0.0,
            "codecs": [{"name": "bytes", "configuration": {"endian": "little"}},
                       {"name": "blosc", "configuration": {
                           "typesize": 4, "cname": "zstd", "clevel": 5, "shuffle": "shuffle",
                           "blocksize": 0}}],
            "attributes": {}, "dimension_names": ["z", "y", "x"], "zarr_format": 3,
            "node_type": "array", "storage_transformers": []}


def check_root(path: Path, vol, lattice: str, unit, source: dict, extra: dict) -> dict:
    """The root group's `bcl` attribute, key by key and in order; returns it."""
    root = meta(path)
    assert (root["zarr_format"], root["node_type"]) == (3, "group")
    attrs = root["attributes"]["bcl"]
    want = {"format": "bcl-volume", "version": 2, "lattice": lattice,
            "shape": list(vol.a.shape), "spacing": list(SPACING), "origin": list(ORIGIN),
            "unit": unit, "dtype": "float32", "convention": CONVENTION, "source": source,
            "signal": None, "content": "samples", "coefficients_for": None}
    assert list(attrs) == ROOT_KEYS + ["statistics", *extra, "checksums", "generation"]
    assert {k: attrs[k] for k in ROOT_KEYS} == want
    assert {k: attrs[k] for k in extra} == extra
    stats = attrs["statistics"]
    assert stats["value_range"] == [float(vol.a.min()), float(vol.a.max())]
    assert stats["percentiles"] == [0.5, 99.5] and stats["iso_method"] == "otsu"
    assert stats == vol.statistics.to_json()      # the volume's own, recorded as they are
    g = attrs["generation"]
    assert len(g) == 32 and int(g, 16) >= 0
    return attrs


@pytest.mark.parametrize("lattice", ["bcc", "cc"])
def test_saved_files_hold_exactly_the_documented_layout(lattice, tmp_path):
    shape = (4, 6, 8) if lattice == "bcc" else (5, 6, 7)     # (nz, ny, nx)
    a = RNG.random(shape, np.float32)
    if lattice == "bcc":
        b = RNG.random(shape, np.float32)
        vol = bcl.BCCVolume(a, b, spacing=SPACING, origin=ORIGIN)
        planes, levels, unit = {"a": (a, 0.0), "b": (b, 0.5)}, 2, "millimeter"
        extra = {"levels": 2, "pyramid": {"method": "bcc-fourier-halving", "boundary": "mirror"}}
    else:
        vol = bcl.CCVolume(a, spacing=SPACING, origin=ORIGIN)
        planes, levels, unit, extra = {"a": (a, 0.0)}, 1, None, {}
    path = bcl.save(vol, tmp_path / "v.bcc.zarr", source={"note": "layout"}, unit=unit,
                    levels=levels)
    attrs = check_root(path, vol, lattice, unit, {"note": "layout"}, extra)

    assert files_under(path) == sorted(
        ["zarr.json", *(f"{name}/zarr.json" for name in planes),
         *(f"{name}/{k}/{f}" for name in planes for k in range(levels)
           for f in ("zarr.json", "c/0/0/0"))])
    sums = {}
    for name, (data, offset) in planes.items():
        assert meta(path / name) == {"attributes": {"ome": expected_image(name, offset, levels,
                                                                          unit)},
                                     "zarr_format": 3, "node_type": "group"}
        for k in range(levels):
            level_shape = [n // 2**k for n in shape]
            assert meta(path / name / str(k)) == expected_array(level_shape)
            stored = bcl.load(path, level=k).planes[list(planes).index(name)]
            assert list(stored.shape) == level_shape
            if k == 0:
                np.testing.assert_array_equal(stored, data)
            sums[name if k == 0 else f"{name}/{k}"] = crc(stored)
    assert attrs["checksums"] == sums

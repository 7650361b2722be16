"""OME-Zarr images as scans (issue 14, item 4): read_scan and `bcl convert` take spacing and
origin from the NGFF scale and translation, as for NRRD and NIfTI; what bcl cannot map is one
clear error naming the unsupported part. Inputs are written by hand with zarr (the NGFF
layout as the spec gives it) and by ngff-zarr (another tool's writer)."""
import copy
import json
from pathlib import Path

import numpy as np
import pytest
import zarr

import bcl
import bcl.cli
from bcl.conversion.pipeline import convert
from bcl.files.readers import read_scan

DATA = np.arange(5 * 6 * 7, dtype=np.uint16).reshape(5, 6, 7) * 3   # [z, y, x]
SCALE, SHIFT = [2.5, 0.7, 0.6], [1.0, 2.0, 3.0]                     # NGFF order z, y, x
SPACING, ORIGIN = (0.6, 0.7, 2.5), (3.0, 2.0, 1.0)                  # the same, as (x, y, z)


def space(*names, unit=None):
    return [{"name": n, "type": "space", **({"unit": unit} if unit else {})} for n in names]


def multiscales(axes=None, scale=SCALE, shift=SHIFT, path="0"):
    return [{"name": "scan", "axes": axes or space("z", "y", "x"),
             "datasets": [{"path": path, "coordinateTransformations": [
                 {"type": "scale", "scale": scale},
                 {"type": "translation", "translation": shift}]}]}]


def write_image(path: Path, data=DATA, ms=None, version="0.5", arrays=("0",)) -> Path:
    """An NGFF image group: 0.5 (zarr v3, attributes under "ome") or 0.4 (zarr v2, at the top,
    the version inside the multiscales entry)."""
    ms = ms if ms is not None else multiscales()
    if version == "0.4":
        group = zarr.open_group(str(path), mode="w-", zarr_format=2)
        group.attrs["multiscales"] = [{**m, "version": "0.4"} for m in ms]
    else:
        group = zarr.open_group(str(path), mode="w-")
        group.attrs["ome"] = {"version": version, "multiscales": ms}
    for name in arrays:
        chunks = ((1,) * data.ndim + (2, 3, 4))[-data.ndim:]    # several chunks per axis
        group.create_array(name, data=data, chunks=chunks)
    return path


def test_reads_scale_and_translation_of_an_image_ngff_zarr_wrote(tmp_path):
    import ngff_zarr as nz
    image = nz.to_ngff_image(DATA, dims=["z", "y", "x"], scale=dict(zip("zyx", SCALE)),
                             translation=dict(zip("zyx", SHIFT)))
    nz.to_ngff_zarr(str(tmp_path / "scan.ome.zarr"), nz.to_multiscales(image, scale_factors=[2]),
                    version="0.5")
    scan = read_scan(tmp_path / "scan.ome.zarr")
    np.testing.assert_array_equal(np.asarray(scan.data), DATA)       # the finest level
    assert scan.spacing == SPACING and scan.origin == ORIGIN and scan.unit is None
    assert scan.source["format"] == "ome-zarr"


@pytest.mark.parametrize("version", ["0.4", "0.5"])
def test_reads_both_ngff_versions(version, tmp_path):
    scan = read_scan(write_image(tmp_path / "s.zarr", version=version))
    np.testing.assert_array_equal(np.asarray(scan.data), DATA)
    assert scan.spacing == SPACING and scan.origin == ORIGIN


def test_the_multiscales_own_transform_applies_after_the_datasets(tmp_path):
    ms = multiscales(scale=[1.0, 1.0, 1.0], shift=[0.5, 0.5, 0.5])
    ms[0]["coordinateTransformations"] = [{"type": "scale", "scale": [2.0, 3.0, 4.0]},
                                          {"type": "translation",
                                           "translation": [10.0, 20.0, 30.0]}]
    scan = read_scan(write_image(tmp_path / "s.zarr", ms=ms))
    # world = 2/3/4 * (index + 0.5) + 10/20/30 (z, y, x): spacing (4, 3, 2), origin (32, 21.5, 11)
    assert scan.spacing == (4.0, 3.0, 2.0) and scan.origin == (32.0, 21.5, 11.0)


@pytest.mark.parametrize("out_of_core", [False, True])
def test_convert_a_tczyx_image_with_length_1_time_and_channel(out_of_core, tmp_path):
    axes = [{"name": "t", "type": "time"}, {"name": "c", "type": "channel"},
            *space("z", "y", "x", unit="micrometer")]
    src = write_image(tmp_path / "s.ome.zarr", DATA[None, None],
                      multiscales(axes, [1.0, 1.0, *SCALE], [0.0, 0.0, *SHIFT]))
    out = convert(src, tmp_path / "o.bcc.zarr", out_of_core=out_of_core, chunk=4)
    vol = bcl.load(out)
    np.testing.assert_array_equal(vol.a, DATA.astype(np.float32))
    assert vol.spacing == SPACING and vol.origin == ORIGIN
    attrs = json.loads((out / "zarr.json").read_text())["attributes"]["bcl"]
    assert attrs["unit"] == "micrometer"
    b = json.loads((out / "b" / "zarr.json").read_text())["attributes"]["ome"]["multiscales"][0]
    assert b["axes"][0]["unit"] == "micrometer"
    # b's first sample at origin + spacing / 2, by hand (z, y, x)
    assert b["datasets"][0]["coordinateTransformations"][1]["translation"] == [
        1.0 + 1.25, 2.0 + 0.35, 3.0 + 0.3]


def edited(change):
    """multiscales() changed by `change` (which edits a deep copy in place)."""
    ms = copy.deepcopy(multiscales())
    change(ms)
    return ms


def two_levels_coarse_first(ms):
    ms[0]["datasets"].append(copy.deepcopy(ms[0]["datasets"][0]))
    ms[0]["datasets"][0]["coordinateTransformations"][0]["scale"] = [5.0, 1.4, 1.2]
    ms[0]["datasets"][1]["path"] = "1"


def t_axis(path):
    axes = [{"name": "t", "type": "time"}, *space("z", "y", "x")]
    write_image(path, np.stack([DATA] * 3), multiscales(axes, [1.0, *SCALE], [0.0, *SHIFT]))


def transform(i, **value):
    return lambda ms: ms[0]["datasets"][0]["coordinateTransformations"][i].update(value)


def plain_group(path):
    zarr.open_group(str(path), mode="w-").create_array("0", data=DATA)


BAD = {
    "two multiscales": (lambda p: write_image(p, ms=multiscales() * 2),
                        "holds 2 multiscales images ('scan', 'scan')"),
    "a time axis of 3": (t_axis, "axis 't' (3) is not a space axis and has more than one"),
    "rotation": (lambda p: write_image(p, ms=edited(lambda ms: ms[0]["datasets"][0][
        "coordinateTransformations"].insert(1, {"type": "rotation", "rotation": [[1]]}))),
                 "coordinate transformation 'rotation' is not supported"),
    "translation first": (lambda p: write_image(p, ms=edited(lambda ms: ms[0]["datasets"][0][
        "coordinateTransformations"].reverse())),
                          "['translation', 'scale'] are not supported"),
    "scale in a file": (lambda p: write_image(p, ms=edited(lambda ms: ms[0]["datasets"][0][
        "coordinateTransformations"][0].update(scale=None, path="s.bin"))),
                        "the scale is stored in a file ('s.bin')"),
    "coarse level first": (lambda p: write_image(p, ms=edited(two_levels_coarse_first),
                                                 arrays=("0", "1")),
                           "its first dataset '0' is not the finest level"),
    "negative scale": (lambda p: write_image(p, ms=edited(transform(0, scale=[2.5, -0.7, 0.6]))),
                       "must be positive"),
    "x y z order": (lambda p: write_image(p, ms=multiscales(space("x", "y", "z"))),
                    "axes ['x', 'y', 'z'] are not supported"),
    "2D": (lambda p: write_image(p, DATA[0], multiscales(space("y", "x"), [1, 1], [0, 0])),
           "axes ['y', 'x'] are not supported"),
    "mixed units": (lambda p: write_image(p, ms=multiscales(
        space("z", unit="millimeter") + space("y", "x", unit="micrometer"))),
                    "the space axes have different units (micrometer, millimeter)"),
    "version 0.6": (lambda p: write_image(p, version="0.6"), "version '0.6' is not supported"),
    "missing array": (lambda p: write_image(p, arrays=()),
                      "dataset '0' named by its multiscales metadata is missing"),
    "no multiscales": (plain_group, "not an OME-NGFF image (no 'multiscales'"),
    "a BCC file": (lambda p: bcl.save(bcl.CCVolume(DATA), p), "is a BCC file already"),
}


@pytest.mark.parametrize("kind", BAD)
def test_unsupported_ome_zarr_is_one_clear_error(kind, tmp_path, capsys):
    make, words = BAD[kind]
    src, out = tmp_path / "in.zarr", tmp_path / "out.bcc.zarr"
    make(src)
    assert bcl.cli.main(["convert", str(src), str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("bcl: error:") and words in err, err
    assert str(src) in err and not out.exists()

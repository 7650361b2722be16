"""`bcl render --devices SPEC`: several devices share each frame's bricks, and the frame is
one device's (docs/rendering.md, "Several devices"). Marschner-Lobb 12^3 x 2 at 24 x 24,
box-linear iso on buffers: the program test_bricks.py and test_modes.py build, no new one
(a sub-device builds what its parent builds, from PoCL's cache)."""
import numpy as np
import pyopencl as cl
import pytest

import bcl
from bcl.files.images import read_image
from support.cli import one_line, run_bcl

RENDER = ("--size", "24x24", "--filter", "box-linear", "--mode", "iso", "--storage", "buffer")


def splittable(device) -> int:
    """How many sub-devices `device` can make by counts of compute units (0: none)."""
    d = device.cl_device
    if cl.device_partition_property.BY_COUNTS not in (d.partition_properties or []):
        return 0
    return min(d.max_compute_units, d.partition_max_sub_devices or 0)


@pytest.fixture(scope="module")
def path(tmp_path_factory):
    p = tmp_path_factory.mktemp("devices") / "ml.bcc.zarr"
    bcl.save(bcl.datasets.marschner_lobb(12), p)
    return p


def test_two_sub_devices_render_the_one_device_frame(path, tmp_path, device):
    """`--devices split:2` draws the frame's bricks on two sub-devices of the CPU (device
    fission): the image and depth equal one device's, bit for bit (box-linear iso)."""
    if splittable(device) < 2:
        pytest.skip(f"{device.name} cannot be split into two sub-devices")
    files = {}
    for name, extra in (("one", []), ("two", ["--devices", "split:2"])):
        out, depth = tmp_path / f"{name}.png", tmp_path / f"{name}.exr"
        res = run_bcl("render", str(path), *RENDER, "--out", str(out), "--depth", str(depth),
                      *extra)
        assert res.returncode == 0, res.stderr
        files[name] = (read_image(out), read_image(depth), res.stdout)
    assert "on 2 devices" in files["two"][2] and "bricks" not in files["one"][2]
    assert files["one"][0][..., 3].any()
    for one, two in zip(files["one"][:2], files["two"][:2]):
        np.testing.assert_array_equal(two, one)


@pytest.mark.parametrize("spec, extra, words", [
    ("nosuch-device,0:0", [], "--devices nosuch-device,0:0: no OpenCL device matches"),
    ("0:0,0:0", [], "are the same device"),
    ("0:0", [], "give two or more devices"),
    ("split:1", [], "whole number >= 2"),
    ("split:{too_many}", [], "cannot be split into"),
    ("split:2", ["--device", "0:0"], "--device 0:0 and --devices split:2: give one"),
])
def test_bad_devices_are_one_line_errors(spec, extra, words, path, tmp_path, capsys,
                                         device):
    """An unknown device, one given twice, a split the device cannot make (PoCL's fission:
    at most a sub-device per compute unit) and --devices beside --device: one line, exit 2,
    nothing written."""
    import bcl.cli

    too_many = str(max(splittable(device), device.cl_device.max_compute_units) + 1)
    spec = spec.replace("{too_many}", too_many)
    out = tmp_path / "f.png"
    assert bcl.cli.main(["render", str(path), *RENDER, "--devices", spec, *extra,
                         "--out", str(out)]) == 2
    one_line(capsys.readouterr().err, words)
    assert list(tmp_path.iterdir()) == []


def test_two_devices_cut_a_small_volume_into_a_brick_each(device):
    """Devices sharing a volume that fits each get the fewest bricks that give every one a
    brick: 2 for 12^3 (a share of the bytes each cut it into 144, its ghost layers as wide
    as its cores), and the frame is one device's (box-linear iso, bit for bit)."""
    if splittable(device) < 2:
        pytest.skip(f"{device.name} cannot be split into two sub-devices")
    ml = bcl.datasets.marschner_lobb(12)
    kw = dict(mode="iso", storage="buffer")
    want = bcl.Renderer(ml, "box-linear", **kw).frame(None, (24, 24))
    r = bcl.Renderer(ml, "box-linear", devices=bcl.device.split_device(device, 2), **kw)
    np.testing.assert_array_equal(r.frame(None, (24, 24)), want)
    assert r.bricks.count == 2 and r.bricks.drawn == [1, 1]

"""`bcl render` of a volume the device cannot hold: refused from the file's metadata, before
any sample is read, naming the storage used and what to do instead."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import bcl
import bcl.cli
from bcl.device import default_device
from bcl.lattice.volume import BCCVolume
from bcl.rendering.renderer import Renderer
from support.cli import one_line

N = 32   # 2 x 32^3 float32: 256 KiB, against a device allowing 64 KiB per allocation


@pytest.fixture
def small_device(monkeypatch):
    dev = default_device()
    monkeypatch.setattr(dev, "limits", dataclasses.replace(dev.limits, max_mem_alloc=64 * 2**10))
    return dev


def _file(tmp_path, levels: int):
    rng = np.random.default_rng(3)
    a, b = (rng.random((N, N, N), dtype=np.float32) for _ in range(2))
    path = tmp_path / f"v{levels}.bcc.zarr"
    bcl.save(BCCVolume(a, b, spacing=1.0), path, levels=levels)
    return path


def _refused(path, capsys, monkeypatch, *extra: str) -> str:
    def no_loading(*a, **k):
        raise AssertionError("the volume was read before the device limit was checked")

    monkeypatch.setattr("bcl.files.lattice_file.read.load", no_loading)
    assert bcl.cli.main(["render", str(path), "--size", "8x8", *extra]) == 2
    return capsys.readouterr().err


@pytest.mark.parametrize("storage,kind", [("image", "3D image"), ("buffer", "buffer")])
def test_a_volume_beyond_the_limit_is_refused_before_loading(tmp_path, capsys, monkeypatch,
                                                             small_device, storage, kind):
    # level 0 named: at 8 x 8, --level auto (the default) would pick level 2, which fits
    err = _refused(_file(tmp_path, levels=3), capsys, monkeypatch, "--storage", storage,
                   "--level", "0")
    one_line(err, f"in {storage} storage")
    assert f" MiB {kind}, but" in err and "0.1 MiB per allocation" in err
    assert "--level 1..2" in err and "--precision unorm16" in err


def test_without_a_pyramid_the_error_suggests_making_one(tmp_path, capsys, monkeypatch,
                                                          small_device):
    err = _refused(_file(tmp_path, levels=1), capsys, monkeypatch, "--storage", "buffer",
                   "--precision", "unorm16")
    one_line(err, "bcl convert")
    assert "--levels" in err and "--precision unorm16 halves" not in err


def test_the_coarser_level_it_suggests_renders(tmp_path, small_device):
    """Level 1 (2 x 16^3: 32 KiB) fits the same device, and the check lets it through."""
    path = _file(tmp_path, levels=3)
    assert bcl.cli.main(["render", str(path), "--size", "8x8", "--level", "1", "--storage",
                         "buffer", "--out", str(tmp_path / "f.png")]) == 0


def test_the_renderer_draws_what_one_allocation_cannot_hold_in_bricks(tmp_path, small_device):
    """What the pre-load check refuses, the renderer draws in bricks that each fit one
    allocation (bcl/rendering/bricks.py), with the whole volume's image."""
    vol = bcl.load(_file(tmp_path, levels=1))
    r = Renderer(vol, device=small_device, storage="buffer", mode="mip")
    assert r.bricks is not None
    img = r.frame(size=(8, 8))
    assert r.bricks.count >= 4 and r.bricks.peak_bytes <= 64 * 2**10
    whole = bcl.Device(small_device.cl_device)   # the same device, its real limits
    np.testing.assert_array_equal(img, Renderer(vol, device=whole, storage="buffer",
                                                mode="mip").frame(size=(8, 8)))

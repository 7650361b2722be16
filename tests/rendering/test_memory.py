"""What a render holds on the host besides the volume: the upload and the skipping grid make
no temporary the size of the volume (numpy's allocations, traced by tracemalloc)."""
from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

import bcl
from bcl.filters.registry import get_filter
from bcl.kernels import storage
from bcl.rendering.blocks import block_grid

N = 64   # 2 x 64^3 float32: 2 MiB


def _volume(seed: int, shape=(N, N, N)) -> bcl.BCCVolume:
    rng = np.random.default_rng(seed)
    return bcl.BCCVolume(rng.random(shape, dtype=np.float32),
                         rng.random(shape, dtype=np.float32), spacing=1.0)


def _peak(work) -> int:
    """Bytes numpy allocated at most while `work()` ran, beyond what it held before."""
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        start = tracemalloc.get_traced_memory()[0]
        work()
        return tracemalloc.get_traced_memory()[1] - start
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("kind", ["buffer", "image"])
def test_the_upload_makes_no_copy_of_the_volume(device, monkeypatch, kind):
    vol = _volume(4)
    nbytes = sum(p.nbytes for p in vol.planes)
    monkeypatch.setattr(storage, "SLAB_BYTES", nbytes // 16)
    peak = _peak(lambda: storage.upload(vol, get_filter("box-linear"), kind, device))
    # an image slab may be RGBA standing in for RG: twice the slab's samples, padded
    assert peak < nbytes / 4, f"{peak / 2**20:.2f} MiB for a {nbytes / 2**20:.0f} MiB volume"


def test_the_skipping_grid_makes_no_copy_of_a_plane():
    vol = _volume(5)
    plane = vol.planes[0].nbytes
    peak = _peak(lambda: block_grid(vol, get_filter("bspline-cubic").reach, 8))
    assert peak < plane / 4, f"{peak / 2**20:.2f} MiB for {plane / 2**20:.0f} MiB planes"


def test_16_bit_encoding_makes_no_float64_copy_of_a_plane():
    """unorm16 keeps its uint16 planes (half the volume); the float64 arithmetic runs on a
    few slices at a time (a whole plane's would be as large as the whole volume): a volume
    of many slices, so a few are a small part of it."""
    from bcl.kernels.precision import encode

    vol = _volume(6, (256, 32, 32))
    nbytes = sum(p.nbytes for p in vol.planes)
    peak = _peak(lambda: encode(vol, "unorm16"))
    assert peak < 0.75 * nbytes, f"{peak / 2**20:.2f} MiB for a {nbytes / 2**20:.0f} MiB volume"

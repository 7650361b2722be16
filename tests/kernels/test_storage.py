"""Storage: the choice per device, and uploads made once per volume, layout and device."""
import gc
import weakref

import pytest

from bcl.filters.registry import get_filter
from bcl.kernels import storage
from support.volumes import random_bcc


def test_auto_is_images_on_gpus_buffers_elsewhere(device):
    assert storage.resolve_storage(None, device) == ("image" if device.is_gpu else "buffer")
    assert storage.resolve_storage("auto", device) == storage.resolve_storage(None, device)
    assert storage.resolve_storage("image", device) == "image"
    with pytest.raises(ValueError, match="unknown storage 'texture'"):
        storage.resolve_storage("texture", device)


def test_upload_once_per_layout_and_never_inside_the_volume(device):
    vol = random_bcc()
    before = dict(vars(vol))
    a = storage.upload(vol, get_filter("box-linear"), "buffer", device)
    assert storage.upload(vol, get_filter("dc-linear"), "buffer", device) is a   # same planes
    img = storage.upload(vol, get_filter("box-linear"), "image", device)
    assert img is not a and storage.upload(vol, get_filter("dc-linear"), "image", device) is img
    assert storage.upload(vol, get_filter("box-nearest"), "image", device) is not img
    assert {k: v for k, v in vars(vol).items() if k != "value_range"} == before


def test_an_upload_is_asked_for_by_its_layout(device):
    """The kernels layer stores a layout, not a filter: a filter's upload is its layout's."""
    vol = random_bcc()
    for f in map(get_filter, ("box-linear", "box-nearest")):
        for where in ("buffer", "image"):
            assert storage.upload(vol, f.image_layout, where, device) is storage.upload(
                vol, f, where, device)


def test_uploads_go_with_their_volume(device):
    vol = random_bcc()
    storage.upload(vol, get_filter("box-linear"), "buffer", device)
    n, ref = len(storage._uploads), weakref.ref(vol)
    del vol
    gc.collect()
    # <=: garbage volumes of earlier tests may go in the same collection
    assert ref() is None and len(storage._uploads) <= n - 1


@pytest.mark.parametrize("name,precision", [("box-linear", "float32"), ("box-nearest", "float32"),
                                            ("box-linear", "half"), ("cc-trilinear", "unorm16")])
def test_uploads_in_slabs_hold_the_planes_as_laid_out(device, monkeypatch, name, precision):
    """Images are written a few z-slices at a time and buffers a plane at a time; read back,
    the device memory is the layout numpy makes of the encoded planes in one go."""
    import numpy as np
    import pyopencl as cl

    import bcl
    from bcl.kernels.precision import encode

    rng = np.random.default_rng(2)
    vol = (bcl.CCVolume(rng.random((5, 6, 7)), spacing=1.0) if name.startswith("cc")
           else random_bcc())
    monkeypatch.setattr(storage, "SLAB_BYTES", 1)   # one z-slice per slab
    planes = encode(vol, precision).planes
    nz, ny, nx = vol.shape
    buf = storage.upload(vol, get_filter(name), "buffer", device, precision).mem
    got = np.empty((len(planes), nz, ny, nx), planes[0].dtype)
    cl.enqueue_copy(device.queue, got, buf)
    np.testing.assert_array_equal(got, np.array(planes))
    img = storage.upload(vol, get_filter(name), "image", device, precision).mem
    layout = get_filter(name).image_layout
    depth = 2 * nz if layout == "interleaved" else nz
    channels = img.format.channel_count
    got = np.empty((depth, ny, nx, channels), planes[0].dtype)
    cl.enqueue_copy(device.queue, got, img, origin=(0, 0, 0), region=(nx, ny, depth))
    if layout == "rg":
        want = np.zeros_like(got)
        want[..., 0], want[..., 1] = planes
    else:   # slice 2k = a[k], 2k + 1 = b[k]; or the one CC plane
        want = np.empty_like(got)
        for k, p in enumerate(planes):
            want[k::len(planes), ..., 0] = p
    np.testing.assert_array_equal(got, want)

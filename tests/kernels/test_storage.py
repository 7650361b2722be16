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


def test_uploads_go_with_their_volume(device):
    vol = random_bcc()
    storage.upload(vol, get_filter("box-linear"), "buffer", device)
    n, ref = len(storage._uploads), weakref.ref(vol)
    del vol
    gc.collect()
    # <=: garbage volumes of earlier tests may go in the same collection
    assert ref() is None and len(storage._uploads) <= n - 1

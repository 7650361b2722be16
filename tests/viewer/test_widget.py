"""bcl.widget without JupyterLab: the widget's message handler driven from Python, its
frames (custom messages with the pixels as a binary buffer: raw RGBA8, or JPEG) equal to
bcl.render's, refusals
answered, and a front end that loads nothing from elsewhere."""
import json
import queue

import numpy as np
import pytest

import bcl
from bcl.viewer.controls import controls
from support.frames import jpeg_pixels, over_black8, psnr8, rgba8_pixels, straight_rgba8

pytest.importorskip("anywidget", reason="anywidget is not installed (the bcl[viewer] extra)")


@pytest.fixture
def widget():
    w = bcl.widget(bcl.datasets.marschner_lobb(16), label="ML 16", prebuild=False)
    sent = queue.Queue()
    w.send = lambda content, buffers=None: sent.put((content, buffers))
    yield w, sent
    w.close()


def drive(w, **msg):
    """What the front end's model.send does: a custom message to the widget's handler."""
    w._on_message(w, msg, [])


def test_widget_frames_are_bcl_render_as_binary_buffers(widget):
    w, sent = widget
    assert w._info["filters"] and w._info["modes"] == ["iso", "dvr", "mip"]
    assert w._info["settings"] == controls(w.viewer)   # the controls from the declarations
    drive(w, type="set", filter="dc-linear", iso=0.4, size=[40, 32], mode="iso", id=4)
    header, buffers = sent.get(timeout=60)
    assert header["type"] == "frame" and header["id"] == 4 and len(buffers) == 1
    want = bcl.render(w.viewer.volume, "dc-linear", 0.4, bcl.Camera.framing(
        w.viewer.volume.bounds), (40, 32))
    assert (want[..., 3] > 0).mean() > 0.2
    np.testing.assert_array_equal(rgba8_pixels(buffers[0], header), straight_rgba8(want))


def test_a_widget_for_a_kernel_across_a_network_sends_jpeg_frames():
    volume = bcl.datasets.marschner_lobb(16)
    with pytest.raises(ValueError, match="frames must be one of rgba8, jpeg"):
        bcl.widget(volume, prebuild=False, frames="png")
    w = bcl.widget(volume, label="ML 16", prebuild=False, frames="jpeg")
    sent = queue.Queue()
    w.send = lambda content, buffers=None: sent.put((content, buffers))
    try:
        drive(w, type="set", filter="dc-linear", iso=0.4, size=[40, 32], mode="iso", id=4)
        header, buffers = sent.get(timeout=60)
    finally:
        w.close()
    want = bcl.render(volume, "dc-linear", 0.4, bcl.Camera.framing(volume.bounds), (40, 32))
    assert psnr8(jpeg_pixels(buffers[0], header), over_black8(want)) >= 30


@pytest.mark.parametrize("msg", [{"type": "set", "iso": float("nan")},
                                 {"type": "set", "mode": "volume"}, {"type": "zap"},
                                 {"type": "snapshot"},
                                 {"type": "set", "shading": "curvature", "id": 7}])
def test_widget_refuses_what_the_server_refuses(widget, msg):
    """Each refused in one line, the state kept; one that parsed with an id (curvature
    shading with the default filter, linear) is answered with that id and the state."""
    w, sent = widget
    before = w.session.state
    w._on_message(w, msg, [])
    content, _ = sent.get(timeout=10)
    assert content["type"] == "error" and content["message"]
    assert "\n" not in content["message"] and w.session.state == before
    if "id" in msg:
        assert (content["id"], content["state"]) == (7, before.to_json())


def test_widget_front_end_is_the_page_script_and_loads_nothing_from_elsewhere(widget):
    w, _ = widget
    assert "function bclMount" in w._esm and "export default" in w._esm
    assert "http" not in w._esm.replace("https:", "") and "import " not in w._esm
    json.dumps(w._info)   # the synced trait is plain JSON


def test_widget_loads_a_transfer_function_file_and_saves_it_back(widget):
    w, sent = widget
    lo, hi = w.viewer.value_range
    spec = {"colormap": "gray", "opacity": [[lo, 0], [hi, 1]], "value_range": [lo, hi]}
    drive(w, type="load_tf", text=json.dumps(spec), id=2)
    header, _ = sent.get(timeout=60)
    assert header["id"] == 2 and header["state"]["tf_loaded"] is True
    drive(w, type="save_tf", id=3)
    content, buffers = sent.get(timeout=10)
    assert (content["type"], content["id"], buffers) == ("tf", 3, None)
    np.testing.assert_array_equal(bcl.TransferFunction.from_dict(json.loads(content["json"])).table,
                                  bcl.TransferFunction.from_dict(spec).table)

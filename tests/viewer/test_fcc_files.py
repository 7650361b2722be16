"""An FCC file in the viewer: `bcl view FILE` (read as the command reads it, served by the
aiohttp test client) and `bcl.widget` of the loaded volume offer the FCC filters, and their
frames are bcl.render's of the loaded volume. A tiny file (8^3 x 4) and frames (24 x 16):
one program, fcc-trilinear's iso, which the rendering tests build too."""
import asyncio
import json
import queue

import numpy as np
import pytest

import bcl
from bcl.cli.main import parser
from bcl.cli.view import read_coarse, read_volume
from bcl.filters.registry import filters_for

aiohttp = pytest.importorskip("aiohttp", reason="the bcl[viewer] extra is not installed")
from aiohttp.test_utils import TestClient, TestServer  # noqa: E402

from bcl.viewer.core import Viewer  # noqa: E402
from bcl.viewer.server import make_app  # noqa: E402
from support.frames import rgba8_pixels, straight_rgba8  # noqa: E402
from support.viewer_access import ACCESS, connect  # noqa: E402

SIZE = (24, 16)
ISO = 0.45
# the FCC filters, and the analytic signal: the file records that it holds Marschner-Lobb
OFFERED = [*filters_for("fcc"), "analytic"]


@pytest.fixture(scope="module")
def fcc_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("fcc") / "ml.bcc.zarr"
    return bcl.save(bcl.datasets.marschner_lobb(8, lattice="fcc"), path)


def wanted(path, name):
    """bcl.render of the file's volume as bcl.load reads it, framed as the viewer frames it."""
    vol = bcl.load(path)
    assert vol.lattice == "fcc"
    return bcl.render(vol, name, ISO, bcl.Camera.framing(vol.bounds), SIZE)


def test_bcl_view_serves_an_fcc_file_with_its_filters_and_bcl_render_frames(fcc_file):
    args = parser().parse_args(["view", str(fcc_file)])
    volume, label = read_volume(args)
    viewer = Viewer(volume, label=label, coarse=read_coarse(args, volume))

    async def scenario():
        async with TestClient(TestServer(make_app(viewer, None, ACCESS))) as client:
            ws = await connect(client)
            info = json.loads((await ws.receive(timeout=10)).data)
            await ws.send_str(json.dumps({"type": "set", "filter": "fcc-trilinear", "iso": ISO,
                                          "size": list(SIZE), "id": 3}))
            while True:   # the frame, after any build notices
                msg = await ws.receive(timeout=120)
                if msg.type == aiohttp.WSMsgType.BINARY:
                    break
                assert json.loads(msg.data)["type"] != "error", msg.data
            await ws.close()
            return info, msg.data
    info, data = asyncio.run(scenario())
    assert [f["name"] for f in info["filters"]] == OFFERED
    assert info["state"]["filter"] == "fcc-trilinear"   # FCC's default filter
    n = int.from_bytes(data[:4], "big")
    header = json.loads(data[4:4 + n])
    assert header["id"] == 3 and header["encoding"] == "rgba8"
    px = rgba8_pixels(data[4 + n:], header)
    want = wanted(fcc_file, "fcc-trilinear")
    assert (want[..., 3] > 0).mean() > 0.1   # a fifth of the frame is surface: not blank
    assert np.abs(px / 255.0 - want).max() <= 0.5 / 255 + 1e-6   # 8-bit rounding only


def test_the_widget_opens_an_fcc_file(fcc_file):
    pytest.importorskip("anywidget", reason="anywidget is not installed (the bcl[viewer] extra)")
    w = bcl.widget(bcl.load(fcc_file), label="FCC", prebuild=False)
    sent = queue.Queue()
    w.send = lambda content, buffers=None: sent.put((content, buffers))
    try:
        assert [f["name"] for f in w._info["filters"]] == OFFERED
        w._on_message(w, {"type": "set", "filter": "fcc-trilinear", "iso": ISO,
                          "size": list(SIZE), "mode": "iso", "id": 4}, [])
        header, buffers = sent.get(timeout=120)
        assert header["type"] == "frame" and header["id"] == 4
        np.testing.assert_array_equal(rgba8_pixels(buffers[0], header),
                                      straight_rgba8(wanted(fcc_file, "fcc-trilinear")))
    finally:
        w.close()

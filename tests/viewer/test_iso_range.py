"""The viewer's iso range is its filter's data range, the renderer's: the samples' range
widened where the filter's weights can be negative (the FCC cosine-weighted filters, whose
values leave it by up to (3 lam - 1) / 4 of its width: minus their most negative weight,
docs/filters.md), so an iso-value above the samples' maximum is
taken for fcc-cwb-linear (and its surface drawn, as bcl.render draws it) and refused for
box-linear, in one line naming the range; switching to a filter whose range ends short of
the iso-value moves it to that end, and each frame says the range its filter spans.

Served by aiohttp's test client, tiny volumes and 24 x 16 frames. Program builds: none new
(fcc-cwb-linear's iso on buffers is tests/rendering/test_skipping.py's, fcc-trilinear's
tests/viewer/test_fcc_files.py's; refusals build nothing)."""
import asyncio
import json

import numpy as np
import pytest

import bcl

aiohttp = pytest.importorskip("aiohttp", reason="the bcl[viewer] extra is not installed")
from aiohttp.test_utils import TestClient, TestServer  # noqa: E402

from bcl.viewer.controls import controls  # noqa: E402
from bcl.viewer.core import Viewer  # noqa: E402
from bcl.viewer.messages import BadMessage, parse  # noqa: E402
from bcl.viewer.server import make_app  # noqa: E402
from support.frames import rgba8_pixels  # noqa: E402
from support.viewer_access import ACCESS, connect  # noqa: E402

SIZE = [24, 16]
SHAPE = (6, 6, 6)
LO, HI = 0.0, 1.0     # coset 0 holds LO, the other three HI: fcc-cwb-linear peaks at their
#                       centres of coset 0's cells, where W_0 is most negative


def cosine_weighted_overshoot(lam: float) -> float:
    """W_0 = (1 + lam sum_i cos 2 pi r_i) / 4 at its least, the three cosines at -1, is
    (1 - 3 lam) / 4; the value there, from samples LO on coset 0 and HI elsewhere, is
    HI - W_0 (HI - LO)."""
    return max(0.0, (3 * lam - 1) / 4)


def fcc_volume() -> bcl.FCCVolume:
    return bcl.FCCVolume(np.full(SHAPE, LO), *(np.full(SHAPE, HI),) * 3, spacing=0.3,
                         origin=(-0.75,) * 3)


def bcc_volume() -> bcl.BCCVolume:
    rng = np.random.default_rng(5)
    return bcl.BCCVolume(rng.uniform(LO, HI, (4, 4, 4)), rng.uniform(LO, HI, (4, 4, 4)))


async def answer(ws) -> tuple[str, dict, np.ndarray | None]:
    """The next frame (its header and pixels) or error, after any build notices."""
    while True:
        msg = await ws.receive(timeout=120)
        if msg.type == aiohttp.WSMsgType.BINARY:
            n = int.from_bytes(msg.data[:4], "big")
            header = json.loads(msg.data[4:4 + n])
            return "frame", header, rgba8_pixels(msg.data[4 + n:], header)
        data = json.loads(msg.data)
        if data["type"] == "error":
            return "error", data, None


def talk(viewer: Viewer, messages: list[dict]) -> list[tuple[str, dict, np.ndarray | None]]:
    """Each message's answer, one after the other, over one WebSocket."""
    async def scenario():
        async with TestClient(TestServer(make_app(viewer, None, ACCESS))) as client:
            ws = await connect(client)
            await ws.receive(timeout=10)   # info
            got = []
            for msg in messages:
                await ws.send_str(json.dumps(msg))
                got.append(await answer(ws))
            await ws.close()
            return got
    return asyncio.run(scenario())


def test_an_iso_beyond_the_samples_is_the_filters_own_range():
    spread = cosine_weighted_overshoot(1.0) * (HI - LO)
    top = HI + spread                                   # 1.5
    viewer = Viewer(fcc_volume(), label="fcc")
    taken, beyond, switched = talk(viewer, [
        {"type": "set", "filter": "fcc-cwb-linear", "iso": HI + 0.5 * spread, "size": SIZE,
         "id": 1},
        {"type": "set", "iso": top + 0.1, "id": 2},
        {"type": "set", "filter": "fcc-trilinear", "id": 3},
    ])
    kind, header, pixels = taken
    assert kind == "frame" and header["state"]["iso"] == HI + 0.5 * spread
    assert header["iso_range"] == pytest.approx([LO - spread, top])
    assert (pixels[..., 3] > 0).mean() > 0.02          # a surface above the samples' max
    kind, error, _ = beyond
    assert kind == "error" and "\n" not in error["message"]
    assert error["message"] == (f"iso must be within the data range of filter "
                                f"'fcc-cwb-linear', [{LO - spread:.6g}, {top:.6g}], "
                                f"got {top + 0.1:g}")
    assert error["state"]["iso"] == HI + 0.5 * spread   # unchanged
    kind, header, _ = switched       # fcc-trilinear averages: its range is the samples'
    assert kind == "frame" and header["iso_range"] == pytest.approx([LO, HI])
    assert header["state"]["iso"] == pytest.approx(HI)


def test_the_same_iso_is_refused_for_a_filter_within_its_samples():
    volume = bcc_volume()
    lo, hi = (float(v) for v in (min(volume.a.min(), volume.b.min()),
                                 max(volume.a.max(), volume.b.max())))
    iso = hi + 0.25 * (hi - lo)
    viewer = Viewer(volume, label="bcc")
    [(kind, error, _)] = talk(viewer, [{"type": "set", "filter": "box-linear", "iso": iso,
                                        "size": SIZE, "id": 1}])
    assert kind == "error"
    assert error["message"] == (f"iso must be within the data range of filter "
                                f"'box-linear', [{lo:.6g}, {hi:.6g}], got {iso:g}")


def test_the_iso_slider_spans_the_starting_filters_range():
    spread = cosine_weighted_overshoot(1.0) * (HI - LO)
    viewer = Viewer(fcc_volume(), label="fcc")   # starts with fcc-trilinear: the samples'
    iso = {c["name"]: c for c in controls(viewer)}["iso"]
    assert iso["slider"] == pytest.approx([LO, HI])
    session = viewer.session()
    session.handle(parse(json.dumps({"type": "set", "filter": "fcc-cwb-linear"})))
    assert viewer.iso_range(session.state) == pytest.approx([LO - spread, HI + spread])


def test_the_range_follows_the_filters_parameter():
    """fcc-cwb-linear at lam = 0.5 leaves the samples' range by (3 lam - 1) / 4 = 1/8 of it:
    an iso-value past that is refused, one within it taken (no frame rendered here)."""
    spread = cosine_weighted_overshoot(0.5) * (HI - LO)
    viewer = Viewer(fcc_volume(), label="fcc")
    session = viewer.session()
    set_filter = {"type": "set", "filter": "fcc-cwb-linear", "params": {"lam": 0.5}}
    with pytest.raises(BadMessage, match=r"^iso must be within the data range of filter "
                                         r"'fcc-cwb-linear:lam=0.5', \[-0.125, 1.125\], "
                                         r"got 1.2$"):
        session.handle(parse(json.dumps({**set_filter, "iso": HI + 1.6 * spread})))
    session.handle(parse(json.dumps({**set_filter, "iso": HI + 0.8 * spread})))
    assert session.state.iso == HI + 0.8 * spread
    assert viewer.iso_range(session.state) == pytest.approx([LO - spread, HI + spread])

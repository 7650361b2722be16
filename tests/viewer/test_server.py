"""The web server through aiohttp's test client: the page, the script, WebSocket frames that
are bcl.render's, hostile messages answered and survived, separate cameras per tab; and the
command's start-up errors."""
import asyncio
import dataclasses
import json
import socket
import struct
import time

import numpy as np
import pytest

import bcl
import bcl.cli

aiohttp = pytest.importorskip("aiohttp", reason="the bcl[viewer] extra is not installed")
from aiohttp.test_utils import TestClient, TestServer  # noqa: E402

from bcl.rendering import tiles  # noqa: E402
from bcl.viewer.access import Access  # noqa: E402
from bcl.viewer.core import Viewer  # noqa: E402
from bcl.viewer.messages import MAX_WS_MESSAGE_BYTES  # noqa: E402
from bcl.viewer.server import frame_encoding, make_app  # noqa: E402
from support.cli import MAIN, SUITE_BUILD, one_line  # noqa: E402
from support.frames import jpeg_pixels, over_black8, psnr8, rgba8_pixels  # noqa: E402
from support.viewer_access import ACCESS, TOKEN, connect  # noqa: E402


@pytest.fixture(scope="module")
def viewer():
    return Viewer(bcl.datasets.marschner_lobb(16), label="ML 16")


def run(viewer, scenario, snapshots=None):
    """Run `scenario(client)` against a fresh loopback server of `viewer` whose token is
    TOKEN."""
    async def main():
        async with TestClient(TestServer(make_app(viewer, snapshots, ACCESS))) as client:
            return await scenario(client)
    return asyncio.run(main())


async def next_frame(ws, timeout=60):
    """The next frame (header, pixels: RGBA8, or RGB decoded from a JPEG), collecting the
    error messages before it and passing over the builds' progress messages."""
    errors = []
    while True:
        msg = await ws.receive(timeout=timeout)
        if msg.type == aiohttp.WSMsgType.TEXT:
            data = json.loads(msg.data)
            if data["type"] == "builds":   # the background builds' progress, any time
                continue
            assert data["type"] == "error", data
            errors.append(data["message"])
            continue
        assert msg.type == aiohttp.WSMsgType.BINARY, msg
        (n,) = struct.unpack(">I", msg.data[:4])
        header = json.loads(msg.data[4:4 + n])
        decode = jpeg_pixels if header["encoding"] == "jpeg" else rgba8_pixels
        return header, decode(msg.data[4 + n:], header), errors


def test_page_and_script_are_served_from_the_package(viewer):
    async def scenario(client):
        page = await client.get(f"/?token={TOKEN}")
        shared = await client.get("/static/viewer.js")
        script = await client.get("/static/page.js")
        return (page.status, await page.text(), shared.status, script.status,
                await script.text())
    status, page, shared_status, js_status, js = run(viewer, scenario)
    assert status == 200 and 'src="static/viewer.js"' in page and "http" not in page.lower()
    assert 'src="static/page.js"' in page and shared_status == 200
    assert js_status == 200 and "new WebSocket" in js


def test_websocket_frames_are_bcl_render(viewer):
    async def scenario(client):
        ws = await connect(client)
        info = json.loads((await ws.receive(timeout=10)).data)
        await ws.send_str(json.dumps({"type": "set", "filter": "bspline-linear", "iso": 0.45,
                                      "size": [40, 32], "id": 5}))
        header, px, errors = await next_frame(ws)
        await ws.close()
        return info, header, px, errors
    info, header, px, errors = run(viewer, scenario)
    assert info["type"] == "info" and info["device"] == viewer.device.name and not errors
    assert header["id"] == 5 and not header["preview"] and px.shape == (32, 40, 4)
    camera = bcl.Camera.framing(viewer.volume.bounds)
    want = bcl.render(viewer.volume, "bspline-linear", 0.45, camera, (40, 32))
    assert (want[..., 3] > 0).mean() > 0.2
    assert np.abs(px / 255.0 - want).max() <= 0.5 / 255 + 1e-6   # 8-bit rounding only


def test_the_socket_does_not_compress_frames(viewer):
    """A client offering permessage-deflate (browsers do) gets an uncompressed socket: a
    frame's megabyte of pixels would be deflated on the server and inflated on the page
    each frame, tens of milliseconds of a frame's way to the canvas."""
    async def scenario(client):
        ws = await connect(client, compress=15)
        offered = ws.compress
        await ws.close()
        return offered
    assert run(viewer, scenario) == 0


def test_frames_are_raw_on_loopback_and_jpeg_across_a_network_or_as_asked():
    assert frame_encoding(None, "127.0.0.1") == frame_encoding(None, "::1") == "rgba8"
    assert frame_encoding(None, "192.0.2.7") == frame_encoding(None, None) == "jpeg"
    assert frame_encoding("jpeg", "127.0.0.1") == "jpeg"      # e.g. through an ssh tunnel
    assert frame_encoding("rgba8", "192.0.2.7") == "rgba8"
    with pytest.raises(ValueError, match="frames must be one of rgba8, jpeg"):
        frame_encoding("png", "127.0.0.1")


def test_without_simplejpeg_remote_frames_are_raw_and_asking_for_jpeg_names_it(monkeypatch):
    from bcl.viewer import pixels, server

    monkeypatch.setattr(pixels, "jpeg_available", lambda: False)
    monkeypatch.setattr(server, "jpeg_available", lambda: False)
    assert frame_encoding(None, "192.0.2.7") == "rgba8"
    with pytest.raises(ValueError, match="frames=jpeg needs simplejpeg: pip install"):
        frame_encoding("jpeg", "192.0.2.7")


def test_a_page_that_asks_for_jpeg_gets_bcl_render_over_black_and_a_bad_name_one_line(viewer):
    async def scenario(client):
        bad = await client.get(f"/ws?token={TOKEN}&frames=png")
        ws = await client.ws_connect(f"/ws?token={TOKEN}&frames=jpeg")
        await ws.receive(timeout=10)   # info
        await ws.send_str(json.dumps({"type": "set", "filter": "bspline-linear", "iso": 0.45,
                                      "size": [40, 32]}))
        header, px, errors = await next_frame(ws)
        await ws.close()
        return bad.status, await bad.text(), header, px, errors
    status, text, header, px, errors = run(viewer, scenario)
    assert status == 400 and text.startswith("bcl view: frames must be one of rgba8, jpeg")
    assert text.count("\n") == 1 and "got 'png'" in text
    assert header["encoding"] == "jpeg" and px.shape == (32, 40, 3) and not errors
    want = bcl.render(viewer.volume, "bspline-linear", 0.45,
                      bcl.Camera.framing(viewer.volume.bounds), (40, 32))
    assert psnr8(px, over_black8(want)) >= 30


def test_release_after_slow_previews_sends_quarter_half_full_frames():
    viewer = Viewer(bcl.datasets.marschner_lobb(8), label="ML 8")
    for _ in range(5):   # faked: frames measured slow, so the full frame is refined
        viewer.budget.record(render_ms=5000.0, rays=64 * 48, step_multiple=1, full=True)

    async def scenario(client):
        ws = await connect(client)
        await ws.receive(timeout=10)   # info
        await ws.send_str(json.dumps({"type": "set", "size": [64, 48]}))
        await next_frame(ws)
        await ws.send_str(json.dumps({"type": "orbit", "dx": 5, "dy": 0}))
        await next_frame(ws)
        await ws.send_str(json.dumps({"type": "render", "id": 9}))
        frames = [await next_frame(ws) for _ in range(3)]
        await ws.close()
        return frames
    frames = run(viewer, scenario)
    assert [(h["width"], h["height"], h["preview"], h["id"]) for h, _, _ in frames] == [
        (16, 16, True, 9), (32, 24, True, 9), (64, 48, False, 9)]


HOSTILE = ['{"type": "set", "iso": NaN}', "[]", '{"type": ["set"]}', '{"type": {}}',
           '{"type": "set", "size": [9999999, 2]}', '{"type": "zap"}',
           '{"type": "set", "iso": 0.5, "evil": 1}', "x" * 100]


def test_hostile_messages_are_answered_and_the_server_keeps_serving(viewer):
    async def scenario(client):
        ws = await connect(client)
        await ws.receive(timeout=10)
        for bad in HOSTILE:
            await ws.send_str(bad)
        await ws.send_bytes(b"\x00\x01")
        await ws.send_str(json.dumps({"type": "set", "size": [24, 24], "id": 1}))
        frame = await next_frame(ws)
        # a message over the size limit closes that socket only; a new one is served
        await ws.send_str(json.dumps({"type": "set", "filter": "x" * (MAX_WS_MESSAGE_BYTES + 1)}))
        closed = await ws.receive(timeout=10)
        other = await connect(client)
        await other.receive(timeout=10)
        await other.send_str(json.dumps({"type": "set", "size": [20, 20], "id": 2}))
        later = await next_frame(other)
        return frame, closed, later
    (header, _, errors), closed, (later, _, _) = run(viewer, scenario)
    assert len(errors) == len(HOSTILE) + 1 and header["id"] == 1
    # the close frame says why: the bound, in bytes (docs/viewer.md, "Limits")
    assert (closed.type, closed.data) == (aiohttp.WSMsgType.CLOSE, 1009)
    assert f"a message over {MAX_WS_MESSAGE_BYTES} bytes" in closed.extra
    assert later["id"] == 2


def test_a_transfer_function_file_loads_over_the_socket_and_saves_back(viewer):
    """A TF file larger than other messages may be is taken (the socket's bound is the
    largest message's), a bad one answered in one line, and save_tf answers with its JSON."""
    lo, hi = viewer.value_range
    spec = {"colormap": "hot", "opacity": [[lo, 0], [hi, 1]], "value_range": [lo, hi]}
    big = json.dumps(spec, indent=5000)

    async def scenario(client):
        ws = await connect(client)
        await ws.receive(timeout=10)
        await ws.send_str(json.dumps({"type": "load_tf", "text": "{]"}))
        error = json.loads((await ws.receive(timeout=10)).data)
        await ws.send_str(json.dumps({"type": "set", "mode": "dvr", "size": [20, 20]}))
        await ws.send_str(json.dumps({"type": "load_tf", "text": big, "id": 4}))
        header, _, errors = await next_frame(ws)
        while header["id"] != 4:
            header, _, more = await next_frame(ws)
            errors += more
        await ws.send_str(json.dumps({"type": "save_tf", "id": 5}))
        saved = json.loads((await ws.receive(timeout=10)).data)
        await ws.close()
        return error, header, errors, saved
    error, header, errors, saved = run(viewer, scenario)
    assert len(big) > 4096 and error["type"] == "error" and not errors
    assert error["message"].startswith("transfer function is not JSON")
    assert header["state"]["tf_loaded"] is True
    assert (saved["type"], saved["id"]) == ("tf", 5)
    np.testing.assert_array_equal(bcl.TransferFunction.from_dict(json.loads(saved["json"])).table,
                                  bcl.TransferFunction.from_dict(spec).table)


def test_a_refused_setting_is_answered_with_its_id_and_the_state_it_left(viewer):
    """iso's shading offered with its values; 'curvature' with the default filter (no second
    derivatives) is the renderer's one-line refusal, carrying the message's id and the
    state, which is as before: the next frame is Blinn-Phong's, the filter's and mode's.
    A message that does not parse has no id to answer with."""
    async def scenario(client):
        ws = await connect(client)
        info = json.loads((await ws.receive(timeout=10)).data)
        await ws.send_str(json.dumps({"type": "set", "size": [20, 16], "id": 2}))
        header, _, errors = await next_frame(ws)
        await ws.send_str(json.dumps({"type": "set", "shading": "curvature", "iso": 0.4,
                                      "id": 3}))
        refused = json.loads((await ws.receive(timeout=10)).data)
        await ws.send_str('{"type": "set", "shading": "bumps", "id": 4}')
        unparsed = json.loads((await ws.receive(timeout=10)).data)
        await ws.send_str(json.dumps({"type": "render", "id": 5}))
        after, _, more = await next_frame(ws)
        await ws.close()
        return info, header, refused, unparsed, after, errors + more
    info, header, refused, unparsed, after, errors = run(viewer, scenario)
    shading = next(c for c in info["settings"] if c["name"] == "shading")
    assert shading["modes"] == ["iso", "dvr"] and shading["values"]["iso"] == [True, "curvature"]
    assert (refused["type"], refused["id"]) == ("error", 3) and not errors
    assert refused["message"].startswith(
        f"shading 'curvature' needs a filter with second derivatives; filter "
        f"'{header['state']['filter']}' has none") and "\n" not in refused["message"]
    assert refused["state"] == header["state"]   # the iso-value 0.4 was not taken either
    assert "shading" not in refused["state"] and refused["state"]["iso"] != 0.4
    assert set(unparsed) == {"type", "message"} and "'bumps'" in unparsed["message"]
    assert after["id"] == 5 and after["state"] == header["state"]


def test_two_tabs_keep_separate_cameras(viewer):
    async def scenario(client):
        a, b = await connect(client), await connect(client)
        for ws in (a, b):
            await ws.receive(timeout=10)
        await a.send_str(json.dumps({"type": "orbit", "dx": 20, "dy": 0}))
        await a.send_str(json.dumps({"type": "set", "size": [20, 20], "id": 1}))
        await b.send_str(json.dumps({"type": "set", "size": [20, 20], "id": 1}))
        return (await next_frame(a))[0], (await next_frame(b))[0]
    ha, hb = run(viewer, scenario)
    assert ha["state"]["camera"]["azimuth"] == 20 and hb["state"]["camera"]["azimuth"] == 30


def test_other_sites_cannot_open_the_websocket(viewer):
    async def scenario(client):
        with pytest.raises(aiohttp.WSServerHandshakeError) as err:
            await connect(client, headers={"Origin": "http://evil.example"})
        return err.value.status
    assert run(viewer, scenario) == 403


async def handshake_status(client, path, headers):
    """The status of a WebSocket handshake on `path` with `headers` (101 where accepted)."""
    try:
        ws = await client.ws_connect(path, headers=headers)
    except aiohttp.WSServerHandshakeError as err:
        return err.status
    await ws.close()
    return 101


def port_of(client):
    return client.server.port


def test_dns_rebinding_is_refused_on_every_route(viewer):
    """A page of another site whose name resolves to 127.0.0.1 sends its own name as Host
    (and as Origin on the WebSocket): refused with a line saying so, on the page, the
    WebSocket and the static files, even with the token."""
    async def scenario(client):
        evil = f"evil.example:{port_of(client)}"
        page = await client.get(f"/?token={TOKEN}", headers={"Host": evil})
        static = await client.get("/static/page.js", headers={"Host": evil})
        ws = await handshake_status(client, f"/ws?token={TOKEN}",
                                    {"Host": evil, "Origin": f"http://{evil}"})
        return page.status, await page.text(), static.status, ws
    page, text, static, ws = run(viewer, scenario)
    assert (page, static, ws) == (403, 403, 403)
    assert text.startswith("bcl view: Host 'evil.example:") and text.count("\n") == 1
    assert "open the URL bcl view printed" in text


@pytest.mark.parametrize("origin", ["http://evil.example", "null", "https://127.0.0.1",
                                    "http://127.0.0.1.evil.example"])
def test_a_foreign_origin_is_refused_with_a_loopback_host(viewer, origin):
    async def scenario(client):
        page = await client.get(f"/?token={TOKEN}", headers={"Origin": origin})
        return page.status, await handshake_status(client, f"/ws?token={TOKEN}",
                                                   {"Origin": origin})
    assert run(viewer, scenario) == (403, 403)


@pytest.mark.parametrize("query", ["", "?token=", "?token=wrong", f"?token={TOKEN}x"])
def test_the_page_and_websocket_need_the_token(viewer, query):
    async def scenario(client):
        page = await client.get(f"/{query}")
        return (page.status, await page.text(),
                await handshake_status(client, f"/ws{query}", {}))
    status, text, ws = run(viewer, scenario)
    assert (status, ws) == (403, 403)
    assert text.startswith("bcl view: ") and text.count("\n") == 1
    assert "token" in text and "open the URL bcl view printed" in text


@pytest.mark.parametrize("name", ["127.0.0.1", "localhost", "LOCALHOST", "[::1]"])
def test_loopback_names_with_the_token_are_served(viewer, name):
    """Every loopback name, with the server's port or another (a tunnel's), and the
    browser's Origin of that name."""
    async def scenario(client):
        statuses = []
        for port in (port_of(client), 9):
            host = f"{name}:{port}"
            page = await client.get(f"/?token={TOKEN}", headers={"Host": host})
            statuses += [page.status, await handshake_status(
                client, f"/ws?token={TOKEN}", {"Host": host, "Origin": f"http://{host}"})]
        statuses.append((await client.get("/static/viewer.js", headers={"Host": name})).status)
        return statuses
    assert run(viewer, scenario) == [200, 101, 200, 101, 200]


def test_a_server_on_every_interface_knows_addresses_and_its_own_names():
    """--host 0.0.0.0: any address literal (no DNS name can be rebound through one) and the
    machine's names; still no other name."""
    import socket as sockets

    from aiohttp.test_utils import make_mocked_request

    access = Access.for_host("0.0.0.0")
    def refused(host):
        return access.refusal(make_mocked_request(
            "GET", f"/?token={access.token}", headers={"Host": host})) is not None
    assert not any(refused(h) for h in ["192.0.2.7:8000", "[2001:db8::1]:8000",
                                        f"{sockets.gethostname()}:8000", "localhost"])
    assert all(refused(h) for h in ["evil.example:8000", "", "[::1:8000", "a:b:c"])
    assert len(access.token) >= 32 and access.token != Access.for_host("0.0.0.0").token


def test_an_unreadable_volume_fails_before_the_server_starts(tmp_path, capsys):
    (tmp_path / "junk.bcc.zarr").write_text("not a volume")
    assert bcl.cli.main(["view", str(tmp_path / "junk.bcc.zarr"), "--port", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("bcl: error: ") and err.count("\n") == 1


def test_a_port_in_use_is_a_one_line_error(capsys):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert bcl.cli.main(["view", "--port", str(port)]) == 2
    err = capsys.readouterr().err
    assert f"port {port} on 127.0.0.1 is in use" in err and err.count("\n") == 1


def test_snapshots_write_the_view_and_a_camera_that_reproduces_it(viewer, tmp_path):
    import OpenImageIO as oiio

    async def scenario(client):
        ws = await connect(client)
        info = json.loads((await ws.receive(timeout=10)).data)
        for msg in ({"type": "set", "size": [36, 28], "iso": 0.4}, {"type": "orbit", "dx": 14,
                    "dy": -6}, {"type": "snapshot", "id": 9}):
            await ws.send_str(json.dumps(msg))
        while True:
            reply = await ws.receive(timeout=60)
            if reply.type == aiohttp.WSMsgType.TEXT:
                return info, json.loads(reply.data)
    info, reply = run(viewer, scenario, tmp_path)
    assert info["snapshots"] and reply["type"] == "snapshot" and reply["id"] == 9
    meta = json.loads(open(reply["camera"]).read())
    assert reply["image"] == str(tmp_path / "bcl-view-0001.png")
    want = bcl.render(viewer.volume, meta["filter"], meta["iso"], bcl.Camera(**meta["camera"]),
                      meta["size"], step=meta["step"])
    got = oiio.ImageInput.open(reply["image"]).read_image("float")
    assert got.shape == (28, 36, 4) and (want[..., 3] > 0).mean() > 0.2
    assert np.abs(got - want).max() <= 0.5 / 255 + 1e-6


def test_snapshots_are_off_unless_a_folder_is_given(viewer):
    async def scenario(client):
        ws = await connect(client)
        info = json.loads((await ws.receive(timeout=10)).data)
        await ws.send_str('{"type": "snapshot"}')
        return info, json.loads((await ws.receive(timeout=10)).data)
    info, reply = run(viewer, scenario)
    assert not info["snapshots"] and reply["type"] == "error" and "--snapshots" in reply["message"]


def test_a_burst_ends_with_the_last_value_and_skips_stale_frames(viewer):
    async def scenario(client):
        ws = await connect(client)
        await ws.receive(timeout=10)
        await ws.send_str(json.dumps({"type": "set", "size": [64, 64]}))
        for i in range(1, 51):
            await ws.send_str(json.dumps({"type": "set", "iso": 0.2 + 0.01 * i, "id": i}))
        headers = []
        while not headers or headers[-1]["id"] != 50:
            headers.append((await next_frame(ws))[0])
        return headers
    headers = run(viewer, scenario)
    assert headers[-1]["state"]["iso"] == pytest.approx(0.7)
    assert len(headers) < 50   # newest wins: most of the burst was never rendered


def test_a_client_that_leaves_mid_frame_does_not_stop_the_others(viewer):
    async def scenario(client):
        gone = await connect(client)
        await gone.receive(timeout=10)
        await gone.send_str(json.dumps({"type": "set", "size": [256, 256]}))
        await gone.close()
        ws = await connect(client)
        await ws.receive(timeout=10)
        await ws.send_str(json.dumps({"type": "set", "size": [20, 20], "id": 4}))
        return (await next_frame(ws))[0]
    assert run(viewer, scenario)["id"] == 4


def test_a_size_beyond_the_device_limits_is_an_error_and_the_tab_goes_on(viewer,
                                                                          monkeypatch):
    """A device that allows 16 MiB per allocation (as small GPUs and some drivers do): a
    1024^2 frame needs 20 MiB, so it is refused naming the limit; the same tab renders its
    next, smaller frame."""
    monkeypatch.setattr(viewer.device, "limits", dataclasses.replace(
        viewer.device.limits, max_mem_alloc=16 * 2**20))

    async def scenario(client):
        ws = await connect(client)
        await ws.receive(timeout=10)
        await ws.send_str(json.dumps({"type": "set", "size": [1024, 1024], "id": 1}))
        refused = json.loads((await ws.receive(timeout=60)).data)
        await ws.send_str(json.dumps({"type": "set", "size": [24, 24], "id": 2}))
        return refused, (await next_frame(ws))[0]
    refused, header = run(viewer, scenario)
    assert refused["type"] == "error" and "1024 x 1024" in refused["message"]
    assert "16.0 MiB per allocation" in refused["message"]
    assert header["id"] == 2 and header["width"] == 24


def test_a_scan_is_converted_in_memory_and_shown(tmp_path, monkeypatch):
    """`bcl view SCAN`: the scan converted on the fly (nothing written), the same volume as
    bcl convert's out-of-core path (dask, written and loaded back) makes of it."""
    from bcl.conversion.pipeline import convert

    rng = np.random.default_rng(5)
    scan = tmp_path / "s.npy"
    np.save(scan, rng.random((6, 7, 8)).astype(np.float32))
    shown = {}
    monkeypatch.setattr("bcl.viewer.server.serve",
                        lambda viewer, *a, **k: shown.setdefault("volume", viewer.volume))
    assert bcl.cli.main(["view", str(scan), "--port", "0"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.npy"]   # nothing written
    reference = bcl.load(convert(scan, tmp_path / "ref.bcc.zarr", out_of_core=True))
    vol = shown["volume"]
    np.testing.assert_array_equal(vol.a, reference.a)
    np.testing.assert_allclose(vol.b, reference.b, atol=1e-5)
    assert vol.spacing == reference.spacing and vol.origin == reference.origin


def test_bcl_files_are_told_from_scans(tmp_path):
    from bcl.files.lattice_file.metadata import is_bcl_file

    f = bcl.save(bcl.datasets.marschner_lobb(4), tmp_path / "v.bcc.zarr")
    (tmp_path / "g.zarr").mkdir()
    (tmp_path / "g.zarr" / "zarr.json").write_text("{not json")
    np.save(tmp_path / "s.npy", np.zeros((2, 2, 2)))
    assert is_bcl_file(f)
    assert not is_bcl_file(tmp_path / "g.zarr") and not is_bcl_file(tmp_path / "s.npy")
    assert not is_bcl_file(tmp_path / "missing")


# `bcl view` in a child whose open-file limit is 64: its default cap is a quarter, 16
FD_LIMIT, CAP = 64, 16
LIMITED = (SUITE_BUILD + "import resource; hard = resource.getrlimit(resource.RLIMIT_NOFILE)[1]; "
           f"resource.setrlimit(resource.RLIMIT_NOFILE, ({FD_LIMIT}, hard)); " + MAIN)


def test_connections_over_the_cap_are_refused_and_the_server_recovers(device):
    """Under a low open-file limit: CAP clients are served, the extra ones (WebSocket and
    page) get 503 saying why, and once the clients leave a new one is served a frame; no
    traceback meanwhile (before the cap, accept() ran out of descriptors for everyone)."""
    import subprocess
    import sys
    from urllib.parse import urlsplit, urlunsplit

    proc = subprocess.Popen([sys.executable, "-c", LIMITED, "view", "--port", "0", "--device",
                             device.name], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        url = proc.stdout.readline().split(" at ")[1].split()[0]
        parts = urlsplit(url)
        ws_url = urlunsplit(("ws", parts.netloc, "/ws", parts.query, ""))

        async def scenario():
            async with aiohttp.ClientSession(
                    connector=aiohttp.TCPConnector(limit=0, force_close=True)) as http:
                served = [await http.ws_connect(ws_url) for _ in range(CAP)]
                infos = [json.loads((await ws.receive(timeout=20)).data)["type"]
                         for ws in served]
                refused = []
                for _ in range(CAP // 2):
                    with pytest.raises(aiohttp.WSServerHandshakeError) as err:
                        await http.ws_connect(ws_url)
                    refused.append(err.value.status)
                async with http.get(url) as page:
                    answer = page.status, await page.text()
                for ws in served:
                    await ws.close()
                for _ in range(100):   # the server sees the closes within moments
                    try:
                        ws = await http.ws_connect(ws_url)
                        break
                    except aiohttp.WSServerHandshakeError:
                        await asyncio.sleep(0.1)
                await ws.receive(timeout=20)
                await ws.send_str(json.dumps({"type": "set", "size": [20, 20], "id": 3}))
                return infos, refused, answer, (await next_frame(ws))[0]
        infos, refused, (status, text), header = asyncio.run(scenario())
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=30)
    assert infos == ["info"] * CAP and refused == [503] * (CAP // 2) and status == 503
    assert text == (f"bcl view: too many connections (at most {CAP} at once, "
                    f"--max-connections); close other tabs or try again later\n")
    assert header["id"] == 3 and "Traceback" not in err


def test_a_cap_beyond_half_the_open_file_limit_is_a_one_line_error(capsys):
    from bcl.viewer.connections import open_file_limit

    most = open_file_limit() // 2
    for bad in (0, most + 1):
        assert bcl.cli.main(["view", "--port", "0", "--max-connections", str(bad)]) == 2
        one_line(capsys.readouterr().err, f"--max-connections must be in [1, {most}]")


# a stand-in browser ($BROWSER, which Python's webbrowser runs): records its arguments, and
# the page it was given with that page's folder's mode
RECORDER = """import json, os, sys
from urllib.parse import unquote, urlsplit
page = unquote(urlsplit(sys.argv[1]).path)
json.dump({"argv": sys.argv[1:], "page": open(page).read(),
           "mode": os.stat(os.path.dirname(page)).st_mode & 0o777, "path": page},
          open(os.environ["RECORD"], "w"))
"""


def test_open_gives_the_browser_a_private_page_not_the_token(tmp_path, device):
    """`--open`: the browser's command line (which other local users can read) holds a
    page in a 0700 folder that forwards to the token URL; the page is gone once the server
    stops."""
    import os
    import signal
    import subprocess
    import sys

    from support.cli import interruptible_bcl

    (tmp_path / "browser.py").write_text(RECORDER)
    env = {**os.environ, "BROWSER": f"{sys.executable} {tmp_path / 'browser.py'} %s",
           "RECORD": str(tmp_path / "record.json")}
    proc = subprocess.Popen(interruptible_bcl("view", "--port", "0", "--open", "--device",
                                              device.name),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        url = proc.stdout.readline().split(" at ")[1].split()[0]
        for _ in range(200):   # the browser runs once the URL is printed
            if (tmp_path / "record.json").exists() and (tmp_path / "record.json").stat().st_size:
                break
            time.sleep(0.05)
        record = json.loads((tmp_path / "record.json").read_text())
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=30)
    token = url.split("?token=")[1]
    assert len(token) >= 32 and not any(token in arg for arg in record["argv"])
    assert f'url={url}"' in record["page"] and record["mode"] == 0o700
    assert not os.path.exists(record["path"])


def test_running_out_of_descriptors_is_one_warning_line_not_a_traceback_per_accept(capsys):
    """A burst of failed accept()s (asyncio's context for each) prints one line; other
    loop errors still go to asyncio's own handler."""
    import errno

    from bcl.viewer.connections import quiet_fd_exhaustion

    loop = asyncio.new_event_loop()
    seen = []
    loop.default_exception_handler = seen.append
    try:
        quiet_fd_exhaustion(loop)
        for _ in range(300):
            loop.call_exception_handler({"message": "socket.accept() out of system resource",
                                         "exception": OSError(errno.EMFILE, "Too many")})
        other = {"message": "something else", "exception": RuntimeError("x")}
        loop.call_exception_handler(other)
    finally:
        loop.close()
    err = capsys.readouterr().err
    assert err.startswith("bcl view: warning: out of file descriptors") and err.count("\n") == 1
    assert seen == [other]
def floor_step(viewer):
    """The finest step the viewer takes: 1/64 of the smallest spacing (rounded up)."""
    return float(np.nextafter(min(viewer.volume.spacing) / 64, 1))


def big_frame(viewer, size, step=None, **more):
    """A mip frame at `step`, by default the finest: about 1.7e9 samples at 1024^2 on ML 16
    (seconds)."""
    return json.dumps({"type": "set", "mode": "mip", "step": step or floor_step(viewer),
                       "size": list(size), **more})


def test_a_huge_frame_from_a_client_that_leaves_does_not_stall_another(viewer, monkeypatch):
    """The frame of a client that left is abandoned at its next tile: another client's
    frame comes within a few tiles' time, not after the huge one (seconds). (A first tile
    of 2^18 samples: the suite's -cl-opt-disable build runs ~10x slower than users', and a
    default first tile could outlast the bound on its own.)"""
    monkeypatch.setattr(tiles, "FIRST_TILE_SAMPLES", 2**18)
    async def scenario(client):
        gone = await connect(client)
        await gone.receive(timeout=10)
        await gone.send_str(big_frame(viewer, (1024, 1024)))
        await asyncio.sleep(0.2)   # its frame has started
        await gone.close()
        ws = await connect(client)
        await ws.receive(timeout=10)
        await ws.send_str(json.dumps({"type": "set", "size": [20, 20], "id": 4}))
        first = (await next_frame(ws, timeout=3))[0]
        await ws.send_str(json.dumps({"type": "set", "size": [24, 24], "id": 5}))
        return first, (await next_frame(ws, timeout=3))[0]
    first, second = run(viewer, scenario)
    assert first["id"] == 4 and second["id"] == 5


def test_a_big_frame_takes_turns_with_another_clients_frames(viewer, monkeypatch):
    """Two clients, one rendering a frame of about a second in tiles (of 20 ms here, so that
    the frame is tiled whatever the renderer measured before): the other's small frame
    comes first, and then the big one, whole. (A step 8x the finest: the suite's unoptimized
    build would take 20 s for the finest, and the reference as long again.)"""
    monkeypatch.setattr(tiles, "TILE_SECONDS", 0.02)
    monkeypatch.setattr(tiles, "FIRST_TILE_SAMPLES", 2**20)
    step = 8 * floor_step(viewer)

    async def scenario(client):
        big, small = await connect(client), await connect(client)
        for ws in (big, small):
            await ws.receive(timeout=10)
        await big.send_str(big_frame(viewer, (384, 384), step, id=1))
        await asyncio.sleep(0.1)   # its frame has started
        await small.send_str(json.dumps({"type": "set", "size": [20, 20], "id": 2}))
        order = []

        async def collect(ws):
            header, px, errors = await next_frame(ws, timeout=60)
            order.append(header["id"])
            return px, errors
        (big_px, big_errors), _ = await asyncio.gather(collect(big), collect(small))
        return order, big_px, big_errors
    order, big_px, errors = run(viewer, scenario)
    assert order == [2, 1] and not errors
    camera = bcl.Camera.framing(viewer.volume.bounds)
    want = bcl.render(viewer.volume, mode="mip", camera=camera, size=(384, 384),
                      step=step, window=viewer.default_state().window)
    assert np.abs(big_px / 255.0 - want).max() <= 0.5 / 255 + 1e-6   # 8-bit rounding only


def test_newer_input_abandons_a_big_frame_at_its_next_tile(viewer):
    async def scenario(client):
        ws = await connect(client)
        await ws.receive(timeout=10)
        await ws.send_str(big_frame(viewer, (1024, 1024), id=1))
        await asyncio.sleep(0.2)   # its frame has started
        await ws.send_str(json.dumps({"type": "set", "size": [20, 20], "id": 2}))
        return (await next_frame(ws, timeout=3))[0]
    assert run(viewer, scenario)["id"] == 2


def test_frames_over_the_work_limits_are_refused_naming_the_limit(viewer):
    """A step finer than 1/64 of the spacing, and a frame of over 2e9 samples, each get one
    error naming the limit; the tab goes on."""
    async def scenario(client):
        ws = await connect(client)
        await ws.receive(timeout=10)
        replies = []
        for bad in ('{"type":"set","mode":"mip","step":3.5e-5,"size":[1024,1024]}',
                    big_frame(viewer, (2048, 2048)),
                    big_frame(viewer, (1024, 1024), panes=["box-linear", "bspline-linear"])):
            await ws.send_str(bad)
            replies.append(json.loads((await ws.receive(timeout=10)).data))
        await ws.send_str(json.dumps({"type": "set", "size": [20, 20], "id": 3}))
        return replies, await next_frame(ws, timeout=10)
    (floor, budget, panes), (header, _, errors) = run(viewer, scenario)
    assert floor["type"] == "error" and "1/64 of the smallest spacing" in floor["message"]
    for reply in (budget, panes):
        assert reply["type"] == "error" and "limit of 2e+09 samples" in reply["message"]
    assert "2 panes" in panes["message"]
    assert header["id"] == 3 and not errors and header["state"]["step"] is None


def test_a_driver_error_in_a_frame_is_an_error_line_and_the_tab_renders_on(viewer,
                                                                           monkeypatch):
    """An OpenCL error (or a full host memory) from one frame reaches the tab as one error
    line; the tab's render task goes on and serves its next frame (it used to end silently:
    the tab got no more frames)."""
    import pyopencl as cl

    v = viewer
    real, calls = v.render_steps, []

    def flaky(request):
        calls.append(1)
        if len(calls) == 1:
            raise cl.RuntimeError("clEnqueueNDRangeKernel failed: OUT_OF_RESOURCES")
        return real(request)
    monkeypatch.setattr(v, "render_steps", flaky)

    async def scenario(client):
        ws = await connect(client)
        await ws.receive(timeout=10)   # info
        await ws.send_str(json.dumps({"type": "set", "size": [16, 16]}))
        error = json.loads((await ws.receive(timeout=60)).data)
        await ws.send_str(json.dumps({"type": "set", "size": [24, 16]}))
        header, _, _ = await next_frame(ws)
        await ws.close()
        return error, header
    error, header = run(v, scenario)
    assert error["type"] == "error" and "OUT_OF_RESOURCES" in error["message"]
    assert "\n" not in error["message"] and (header["width"], header["height"]) == (24, 16)


def test_a_host_is_a_name_and_port_only():
    """A Host with a user part, a path, a backslash or spaces is refused, even where what
    follows the '@' is loopback (urlsplit read 'evil@localhost' as user 'evil' at localhost);
    --host [::] listens on every interface like '::'."""
    from aiohttp.test_utils import make_mocked_request

    def refused(access, host):
        return access.refusal(make_mocked_request(
            "GET", f"/?token={access.token}", headers={"Host": host})) is not None
    loopback = Access.for_host("127.0.0.1")
    assert all(refused(loopback, h) for h in [
        "evil@localhost", "x@127.0.0.1:8000", "evil.com\\@localhost", "localhost/x",
        "localhost :8000", "localhost:8000:9000", "localhost:99999x"])
    assert not any(refused(loopback, h) for h in ["localhost", "LOCALHOST:8000",
                                                  "127.0.0.1:8000", "[::1]:8000"])
    assert Access.for_host("[::]").any_ip and Access.for_host("::").any_ip

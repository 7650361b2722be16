"""`bcl view` in a real headless browser (Debian's chromium, driven by Playwright): the page
loads, the canvas shows bcl.render's pixels, a known drag gives a known azimuth, the iso
field and the filter select change the frame, and Ctrl-C stops the server cleanly.
BCL_VIEWER_SCREENSHOT=PATH also saves the page (docs/results/viewer.png was taken so)."""
import contextlib
import json
import os
import signal
import subprocess
import time

import numpy as np
import pytest

import bcl
from bcl.rendering.views import VIEWS
from bcl.viewer.messages import MAX_WS_MESSAGE_BYTES
from support import browser as ui
from support.cli import interruptible_bcl
from support.coverage import FULL
from support.frames import over_black8, psnr8

pytestmark = [ui.requires_chromium, FULL]   # FULL: the second tier (tests/conftest.py)
playwright = ui.playwright_api()
ROW_NAMES = "rows => rows.map(r => r.id.replace('setting-', ''))"   # the controls' settings


@pytest.fixture
def server(device):
    """`bcl view --port 0 --no-prebuild` in its own process; yields (process, URL)."""
    yield from serving(device, "--no-prebuild")


def serving(device, *args):
    """`bcl view ARGS --port 0` in its own process; yields (process, URL); stops it with
    SIGINT and checks it ended cleanly."""
    proc = subprocess.Popen(
        interruptible_bcl("view", *args, "--port", "0", "--device", device.name),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    if "http://" not in line:
        proc.kill()
        pytest.fail(f"no URL from bcl view: {line!r} {proc.stderr.read()!r}")
    try:
        yield proc, line.split(" at ")[1].split()[0]
    except BaseException:   # the `with` body failed: stop the server, report that failure
        proc.kill()
        proc.wait()
        raise
    if proc.poll() is None:   # the test's end stops the server as Ctrl-C does, cleanly
        proc.send_signal(signal.SIGINT)
        try:
            code = proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            pytest.fail("bcl view did not stop within 20 s of SIGINT")
        assert code == 0 and "bcl view: stopped" in proc.stderr.read()


def test_the_page_renders_drags_and_switches(server, device):
    proc, url = server
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=ui.CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1000, "height": 600})
        thrown = []   # the page's uncaught exceptions: a handler that throws sends nothing
        page.on("pageerror", lambda exc: thrown.append(str(exc)))
        page.goto(url)
        first = ui.wait_frame(page, "true")
        assert first["state"]["camera"]["azimuth"] == 30 and first["device"] == device.name

        box = page.locator("#view").bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x + 40, y + 10, steps=5)
        page.mouse.up()
        dragged = ui.wait_frame(page, f"h.id > {first['id']}")
        cam = dragged["state"]["camera"]   # 0.5 degree per pixel (docs/viewer.md)
        assert (cam["azimuth"], cam["elevation"]) == (pytest.approx(10), pytest.approx(25))

        page.fill("#iso-value", "0.3")
        page.dispatch_event("#iso-value", "change")
        iso = ui.wait_frame(page, "h.state.iso === 0.3")
        page.select_option("#filter", "dc-linear")
        switched = ui.wait_frame(page, "h.state.filter === 'dc-linear'")
        assert switched["state"]["iso"] == 0.3 and iso["state"]["filter"] == "box-linear"

        iso_pixels = ui.canvas_pixels(page)
        s = switched["state"]
        ml = bcl.datasets.marschner_lobb(64)
        want = bcl.render(ml, "dc-linear", 0.3, ui.camera_of(s), s["size"])
        assert (want[..., 3] > 0).mean() > 0.2
        ui.assert_canvas_is(iso_pixels, want)

        # the settings' controls are the server's declarations (info.settings), one row
        # each, shown in their modes; one the page names nowhere (refine) renders as
        # bcl.render does with it
        controls = page.evaluate("window.bclView.info.settings")
        assert [c["name"] for c in controls] == page.eval_on_selector_all(
            "#settings > .setting", ROW_NAMES)
        iso_default = {c["name"]: c["default"].get("iso") for c in controls}
        assert [c["name"] for c in controls if "iso" in c["modes"] and all(
            iso_default[k] == v for k, v in (c["shown_when"] or {}).items())] == \
            page.eval_on_selector_all("#settings > .setting:not([hidden])", ROW_NAMES)
        # iso's shading: a select (Blinn-Phong or curvature); curvature with dc-linear, which
        # has no second derivatives, is the server's one-line refusal, and the select shows
        # the state again (Blinn-Phong), the curvature settings hidden as before
        assert page.is_visible("#shading-style") and page.is_hidden("#shading")
        assert page.eval_on_selector_all("#shading-style option", "els => els.map(e => "
                                         "e.textContent)") == ["Blinn-Phong", "curvature"]
        page.select_option("#shading-style", '"curvature"')
        page.wait_for_function("window.bclView.errors.length > 0")
        refused = page.evaluate("window.bclView.errors")
        assert refused[0].startswith("shading 'curvature' needs a filter with second "
                                     "derivatives; filter 'dc-linear' has none"), refused
        assert page.input_value("#shading-style") == "true"
        assert page.is_hidden("#setting-curvature_scale") and page.is_visible("#gradient")
        page.uncheck("#refine")
        unrefined = ui.wait_frame(page, "h.state.refine === false")
        want = bcl.render(ml, "dc-linear", 0.3, ui.camera_of(unrefined["state"]), s["size"],
                          refine=False)
        ui.assert_canvas_is(ui.canvas_pixels(page), want)

        # the mode select: mip through the default window
        page.select_option("#mode", "mip")
        mip = ui.wait_frame(page, "h.state.mode === 'mip'")
        want = bcl.render(ml, "dc-linear", camera=ui.camera_of(mip["state"]), size=s["size"],
                          mode="mip", window=mip["state"]["window"])
        ui.assert_canvas_is(ui.canvas_pixels(page), want)

        # dvr through the page's preset is bcl.render's dvr frame, and differs from iso
        page.select_option("#mode", "dvr")
        page.select_option("#tf", "bone ramp")
        dvr = ui.wait_frame(page, "h.state.mode === 'dvr' && h.state.tf === 'bone ramp'")
        assert page.is_hidden("#iso") and page.is_visible("#tf")
        assert page.is_visible("#shading") and page.is_hidden("#shading-style")   # on or off
        assert page.is_hidden("#gradient")   # dvr unshaded: no gradient
        tf = bcl.TransferFunction.from_dict(page.evaluate("window.bclView.info.tf_presets")[
            "bone ramp"])
        want = bcl.render(ml, "dc-linear", camera=ui.camera_of(dvr["state"]), size=s["size"],
                          mode="dvr", tf=tf)
        assert 0 < want[..., 3].max() < 1
        dvr_pixels = ui.canvas_pixels(page)
        ui.assert_canvas_is(dvr_pixels, want)
        assert np.abs(dvr_pixels.astype(int) - iso_pixels).max() > 64   # the frame changed

        # side by side: two panes, each labelled with its filter, time and PSNR
        page.select_option("#panes", "2")
        panes = ui.wait_frame(page, "h.panes.length === 2")
        labels = page.locator(".pane-label").all_inner_texts()
        assert [p["filter"] for p in panes["panes"]] == ["box-nearest", "box-linear"]
        assert len(labels) == 2 and all("PSNR" in t and " ms" in t for t in labels)
        # a pane's own filter select; iso again (the screenshot: box spline beside B-spline)
        page.select_option("#mode", "iso")
        page.select_option("#pane-1", "bspline-linear")
        panes = ui.wait_frame(page, "h.state.mode === 'iso' && h.panes.length === 2 && "
                           "h.panes[1].filter === 'bspline-linear'")
        assert panes["panes"][0]["psnr_db"] != panes["panes"][1]["psnr_db"]
        if os.environ.get("BCL_VIEWER_SCREENSHOT"):
            page.screenshot(path=os.environ["BCL_VIEWER_SCREENSHOT"])
        assert page.evaluate("window.bclView.errors") == refused and thrown == []
        browser.close()

    proc.send_signal(signal.SIGINT)
    start = time.monotonic()
    assert proc.wait(timeout=20) == 0 and time.monotonic() - start < 20
    assert "bcl view: stopped" in proc.stderr.read()


def server_rss_bytes(pid: int) -> int:
    """The server process's resident set (Linux's /proc)."""
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    raise AssertionError("no VmRSS")


def iso_burst(page, values) -> float:
    """50 (or len(values)) input events on the iso slider in one script turn, as a fast drag
    of the slider makes them; the value the slider holds at the end (snapped to its step)."""
    return page.evaluate("""(values) => { const el = document.getElementById('iso');
        for (const v of values) { el.value = v; el.dispatchEvent(new Event('input')); }
        return Number(el.value); }""", values)


@pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="reads /proc (Linux)")
def test_two_tabs_and_bursts_in_the_browser(server):
    """Two tabs keep their own cameras; a burst of 50 slider events ends with the full frame
    of the last value (bcl.render's pixels), with fewer frames than events, and five more
    bursts leave the server's memory flat. The second tab asks for JPEG frames (as across
    a network): its canvas holds bcl.render's colour over black, opaque."""
    proc, url = server
    ml = bcl.datasets.marschner_lobb(64)
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=ui.CHROMIUM, args=["--no-sandbox"])
        tabs = browser.new_context(viewport={"width": 1000, "height": 600})
        one, two = tabs.new_page(), tabs.new_page()   # two tabs of one browser window
        for page, frames in ((one, ""), (two, "&frames=jpeg")):
            page.goto(url + frames)
            ui.wait_frame(page, "true")
        box = one.locator("#view").bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        one.mouse.move(x, y)
        one.mouse.down()
        one.mouse.move(x - 60, y, steps=4)   # azimuth 30 + 30 (docs/viewer.md)
        one.mouse.up()
        moved = ui.wait_frame(one, "h.state.camera.azimuth !== 30")
        assert moved["state"]["camera"]["azimuth"] == pytest.approx(60)

        lo, hi = one.evaluate("window.bclView.info.value_range")
        values = list(np.linspace(lo + 0.2 * (hi - lo), lo + 0.7 * (hi - lo), 50))
        frames = one.evaluate("window.bclView.frames")
        last = iso_burst(one, values)
        # the slider's input events ask for previews: its full frame follows the last
        end = ui.wait_frame(one, f"h.state.iso === {last!r} && !h.preview")
        assert 1 <= one.evaluate("window.bclView.frames") - frames < 50   # newest wins
        s = end["state"]
        want = bcl.render(ml, s["filter"], last, ui.camera_of(s), s["size"])
        assert (want[..., 3] > 0).mean() > 0.2
        ui.assert_canvas_is(ui.canvas_pixels(one), want)

        # the second tab: its own camera and iso-value, untouched by the first's
        two.fill("#iso-value", "0.4")
        two.dispatch_event("#iso-value", "change")
        other = ui.wait_frame(two, "h.state.iso === 0.4")
        assert other["encoding"] == "jpeg"
        assert one.evaluate("window.bclView.last.encoding") == "rgba8"
        other = other["state"]
        assert other["camera"]["azimuth"] == 30 and s["camera"]["azimuth"] == pytest.approx(60)
        want = bcl.render(ml, other["filter"], 0.4, ui.camera_of(other), other["size"])
        got = ui.canvas_pixels(two)
        assert (got[..., 3] == 255).all() and psnr8(got[..., :3], over_black8(want)) >= 30

        before = server_rss_bytes(proc.pid)
        for k in range(5):
            last = iso_burst(one, values[::-1] if k % 2 == 0 else values)
            ui.wait_frame(one, f"h.state.iso === {last!r} && !h.preview")
        grown = server_rss_bytes(proc.pid) - before
        # one 512^2 float32 RGBA frame is 4 MiB: a queue of stale frames, or frames kept per
        # event, would grow by tens of them over 250 events
        assert grown < 2 * 4 * 2**20, f"the server grew by {grown / 2**20:.1f} MiB"
        assert one.evaluate("window.bclView.errors") == two.evaluate("window.bclView.errors") == []
        browser.close()


def test_named_views_and_transfer_function_files_on_the_page(device, tmp_path):
    """The view menu of an LPS file sets Camera.named's direction; "load TF…" sends a file
    that the next frame uses, a bad one shows its one-line error; "save TF" downloads the
    JSON TransferFunction.save writes. The server builds in the background here (bcl view's
    default), and is stopped while it builds: Ctrl-C does not wait for the compiler."""
    rng = np.random.default_rng(1)
    vol = bcl.BCCVolume(*(rng.random((12, 12, 12), np.float32) for _ in "ab"))
    vol.space = "LPS"
    bcl.save(vol, tmp_path / "lps.bcc.zarr")
    spec = {"colormap": "hot", "opacity": [[0, 0], [1, 0.5]], "value_range": [0, 1]}
    (tmp_path / "tf.json").write_text(json.dumps(spec))
    (tmp_path / "bad.json").write_text("{]")
    big = MAX_WS_MESSAGE_BYTES + 1   # a valid file, but larger than any message may be
    (tmp_path / "big.json").write_text(json.dumps(spec).ljust(big))
    with contextlib.contextmanager(serving)(device, str(tmp_path / "lps.bcc.zarr")) as (_, url):
        with playwright.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=ui.CHROMIUM, args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1000, "height": 600})
            page.goto(url)
            first = ui.wait_frame(page, "true")
            options = page.eval_on_selector_all("#view-name option", "els => els.map(e => e.value)")
            assert options == ["", *VIEWS]
            page.select_option("#view-name", "left")
            left = ui.wait_frame(page, f"h.id > {first['id']}")
            w, h = left["state"]["size"]
            want = bcl.Camera.named(bcl.load(tmp_path / "lps.bcc.zarr"), "left", aspect=w / h)
            np.testing.assert_allclose(ui.camera_of(left["state"]).basis()[0], want.basis()[0],
                                       atol=1e-9)
            page.select_option("#mode", "dvr")
            page.set_input_files("#tf-file", str(tmp_path / "tf.json"))
            ui.wait_frame(page, "h.state.tf_loaded && h.state.mode === 'dvr'")
            page.set_input_files("#tf-file", str(tmp_path / "bad.json"))
            page.wait_for_function("window.bclView.errors.length > 0")
            errors = page.evaluate("window.bclView.errors")
            assert errors[0].startswith("transfer function is not JSON"), errors
            # a file over the socket's bound is refused on the page; the connection goes on
            page.set_input_files("#tf-file", str(tmp_path / "big.json"))
            page.wait_for_function("window.bclView.errors.length > 1")
            assert page.evaluate("window.bclView.errors[1]").startswith(
                f"transfer function file big.json of {big} bytes is larger than 256 KiB")
            last = page.evaluate("window.bclView.last.id")
            page.select_option("#view-name", "right")
            assert ui.wait_frame(page, f"h.id > {last}")["state"]["mode"] == "dvr"
            with page.expect_download() as download:
                page.click("#tf-save")
            bcl.TransferFunction.from_dict(spec).save(tmp_path / "want.json")
            got = open(download.value.path()).read()
            assert got == (tmp_path / "want.json").read_text()
            browser.close()

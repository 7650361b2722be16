"""`bcl view` in a real headless browser (Debian's chromium, driven by Playwright): the page
loads, the canvas shows bcl.render's pixels, a known drag gives a known azimuth, the iso
field and the filter select change the frame, and Ctrl-C stops the server cleanly.
BCL_VIEWER_SCREENSHOT=PATH also saves the page (docs/results/viewer.png was taken so)."""
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import bcl

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium (tools/bootstrap.sh "
                                "installs Debian's where apt works)")
playwright = pytest.importorskip("playwright.sync_api",
                                 reason="playwright is not installed (the bcl[viewer] extra)")


@pytest.fixture
def server(device):
    """`bcl view --port 0` in its own process; yields (process, URL)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "bcl.cli", "view", "--port", "0", "--device", device.name],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    if "http://" not in line:
        proc.kill()
        pytest.fail(f"no URL from bcl view: {line!r} {proc.stderr.read()!r}")
    yield proc, line.split(" at ")[1].split()[0]
    if proc.poll() is None:
        proc.kill()
        proc.wait()


def wait_frame(page, condition: str, timeout=60_000):
    """The header of the first full frame whose header `h` satisfies the JS `condition`."""
    page.wait_for_function(f"(() => {{ const h = window.bclView.last; "
                           f"return h && !h.preview && ({condition}); }})()", timeout=timeout)
    return page.evaluate("window.bclView.last")


def canvas_pixels(page) -> np.ndarray:
    data = page.evaluate("""() => { const c = document.getElementById('view');
        return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data); }""")
    w, h = page.evaluate("[document.getElementById('view').width, "
                         "document.getElementById('view').height]")
    return np.array(data, np.uint8).reshape(h, w, 4)


def camera_of(state) -> bcl.Camera:
    c = state["camera"]
    return bcl.Camera.orbit(c["target"], c["azimuth"], c["elevation"], c["distance"], c["fov"])


def assert_canvas_is(got: np.ndarray, want: np.ndarray) -> None:
    """The canvas (straight 8-bit from getImageData) against a premultiplied bcl.render
    frame, compared premultiplied: the PNG's straight colour and alpha each round by half a
    level (1 level premultiplied, as test_core), the canvas stores premultiplied 8-bit (half
    a level) and getImageData rounds the straight colour again (at most half a level times
    alpha): within 2 levels."""
    got = got.astype(np.float64) / 255
    assert np.abs(got[..., :3] * got[..., 3:] - want[..., :3]).max() <= 2 / 255 + 1e-6


def test_the_page_renders_drags_and_switches(server, device):
    proc, url = server
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1000, "height": 600})
        page.goto(url)
        first = wait_frame(page, "true")
        assert first["state"]["camera"]["azimuth"] == 30 and first["device"] == device.name

        box = page.locator("#view").bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x + 40, y + 10, steps=5)
        page.mouse.up()
        dragged = wait_frame(page, f"h.id > {first['id']}")
        cam = dragged["state"]["camera"]   # 0.5 degree per pixel (docs/viewer.md)
        assert (cam["azimuth"], cam["elevation"]) == (pytest.approx(10), pytest.approx(25))

        page.fill("#iso-value", "0.3")
        page.dispatch_event("#iso-value", "change")
        iso = wait_frame(page, "h.state.iso === 0.3")
        page.select_option("#filter", "dc-linear")
        switched = wait_frame(page, "h.state.filter === 'dc-linear'")
        assert switched["state"]["iso"] == 0.3 and iso["state"]["filter"] == "box-linear"

        iso_pixels = canvas_pixels(page)
        s = switched["state"]
        ml = bcl.datasets.marschner_lobb(64)
        want = bcl.render(ml, "dc-linear", 0.3, camera_of(s), s["size"])
        assert (want[..., 3] > 0).mean() > 0.2
        assert_canvas_is(iso_pixels, want)

        # the mode select: mip through the default window
        page.select_option("#mode", "mip")
        mip = wait_frame(page, "h.state.mode === 'mip'")
        want = bcl.render(ml, "dc-linear", camera=camera_of(mip["state"]), size=s["size"],
                          mode="mip", window=mip["state"]["window"])
        assert_canvas_is(canvas_pixels(page), want)

        # dvr through the page's preset is bcl.render's dvr frame, and differs from iso
        page.select_option("#mode", "dvr")
        page.select_option("#tf", "bone ramp")
        dvr = wait_frame(page, "h.state.mode === 'dvr' && h.state.tf === 'bone ramp'")
        assert page.is_hidden("#iso") and page.is_visible("#tf")
        tf = bcl.TransferFunction.from_dict(page.evaluate("window.bclView.info.tf_presets")[
            "bone ramp"])
        want = bcl.render(ml, "dc-linear", camera=camera_of(dvr["state"]), size=s["size"],
                          mode="dvr", tf=tf)
        assert 0 < want[..., 3].max() < 1
        dvr_pixels = canvas_pixels(page)
        assert_canvas_is(dvr_pixels, want)
        assert np.abs(dvr_pixels.astype(int) - iso_pixels).max() > 64   # the frame changed

        # side by side: two panes, each labelled with its filter, time and PSNR
        page.select_option("#panes", "2")
        panes = wait_frame(page, "h.panes.length === 2")
        labels = page.locator(".pane-label").all_inner_texts()
        assert [p["filter"] for p in panes["panes"]] == ["box-nearest", "box-linear"]
        assert len(labels) == 2 and all("PSNR" in t and " ms" in t for t in labels)
        if os.environ.get("BCL_VIEWER_SCREENSHOT"):
            page.screenshot(path=os.environ["BCL_VIEWER_SCREENSHOT"])
        assert page.evaluate("window.bclView.errors") == []
        browser.close()

    proc.send_signal(signal.SIGINT)
    start = time.monotonic()
    assert proc.wait(timeout=20) == 0 and time.monotonic() - start < 20
    assert "bcl view: stopped" in proc.stderr.read()

"""What the browser tests share: Debian's chromium, the canvas's pixels, the camera a frame
header names, and the comparison of a canvas with a bcl.render frame."""
import shutil

import numpy as np
import pytest

import bcl

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
# a browser test module's mark: skipped, saying why, without Debian's chromium
requires_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="no chromium (tools/bootstrap.sh installs Debian's where apt works)")


def playwright_api():
    """Playwright's sync API, or the calling test module skipped saying which extra brings it
    (Debian's chromium is driven; Playwright's own browser download is not needed)."""
    return pytest.importorskip("playwright.sync_api",
                               reason="playwright is not installed (the bcl[viewer] extra)")


PAGE = "window.bclView"                                               # the page's record
WIDGET = "(document.querySelector('.bcl-view') || {}).bclView"        # a widget's, in a cell


def wait_frame(page, condition: str, record: str = PAGE, timeout=180_000):
    """The header of the first full frame whose header `h` satisfies the JS `condition`, as
    the viewer's `record` (viewer.js: the page's or a widget cell's) holds it; `timeout` in
    ms is long: a frame after a switch compiles its program, tens of seconds on a loaded
    2-core machine."""
    page.wait_for_function(f"(() => {{ const r = {record}; const h = r && r.last; "
                           f"return h && !h.preview && ({condition}); }})()", timeout=timeout)
    return page.evaluate(f"{record}.last")


def canvas_pixels(page, selector: str = "#view") -> np.ndarray:
    """The canvas `selector` as straight 8-bit RGBA (getImageData), (height, width, 4)."""
    w, h, data = page.evaluate("""(sel) => { const c = document.querySelector(sel);
        return [c.width, c.height,
                Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data)]; }""",
                               selector)
    return np.array(data, np.uint8).reshape(h, w, 4)


def camera_of(state) -> bcl.Camera:
    """The bcl.Camera of a frame header's state (its orbit)."""
    c = state["camera"]
    return bcl.Camera.orbit(c["target"], c["azimuth"], c["elevation"], c["distance"], c["fov"])


def assert_canvas_is(got: np.ndarray, want: np.ndarray) -> None:
    """The canvas (straight 8-bit from getImageData) against a premultiplied bcl.render
    frame, compared premultiplied: the frame's straight colour and alpha each round by half a
    level (1 level premultiplied, as test_core), the canvas stores premultiplied 8-bit (half
    a level) and getImageData rounds the straight colour again (at most half a level times
    alpha): within 2 levels."""
    got = got.astype(np.float64) / 255
    assert np.abs(got[..., :3] * got[..., 3:] - want[..., :3]).max() <= 2 / 255 + 1e-6

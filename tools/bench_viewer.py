"""`bcl view` measured in the real browser (Debian's chromium driven by Playwright, as
tests/viewer/test_browser.py does): frames per second received during a scripted 4 s drag,
latency from input to the frame on the canvas (p50/p95) for an iso-slider change (to its
full frame, and to its first frame: a preview where the budget sizes one) and for the
release of a drag, where each frame's time goes (the frame headers' clock), and the time
to switch filter and mode. On the shipped stent, or on a scan or BCC file given with
--scan. Writes JSON (docs/results/bench_viewer.json).

    PYTHONPATH=. .venv/bin/python tools/bench_viewer.py [--scan FILE] [--out PATH]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from bcl.files.atomic import write_text

ROOT = Path(__file__).resolve().parents[1]
STENT = ROOT / "data" / "stent.bcc.zarr"
DRAG_S = 4.0
REPEATS = 7   # slider changes and releases measured


def start_server(volume: str, fps: float, prebuild: bool) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, "-m", "bcl.cli", "view", volume, "--port", "0",
                             "--fps", str(fps), *(() if prebuild else ("--no-prebuild",))],
                            stdout=subprocess.PIPE, text=True,
                            cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    line = proc.stdout.readline()
    if "http://" not in line:
        proc.kill()
        raise SystemExit(f"bench_viewer: no URL from bcl view: {line!r}")
    return proc, line.split(" at ")[1].split()[0]


# in the page: resolves with performance.now() at the first animation frame (the page's
# paint) after a frame with h satisfying COND, past the SINCEth, was drawn
WAIT = """([cond, since]) => new Promise((resolve) => {
  const tick = () => { const h = window.bclView.last;
    if (window.bclView.frames > since && h && eval(cond)) resolve(performance.now());
    else requestAnimationFrame(tick); };
  tick(); })"""


# in the page: pointermove events on the canvas every 16 ms for MS ms, circling (X, Y) as
# the mouse is held down; resolves with the number of moves
DRAG = """([x, y, ms]) => new Promise((resolve) => {
  const canvas = document.getElementById("view"), t0 = performance.now();
  let k = 0;
  const timer = setInterval(() => {
    k += 1;
    canvas.dispatchEvent(new PointerEvent("pointermove", { bubbles: true, pointerId: 1,
      clientX: x + 60 * Math.sin(k / 20), clientY: y + 20 * Math.cos(k / 20) }));
    if (performance.now() - t0 >= ms) { clearInterval(timer); resolve(k); }
  }, 16); })"""


def frames(page) -> int:
    return page.evaluate("window.bclView.frames")


def wait_full(page, since: int) -> float:
    return page.evaluate(WAIT, ["!h.preview", since])


def idle(page) -> None:
    """Until the server is quiet: no frame for 0.5 s."""
    n = frames(page)
    while True:
        time.sleep(0.5)
        if frames(page) == n:
            return
        n = frames(page)


def percentiles(ms: list[float]) -> dict:
    return {"p50_ms": float(np.percentile(ms, 50)), "p95_ms": float(np.percentile(ms, 95)),
            "runs_ms": [round(m, 1) for m in ms]}


def log_since(page, since: int) -> list[dict]:
    """The page's per-frame times (window.bclView.log) of the frames after the `since`th."""
    return page.evaluate("""(k) => { const n = window.bclView.frames - k;
        return n > 0 ? window.bclView.log.slice(-n) : []; }""", since)


def where_time_goes(log: list[dict]) -> dict:
    """Medians over frames of each leg of a frame's path (ms, on the wall clock the server's
    headers and the page share): input handled to render start (waiting for the frame
    before), render (with the renderer's set-up), encode and hand-off to the socket, socket
    to the page's handler, and the page's decode and draw; and the interval between frames
    drawn, the budget's sizes and levels as counts."""
    def median(values) -> float | None:
        values = [v for v in values if v is not None]
        return round(float(np.median(values)), 2) if values else None

    legs = {"wait_ms": ("input", "start"), "render_ms": ("start", "rendered"),
            "encode_send_ms": ("rendered", "sent"), "transport_ms": ("sent", "received"),
            "draw_ms": ("received", "drawn"), "input_to_drawn_ms": ("input", "drawn")}
    out = {name: median(f[b] - f[a] for f in log if f.get(a) and f.get(b))
           for name, (a, b) in legs.items()}
    drawn = [f["drawn"] for f in log]
    out["interval_ms"] = median(np.diff(drawn)) if len(drawn) > 1 else None
    sizes: dict[str, int] = {}
    for f in log:
        key = f"{f['width']} level {f['level']}"
        sizes[key] = sizes.get(key, 0) + 1
    out["sizes"] = sizes
    return out


def refinement(log: list[dict]) -> list[list]:
    """The frames after one input: [width, level, ms from the input to the frame drawn,
    its render ms]."""
    return [[f["width"], f["level"], round(f["drawn"] - f["input"], 1), round(f["render_ms"], 1)]
            for f in log]


def measure(page) -> dict:
    page.evaluate(WAIT, ["true", 0])
    idle(page)
    box = page.locator("#view").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    # the drag: a pointer move every 16 ms (a 60 Hz mouse) for DRAG_S seconds, dispatched
    # in the page between the real mouse's down and up (Playwright's mouse.move, one
    # round trip to the browser each, made only ~24 moves/s under load: the drag's rate
    # was the script's)
    page.mouse.move(x, y)
    page.mouse.down()
    n0 = frames(page)
    moves = page.evaluate(DRAG, [x, y, DRAG_S * 1e3])
    drag_frames = frames(page) - n0
    drag_log = log_since(page, n0)
    last = page.evaluate("window.bclView.last")
    since = frames(page)
    t_up = page.evaluate("performance.now()")
    page.mouse.up()
    release = [wait_full(page, since) - t_up]
    release_logs = [log_since(page, since)]
    for _ in range(REPEATS - 1):   # short drags, each released
        idle(page)
        page.mouse.move(x, y)
        page.mouse.down()
        for j in range(10):
            page.mouse.move(x + 3 * j, y)
            time.sleep(0.016)
        since, t_up = frames(page), page.evaluate("performance.now()")
        page.mouse.up()
        release.append(wait_full(page, since) - t_up)
        release_logs.append(log_since(page, since))
    slider, slider_logs, slider_first = [], [], []
    lo, hi = page.evaluate("[Number(document.querySelector('#iso').min), "
                           "Number(document.querySelector('#iso').max)]")
    for i in range(REPEATS):
        idle(page)
        value = lo + (0.3 + 0.05 * i) * (hi - lo)
        since = frames(page)
        t = page.evaluate("""(v) => { const el = document.querySelector('#iso'); el.value = v;
            const t = performance.now(); el.dispatchEvent(new Event('input')); return t; }""",
                          value)
        slider_first.append(page.evaluate(WAIT, ["true", since]) - t)   # a preview, or full
        slider.append(wait_full(page, since) - t)
        slider_logs.append(log_since(page, since))

    def switch(selector: str, value: str) -> float:
        idle(page)
        since = frames(page)
        t = page.evaluate("""([sel, v]) => { const el = document.querySelector(sel);
            el.value = v; const t = performance.now(); el.dispatchEvent(new Event('change'));
            return t; }""", [selector, value])
        return wait_full(page, since) - t
    names = page.evaluate("window.bclView.info.filters.map((f) => f.name)")
    other = next(n for n in names if n != page.evaluate("window.bclView.last.state.filter"))
    return {"drag": {"seconds": DRAG_S, "frames": drag_frames, "fps": drag_frames / DRAG_S,
                     "pointer_moves_per_s": moves / DRAG_S,
                     "last_preview": {k: last[k] for k in ("width", "height", "step", "level",
                                                           "render_ms", "encode_ms")},
                     "per_frame": where_time_goes(drag_log)},
            "release_to_full_frame": {**percentiles(release),
                                      "frames": [refinement(log) for log in release_logs],
                                      "full_frame": where_time_goes(
                                          [log[-1] for log in release_logs if log])},
            "slider_to_frame": {**percentiles(slider),
                                "per_frame": where_time_goes(sum(slider_logs, [])),
                                "frames": [refinement(log) for log in slider_logs]},
            "slider_to_first_frame": percentiles(slider_first),
            "switch_filter_ms": switch("#filter", other),
            "switch_mode_ms": switch("#mode", "dvr"),
            "builds_left_at_switch": len(page.evaluate("window.bclView.builds || {building: []}")
                                         ["building"])}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scan", help="a scan bcl convert reads, or a BCC file (default: stent)")
    ap.add_argument("--fps", type=float, default=30.0, help="bcl view's frame budget (30)")
    ap.add_argument("--warm-s", type=float, default=60.0,
                    help="most seconds to wait for the background builds first (60)")
    ap.add_argument("--no-prebuild", action="store_true",
                    help="bcl view --no-prebuild: measure with no background builds (the "
                         "switches then include their builds)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "results" / "bench_viewer.json"))
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    volume = args.scan or str(STENT)
    proc, url = start_server(volume, args.fps, not args.no_prebuild)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1000, "height": 600})
            page.goto(url)
            page.evaluate(WAIT, ["true", 0])
            t0 = time.perf_counter()
            while (time.perf_counter() - t0 < args.warm_s and
                   (page.evaluate("window.bclView.builds") or {}).get("building")):
                time.sleep(0.5)
            shown = volume if args.scan else os.path.relpath(volume, ROOT)
            result = {"volume": shown, "device": page.evaluate("window.bclView.info.device"),
                      "builds_s": time.perf_counter() - t0, "prebuild": not args.no_prebuild,
                      "fps_budget": args.fps,
                      "size": page.evaluate("window.bclView.last.state.size"),
                      "cpu": platform.processor() or platform.machine(),
                      "load_average": os.getloadavg(), **measure(page)}
            result["load_average_after"] = os.getloadavg()
            browser.close()
        write_text(Path(args.out), json.dumps(result, indent=1) + "\n")   # before the stop
        print(json.dumps(result, indent=1))
    finally:
        proc.send_signal(signal.SIGINT)
        try:   # the server waits for the background build in progress (up to 30 s)
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return 0


if __name__ == "__main__":
    sys.exit(main())

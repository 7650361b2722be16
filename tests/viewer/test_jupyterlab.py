"""bcl.widget in a real JupyterLab: a JupyterLab server on loopback (everything it writes in
a temporary folder), Debian's chromium opens a notebook, runs its cell, and the widget's
canvas shows bcl.render's pixels; its iso field changes the frame through the kernel's comm.
BCL_WIDGET_SCREENSHOT=PATH also saves the page (docs/results/widget-jupyterlab.png was taken
so).
"""
import json
import os
import signal
import subprocess
import sys
import time
import urllib.request
from importlib.util import find_spec
from pathlib import Path

import pytest

import bcl
from support import browser as ui
from support.coverage import FULL

# JupyterLab, its kernel and anywidget run in the child: looked for, not imported (seconds)
MISSING = [(name, extra) for name, extra in (("jupyterlab", "test"), ("ipykernel", "test"),
                                            ("anywidget", "viewer")) if find_spec(name) is None]
pytestmark = [ui.requires_chromium, FULL,   # FULL: the second tier (tests/conftest.py)
              pytest.mark.skipif(bool(MISSING), reason=", ".join(
                  f"{n} is not installed (the bcl[{e}] extra)" for n, e in MISSING))]
playwright = ui.playwright_api()

CELL = ('import bcl\n'
        'w = bcl.widget(bcl.datasets.marschner_lobb(16), label="ML 16", prebuild=False)\n'
        'w')


def notebook(path: Path) -> None:
    """A notebook of one code cell (CELL) with the venv's python3 kernel."""
    path.write_text(json.dumps({
        "nbformat": 4, "nbformat_minor": 5,
        "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3",
                                    "language": "python"}},
        "cells": [{"cell_type": "code", "id": "bcl-widget", "metadata": {},
                   "execution_count": None, "outputs": [], "source": CELL}]}))


@pytest.fixture
def jupyterlab(tmp_path, device):
    """JupyterLab on 127.0.0.1 with a free port, its config, data, runtime, settings and
    workspaces in tmp_path (nothing of the user's is read or written); yields its URL and
    token once its API answers; stops its whole process group at the end."""
    home = tmp_path / "jupyter"
    env = {**os.environ, "JUPYTER_CONFIG_DIR": str(home / "config"),
           "JUPYTER_DATA_DIR": str(home / "data"), "JUPYTER_RUNTIME_DIR": str(home / "run"),
           "JUPYTERLAB_SETTINGS_DIR": str(home / "settings"),
           "JUPYTERLAB_WORKSPACES_DIR": str(home / "workspaces"),
           "IPYTHONDIR": str(home / "ipython"), "JUPYTER_PLATFORM_DIRS": "1",
           "BCL_DEVICE": device.name,
           "BCL_BUILD_OPTIONS": "-cl-opt-disable"}   # the widget renders iso only: 2.5x sooner
    settings = home / "settings" / "@jupyterlab" / "apputils-extension"
    settings.mkdir(parents=True)   # no news or update pop-ups (they would ask the network)
    (settings / "notification.jupyterlab-settings").write_text(
        json.dumps({"fetchNews": "false", "checkForUpdates": False}))
    root = tmp_path / "notebooks"
    root.mkdir()
    notebook(root / "widget.ipynb")
    log_path = tmp_path / "jupyterlab.log"
    with open(log_path, "w") as log:
        # its own process group: SIGTERM lets it shut its kernel down (stop)
        proc = subprocess.Popen(
            [sys.executable, "-m", "jupyterlab", "--no-browser", "--ServerApp.ip=127.0.0.1",
             "--ServerApp.port=0", f"--ServerApp.root_dir={root}",
             "--IdentityProvider.token=bcl-test", "--LabApp.expose_app_in_browser=True",
             "--LabApp.news_url=", "--LabApp.extension_manager=readonly",
             "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
             *(["--allow-root"] if os.geteuid() == 0 else [])],
            env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        url = listening(proc, home / "run", time.monotonic() + 90)
        if url is None:
            pytest.fail(f"JupyterLab did not start: {log_path.read_text()}")
        yield url, "bcl-test"
    finally:
        stop(proc)


def listening(proc, runtime, deadline) -> str | None:
    """JupyterLab's URL once its API answers: the runtime file (written before the socket
    is bound, and not atomically) gives the port, /api/status says it serves."""
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            info = json.loads(next(runtime.glob("jpserver-*.json")).read_text())
            url = f"http://127.0.0.1:{info['port']}"
            with urllib.request.urlopen(f"{url}/api/status?token={info['token']}",
                                        timeout=5) as answer:
                if answer.status == 200:
                    return url
        except (StopIteration, ValueError, KeyError, OSError):
            pass
        time.sleep(0.25)
    return None


def stop(proc) -> None:
    """SIGTERM to JupyterLab's process group (it shuts its kernel down), SIGKILL after 20 s."""
    for sig, wait in ((signal.SIGTERM, 20), (signal.SIGKILL, 10)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=wait)
            break
        except subprocess.TimeoutExpired:
            continue


def test_the_widget_renders_in_jupyterlab(jupyterlab):
    url, token = jupyterlab
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=ui.CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        page.goto(f"{url}/lab/tree/widget.ipynb?token={token}")
        page.wait_for_function("window.jupyterapp && window.jupyterapp.shell.currentWidget"
                               " && window.jupyterapp.shell.currentWidget.sessionContext"
                               " && window.jupyterapp.shell.currentWidget.sessionContext"
                               ".session", timeout=120_000)
        page.evaluate("window.jupyterapp.commands.execute('notebook:run-all-cells')")
        first = ui.wait_frame(page, "true", ui.WIDGET, timeout=180_000)
        s = first["state"]
        ml = bcl.datasets.marschner_lobb(16)
        want = bcl.render(ml, s["filter"], s["iso"], ui.camera_of(s), s["size"])
        assert (want[..., 3] > 0).mean() > 0.2
        ui.assert_canvas_is(ui.canvas_pixels(page, '.bcl-view canvas'), want)

        # the widget's iso field goes through the kernel's comm and back
        field = page.locator(".bcl-view #iso-value")
        field.fill("0.3")
        field.dispatch_event("change")
        iso = ui.wait_frame(page, "h.state.iso === 0.3", ui.WIDGET, timeout=180_000)
        want = bcl.render(ml, iso["state"]["filter"], 0.3, ui.camera_of(iso["state"]),
                          iso["state"]["size"])
        ui.assert_canvas_is(ui.canvas_pixels(page, '.bcl-view canvas'), want)
        assert page.evaluate(f"{ui.WIDGET}.errors") == []
        if os.environ.get("BCL_WIDGET_SCREENSHOT"):
            page.screenshot(path=os.environ["BCL_WIDGET_SCREENSHOT"])
        browser.close()

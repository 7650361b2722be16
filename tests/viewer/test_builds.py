"""The viewer's background builds: every (filter, mode) program built at start, the status
the page shows, and a filter whose build fails marked unavailable while the others work."""
import json
import struct
import subprocess
import sys

import pyopencl as cl
import pytest

import bcl
from bcl.rendering.modes import gradient_kind
from bcl.viewer import builds as builds_module
from bcl.viewer.builds import Builds, first_error
from bcl.viewer.core import Viewer
from bcl.viewer.messages import BadMessage, parse
from support.cli import SUITE_BUILD

LOG = ("clBuildProgram failed: BUILD_PROGRAM_FAILURE\n\nBuild on <pocl>:\n\n"
       "<kernel>:3:5: error: use of undeclared identifier 'x'\n<kernel>:9:1: error: later\n")


def send(session, **msg):
    session.handle(parse(json.dumps(msg)))


@pytest.fixture
def viewer(monkeypatch):
    v = Viewer(bcl.datasets.marschner_lobb(8), label="ML 8")
    good, bad = "box-linear", "dc-linear"
    real = builds_module.make_renderer

    def failing(viewer, spec, mode):
        if spec.startswith(bad) and mode == "iso":
            raise cl.RuntimeError(LOG)
        return real(viewer, spec, mode)
    monkeypatch.setattr(builds_module, "make_renderer", failing)
    v.builds = Builds(v, ["iso"])
    v.builds.waiting = [(good, "iso"), (bad, "iso")]   # two builds keep the test short
    return v


def test_first_error_is_the_logs_first_error_line():
    assert first_error(LOG) == "<kernel>:3:5: error: use of undeclared identifier 'x'"
    assert first_error("no such device\nmore") == "no such device"


def test_background_builds_report_progress_and_failures(viewer):
    assert viewer.info()["builds"]["building"] == ["box-linear (iso)", "dc-linear (iso)"]
    viewer.builds.start()
    viewer.builds.join(120)
    status = viewer.builds.to_json()
    assert status["building"] == []
    assert status["failed"] == [{"filter": "dc-linear", "mode": "iso",
                                 "error": "<kernel>:3:5: error: use of undeclared identifier 'x'"}]
    # the failed filter is refused with its error; the other renders, its program already built
    s = viewer.session()
    with pytest.raises(BadMessage, match="dc-linear.*unavailable.*undeclared identifier"):
        send(s, type="set", filter="dc-linear")
    programs = len(viewer.device.kernels)
    send(s, type="set", filter="box-linear", size=[16, 16])
    frame = viewer.render(s.take())
    assert len(viewer.device.kernels) == programs          # nothing was built for the frame
    assert frame.header["builds"]["building"] == []
    send(s, type="set", mode="dvr", filter="box-linear")   # not failed in dvr: allowed


def test_a_build_that_raises_anything_is_a_failure_not_a_build_forever(monkeypatch):
    """An unexpected exception in a build (not a driver's error) marks that build failed
    with its message; the thread goes on and ends, so the page stops showing it building."""
    v = Viewer(bcl.datasets.marschner_lobb(8), label="ML 8")

    def broken(viewer, spec, mode):
        raise KeyError("a bug")
    monkeypatch.setattr(builds_module, "make_renderer", broken)
    v.builds = Builds(v, ["iso"])
    v.builds.waiting = [("box-linear", "iso"), ("dc-linear", "iso")]
    v.builds.start()
    v.builds.stop(timeout=60)            # waits for the thread
    assert not v.builds._thread.is_alive()
    status = v.builds.to_json()
    assert status["building"] in ([], ["dc-linear (iso)"])   # stopped after the one in progress
    assert status["failed"][0] == {"filter": "box-linear", "mode": "iso",
                                   "error": "KeyError: 'a bug'"}


def test_renderers_are_made_one_at_a_time(monkeypatch):
    """The builds' thread and the render thread never construct renderers at once (their
    upload and program caches are shared): make_renderer holds the viewer's build lock."""
    v = Viewer(bcl.datasets.marschner_lobb(8), label="ML 8")
    seen = []

    class Probe:
        def __init__(self, *args, **kwargs):
            seen.append(v.build_lock.locked())
    monkeypatch.setattr(builds_module, "Renderer", Probe)
    builds_module.make_renderer(v, "box-linear", "iso")
    assert seen == [True] and not v.build_lock.locked()


def test_a_build_renders_one_small_launch(monkeypatch):
    """PoCL compiles a kernel's work-group function at its first launch; the tiles of a big
    frame launch at no global offset (tests/rendering/test_tiles.py), so one launch of the
    build's small frame compiles all that the user's frames launch."""
    from bcl.rendering import renderer as renderer_module

    launches = []

    class Recorded(renderer_module.TilePlan):
        def __iter__(self):
            for start, stop in super().__iter__():
                launches.append((start, stop))
                yield start, stop
    monkeypatch.setattr(renderer_module, "TilePlan", Recorded)
    v = Viewer(bcl.datasets.marschner_lobb(8), label="ML 8")
    v.builds = Builds(v, ["iso"])
    v.builds.waiting = [("box-linear", "iso")]
    v.builds.start()
    v.builds.join(120)
    assert v.builds.to_json()["failed"] == []
    assert len(launches) == 1 and launches[0][0] == 0, launches


@pytest.fixture
def building(monkeypatch):
    """A viewer whose background build of dc-linear in iso is compiling its first launches
    (a stand-in warm-up that holds until `release` is set); its renderer is made, the
    program built. Yields (viewer, release, the warm-up's queues)."""
    import threading

    v = Viewer(bcl.datasets.marschner_lobb(8), label="ML 8")
    compiling, release, queues = threading.Event(), threading.Event(), []

    def slow_warm(renderer, camera, settings):   # stands in for the first launches' compile
        queues.append(renderer.queue)
        compiling.set()
        assert release.wait(60)
    monkeypatch.setattr(builds_module, "warm", slow_warm)
    v.builds = Builds(v, ["iso"])
    v.builds.waiting = [("dc-linear", "iso")]
    v.builds.start()
    try:
        assert compiling.wait(120)
        yield v, release, queues
    finally:
        release.set()
        v.builds.join(120)


def test_a_build_compiling_does_not_hold_up_frames_of_other_filters(building):
    """A build's first launches compile for seconds (PoCL): they run on the build's own
    queue, off the render lock, so another session's frame of another filter renders while
    a session's frame of the filter being built waits for the build (outside the lock: it
    would compile those launches again under it), and renders once it ends."""
    import threading

    v, release, queues = building
    a, b = v.session(), v.session()
    send(a, type="set", filter="dc-linear", size=[16, 16])
    send(b, type="set", filter="box-linear", size=[16, 16])
    ra, rb = a.take(), b.take()
    done_a, done_b = threading.Event(), threading.Event()
    threading.Thread(target=lambda: (v.render(ra), done_a.set()), daemon=True).start()
    assert not done_a.wait(0.5)   # a waits for the build
    threading.Thread(target=lambda: (v.render(rb), done_b.set()), daemon=True).start()
    assert done_b.wait(30), "a frame of another filter waited for the build's compile"
    assert not done_a.is_set() and not v.lock.locked() and v.building(ra.state)
    assert queues[0] is not None and queues[0] is not v.device.queue
    release.set()
    assert done_a.wait(60) and not v.building(ra.state)
    v.builds.join(120)
    assert v.builds.to_json()["building"] == []


def test_a_tab_waiting_for_a_build_does_not_hold_up_another_tabs_frames(building):
    """The server's render thread is one: a tab whose frame waits for the build of its
    filter waits off it (polling the build), so another tab's frame of another filter comes
    meanwhile; the first tab's frame comes once the build ends."""
    import asyncio

    aiohttp = pytest.importorskip("aiohttp", reason="the bcl[viewer] extra is not installed")
    from aiohttp.test_utils import TestClient, TestServer

    from bcl.viewer.server import make_app
    from support.viewer_access import ACCESS, connect

    v, release, _ = building

    async def frame_id(ws, timeout):
        while True:   # past the info and the builds' progress messages
            msg = await ws.receive(timeout=timeout)
            if msg.type == aiohttp.WSMsgType.BINARY:
                (n,) = struct.unpack(">I", msg.data[:4])
                return json.loads(msg.data[4:4 + n])["id"]

    async def scenario(client):
        a, b = await connect(client), await connect(client)
        await a.send_str(json.dumps({"type": "set", "filter": "dc-linear", "size": [16, 16],
                                     "id": 1}))
        await asyncio.sleep(0.2)   # a's frame waits for the build
        await b.send_str(json.dumps({"type": "set", "filter": "box-linear",
                                     "size": [16, 16], "id": 2}))
        b_first = await frame_id(b, 30)
        with pytest.raises(asyncio.TimeoutError):
            await frame_id(a, 0.3)
        release.set()
        return b_first, await frame_id(a, 60)

    async def main():
        async with TestClient(TestServer(make_app(v, None, ACCESS))) as client:
            return await scenario(client)
    assert asyncio.run(main()) == (2, 1)


# A child that renders frames of the viewer's box-linear renderer (two isos in turn, each
# checked against bcl.render's) while the background build warms box-linear in iso, its
# warm-up repeated: the two threads launch one program's kernel at once, a few hundred times.
RACE = SUITE_BUILD + """
import json, sys
from dataclasses import replace
import numpy as np
import bcl
from bcl.viewer import builds
from bcl.viewer.core import Viewer
sys.setswitchinterval(1e-6)   # switch threads as often as Python can: a race shows sooner
v = Viewer(bcl.datasets.marschner_lobb(8), label="ML 8")
states = [replace(v.default_state(), filter="box-linear", size=(16, 16), iso=iso)
          for iso in (0.4, 0.5)]
wants = [bcl.render(v.volume, "box-linear", s.iso, s.orbit.camera(), s.size) for s in states]
warm, repeats = builds.warm, int(sys.argv[1])
builds.warm = lambda *args: [warm(*args) for _ in range(repeats)]
v.builds.waiting = [("box-linear", "iso")]
v.builds.start()
frames = differ = 0
while v.builds.waiting:
    s = states[frames % 2]
    with v.lock:
        got = v.renderer("box-linear", "iso").frame(s.orbit.camera(), s.size, iso=s.iso)
    differ += not np.array_equal(got, wants[frames % 2])
    frames += 1
v.builds.join(60)
print(json.dumps({"frames": frames, "differ": differ, "failed": v.builds.to_json()["failed"]}))
"""


def test_a_warm_up_and_frames_of_its_filter_launch_at_once_safely():
    """A build's warm-up renders off the render lock while a frame of the same filter and
    mode may be in flight (its lock released between tiles): each renderer launches its own
    kernels of the shared program, so neither sets the other's arguments (a shared cl.Kernel
    crashed PoCL, `PTHREAD ERROR in can_run_command()`, or mixed the frames). In a child, so
    that a crash fails this test instead of ending pytest. At these sizes the race is rare
    (a shared kernel crashed or mixed 2 of 5 runs of 300 warm-ups, none of 5 of 200): the
    next test checks what prevents it, every time."""
    run = subprocess.run([sys.executable, "-c", RACE, "200"], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    result = json.loads(run.stdout.splitlines()[-1])
    assert result["failed"] == [] and result["frames"] >= 100
    assert result["differ"] == 0, result


def test_a_warm_up_renderer_has_its_own_kernels_of_the_shared_program(monkeypatch):
    """What makes that safe, seen directly: the warm-up's renderer and the viewer's of one
    filter and mode hold distinct cl.Kernel objects of one program (built once)."""
    v = Viewer(bcl.datasets.marschner_lobb(8), label="ML 8")
    warmed = []
    monkeypatch.setattr(builds_module, "warm", lambda r, camera, settings: warmed.append(r))
    v.builds = Builds(v, ["iso"])
    v.builds.waiting = [("box-linear", "iso")]
    v.builds.start()
    v.builds.join(120)
    mine = v.renderer("box-linear", "iso")
    variant = (False, False, gradient_kind(None, mine.filter))   # what a default frame uses
    theirs, ours = warmed[0]._kernel(*variant), mine._kernel(*variant)
    assert theirs is not ours and theirs.program == ours.program

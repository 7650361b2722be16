"""The viewer's background builds: every (filter, mode) program built at start, the status
the page shows, and a filter whose build fails marked unavailable while the others work."""
import json

import pyopencl as cl
import pytest

import bcl
from bcl.viewer import builds as builds_module
from bcl.viewer.builds import Builds, first_error
from bcl.viewer.core import Viewer
from bcl.viewer.messages import BadMessage, parse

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

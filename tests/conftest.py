"""Fixtures: the device under test (one run per device with BCL_TEST_DEVICES), storages, a
random volume.

BCL_TEST_DEVICES (like pyopencl's PYOPENCL_TEST) picks the devices the suite runs on:
unset: the PoCL CPU device where there is one, else the default device; "all": every
device; otherwise a comma-separated list of 'platform / device' substrings or P:D indices.
Each test that uses a device runs once per chosen device, and that device is also the
default for code that passes none.

The suite builds its render programs unoptimized (support/suite_build.py says why), in
this process and in the `bcl` children it starts.

Two tiers. The README's test command runs the first: every module but four, with each grid over
filters, modes and storages cut to the cases that stand for the others
(support/coverage.py). Tests marked `full` (the rest of those grids, and the four
modules of the optimized-build vectorizer check, Oclgrind, the real-browser and JupyterLab
tests) are deselected, and
pytest's summary says how many; `--full` runs them too, and CI (`.ci/run`) runs them after
the first tier (`--full -m full`). Most of a cold run is PoCL compiling each program once:
the full tier is most of the programs.
"""
import os
from pathlib import Path

import pytest

import bcl
from support import suite_build
from support.volumes import random_bcc

suite_build.install()


def _device_ids() -> list[str]:
    spec = os.environ.get("BCL_TEST_DEVICES", "").strip()
    devices = bcl.list_devices()
    labels = [f"{d.platform.name.strip()} / {d.name.strip()}" for d in devices]
    if spec == "all":
        return [f"{p}:{i}" for p, i in _indices(devices)]
    if spec:
        return [s.strip() for s in spec.split(",") if s.strip()]
    pocl = [lab for lab in labels if "portable computing language" in lab.lower()]
    return ["Portable Computing Language"] if pocl else [""]


def _indices(devices):
    import pyopencl as cl

    for p, platform in enumerate(cl.get_platforms()):
        for i, _ in enumerate(platform.get_devices()):
            yield p, i


@pytest.fixture(scope="session", params=_device_ids(), ids=lambda s: s or "default")
def device(request) -> bcl.Device:
    """The device under test; made the default too, so calls without device= use it."""
    return bcl.select_device(request.param) if request.param else bcl.default_device()


@pytest.fixture(autouse=True)
def _default_is_device_under_test(device):
    """Every test runs on the device under test, also those that name no device."""


@pytest.fixture(params=["image", "buffer"])
def storage(request) -> str:
    return request.param


@pytest.fixture
def volume() -> bcl.BCCVolume:
    return random_bcc()


def pytest_addoption(parser):
    parser.addoption("--full", action="store_true",
                     help="also run the tests marked full (the second tier: tests/conftest.py)")


def pytest_configure(config):
    config.addinivalue_line("markers", "full: the second tier, run with --full "
                            "(tests/conftest.py)")


def pytest_collection_modifyitems(config, items):
    """Without --full, the tests marked `full` are deselected (the first tier).

    Under pytest-xdist (the README runs `-n auto --dist loadgroup`), the tests that share a
    module or session fixture run on one worker, so that it is made once: one group per test
    file, one for tests/report/ (its files share one report run) and one for
    tests/rendering/ (its files render the same filters in the same modes: PoCL compiles a
    render program in ~10-40 s at its first launch, once per process)."""
    if not config.getoption("--full"):
        second = [item for item in items if item.get_closest_marker("full")]
        if second:
            config.hook.pytest_deselected(items=second)
            items[:] = [item for item in items if not item.get_closest_marker("full")]
    here = Path(__file__).parent
    for item in items:
        rel = Path(item.path).relative_to(here)
        shared = rel.parts[0] in ("report", "rendering")
        group = rel.parts[0] if shared else rel.as_posix()
        item.add_marker(pytest.mark.xdist_group(group))

"""The report's tests share one run of the README's main job."""
import json

import pytest

from bcl.cli import main


@pytest.fixture(scope="session")
def quick(tmp_path_factory, device):
    """`bcl report --quick`, run once on the device under test (then the default device):
    its folder and report.json."""
    out = tmp_path_factory.mktemp("report")
    assert main(["report", "--quick", "--out", str(out), "--no-progress"]) == 0
    return out, json.loads((out / "report.json").read_text())

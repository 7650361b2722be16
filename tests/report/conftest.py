"""The report's tests share one run of the README's main job, over QUICK_FILTERS."""
import json

import pytest

from bcl.cli import main
from support.report_settings import QUICK_FILTERS


@pytest.fixture(scope="session")
def quick(tmp_path_factory, device):
    """`bcl report --quick --filters QUICK_FILTERS`, run once on the device under test (then
    the default device): its folder and report.json."""
    out = tmp_path_factory.mktemp("report")
    assert main(["report", "--quick", "--filters", ",".join(QUICK_FILTERS), "--out", str(out),
                 "--no-progress"]) == 0
    return out, json.loads((out / "report.json").read_text())

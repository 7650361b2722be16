"""Every kernel variant under the Oclgrind simulator: no invalid read or write, no data race
(issue 13, item 15). Oclgrind is registered through a private OCL_ICD_VENDORS folder (a global
.icd would make it every process's default GPU); only its memory and race checkers are used
(its uninitialised-value checker is unreliable on images in Debian's 21.10, BCC-NOTES).
tools/bootstrap.sh installs Debian's `oclgrind`; without it the test skips, saying why."""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import bcl
from support.coverage import FULL

pytestmark = FULL   # the second tier (tests/conftest.py)

ICD = Path("/usr/lib/oclgrind/liboclgrind-rt-icd.so")
RUN = Path(__file__).with_name("oclgrind_run.py")


@pytest.mark.oclgrind
def test_every_kernel_variant_is_clean_under_oclgrind(tmp_path):
    if not ICD.is_file():
        pytest.skip(f"Oclgrind is not installed ({ICD} missing): tools/bootstrap.sh installs "
                    f"Debian's oclgrind where apt is available")
    vendors = tmp_path / "vendors"
    vendors.mkdir()
    (vendors / "oclgrind.icd").write_text(f"{ICD}\n")
    env = {k: v for k, v in os.environ.items() if k not in ("BCL_DEVICE", "PYOPENCL_CTX")}
    env.update(OCL_ICD_VENDORS=str(vendors), OCLGRIND_DATA_RACES="1",
               OCLGRIND_UNINITIALIZED="0")
    run = subprocess.run([sys.executable, str(RUN)], env=env, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    want = 4 * len(bcl.FILTERS)   # (sample, render) x (image, buffer) per filter
    assert f"variants {want}" in run.stdout, run.stdout
    errors = re.findall(r"^(Invalid (?:read|write).*|.*data race.*)$", run.stderr,
                        re.MULTILINE | re.IGNORECASE)
    # the control: exactly one invalid write, from the deliberate out-of-bounds kernel
    assert len(errors) == 1 and "Invalid write" in errors[0] and "oob" in run.stderr, (
        "\n".join(errors[:20]) or run.stderr[-3000:])

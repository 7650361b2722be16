"""The `bcl` console script."""
import subprocess
import sys
from pathlib import Path

import bcl.cli


def test_info_lists_devices_and_limits(capsys):
    assert bcl.cli.main(["info"]) == 0
    out = capsys.readouterr().out
    assert "image3d max" in out and "max alloc" in out


def test_demo_prints_every_filter_with_finite_errors(capsys):
    assert bcl.cli.main(["demo", "--n", "12", "--points", "2000"]) == 0
    out = capsys.readouterr().out
    lines = {ln.split()[0]: ln.split() for ln in out.splitlines() if ln and ln.split()[0] in bcl.FILTERS}
    assert set(lines) == set(bcl.FILTERS)
    for cols in lines.values():
        rmse, max_err = float(cols[2]), float(cols[3])
        assert 0 < rmse <= max_err < 1


def test_demo_bad_argument_is_one_line_error(capsys):
    assert bcl.cli.main(["demo", "--n", "1"]) == 2
    assert "error" in capsys.readouterr().err


def test_console_script_installed():
    script = Path(sys.executable).parent / "bcl"   # installed beside the venv's python
    out = subprocess.run([str(script), "--help"], capture_output=True, text=True, check=True).stdout
    assert "demo" in out and "info" in out

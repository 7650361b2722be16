#!/usr/bin/env bash
# Set up bcl on a fresh Debian/Ubuntu machine: an OpenCL CPU driver, a virtual environment in
# .venv, bcl with its test and viewer extras, and Debian's chromium for the viewer's browser
# test (where apt works). Safe to run again: it only adds what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}

if [ ! -x .venv/bin/python ]; then
    "$PY" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q ".[test,bench,viewer]"

# apt-get install, as root or with passwordless sudo; false where apt cannot be used
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo -n"
APT_UPDATED=""
apt_install() {
    command -v apt-get >/dev/null && $SUDO true 2>/dev/null || return 1
    if [ -z "$APT_UPDATED" ]; then
        $SUDO apt-get update -qq || return 1
        APT_UPDATED=1
    fi
    $SUDO apt-get install -y -qq "$@" >/dev/null
}

has_device() {
    .venv/bin/python - <<'PY' 2>/dev/null
import pyopencl as cl
raise SystemExit(0 if any(p.get_devices() for p in cl.get_platforms()) else 1)
PY
}

if ! has_device; then
    # Debian's PoCL where apt works (about 2x faster than the PyPI build, BCC-NOTES),
    # else PyPI's pocl-binary-distribution inside the venv.
    if apt_install pocl-opencl-icd; then
        echo "bootstrap: installed Debian's pocl-opencl-icd"
    else
        echo "bootstrap: apt unavailable, installing PyPI's pocl-binary-distribution"
        .venv/bin/python -m pip install -q pocl-binary-distribution
    fi
fi
has_device || { echo "bootstrap: still no OpenCL device; see README 'Devices'" >&2; exit 1; }

# The viewer's real-browser test drives Debian's chromium (Playwright's own browser download
# is not used); without it that one test is skipped, with the reason.
if ! command -v chromium >/dev/null; then
    if apt_install chromium; then
        echo "bootstrap: installed Debian's chromium (for the viewer's browser test)"
    else
        echo "bootstrap: apt unavailable, no chromium: the viewer's browser test will be skipped"
    fi
fi

# Oclgrind for tests/kernels/test_oclgrind.py (the test skips, saying why, without it). Its
# package installs no global .icd; the test registers it in a private OCL_ICD_VENDORS folder.
if [ ! -f /usr/lib/oclgrind/liboclgrind-rt-icd.so ]; then
    if apt_install oclgrind; then
        echo "bootstrap: installed Debian's oclgrind"
    else
        echo "bootstrap: apt unavailable, no oclgrind (tests/kernels/test_oclgrind.py will skip)"
    fi
fi

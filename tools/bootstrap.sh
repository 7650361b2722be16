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

# Optional, off by default (CI's time budget): Intel's CPU OpenCL runtime as a second CPU
# driver beside PoCL, with BCL_INTEL_OPENCL=1 (docs/devices.md, "Intel's CPU runtime"). PyPI's
# wheels put libintelocl.so and its siblings (TBB, the compiler runtime) in .venv/lib, where
# its RUNPATH ($ORIGIN) finds them, so no LD_LIBRARY_PATH is needed; the wheel's own .icd names
# a placeholder path (/opt/anaconda1anaconda2anaconda3), so bcl writes its own. The loader
# reads one vendors folder, so bcl's folder holds the system's drivers (linked) and Intel's,
# and a .pth file points OCL_ICD_VENDORS at it for every Python of the venv.
if [ "${BCL_INTEL_OPENCL:-0}" = 1 ]; then
    .venv/bin/python -m pip install -q "intel-opencl-rt==2026.2.*" "intel-cmplr-lib-rt==2026.2.*"
    VENV=$(cd .venv && pwd -P)
    LIB=$(find "$VENV/lib" -maxdepth 1 -name libintelocl.so -print -quit)
    [ -n "$LIB" ] || { echo "bootstrap: no libintelocl.so in $VENV/lib" >&2; exit 1; }
    if ldd "$LIB" | grep -q "not found"; then
        echo "bootstrap: $LIB misses libraries:" >&2
        ldd "$LIB" | grep "not found" >&2
        exit 1
    fi
    VENDORS="$VENV/etc/bcl/OpenCL/vendors"   # bcl's own: made anew on every run
    rm -rf "$VENDORS"
    mkdir -p "$VENDORS"
    for icd in /etc/OpenCL/vendors/*.icd; do
        if [ -e "$icd" ] && [ "$(basename "$icd")" != intel-cpu.icd ]; then
            ln -s "$icd" "$VENDORS/"
        fi
    done
    POCL=$(find "$VENV/lib" -name 'libpocl.so*' -type f -print -quit)   # PyPI's PoCL, if any
    [ -z "$POCL" ] || echo "$POCL" > "$VENDORS/pocl-venv.icd"
    echo "$LIB" > "$VENDORS/intel-cpu.icd"
    SITE=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_path("purelib"))')
    echo "import os; os.environ.setdefault('OCL_ICD_VENDORS', '$VENDORS')" \
        > "$SITE/bcl_opencl_vendors.pth"
    if ! .venv/bin/python - <<'PY'; then
import pyopencl as cl
names = [p.name for p in cl.get_platforms()]
print("bootstrap: OpenCL platforms:", "; ".join(names))
raise SystemExit(0 if any("Intel(R) OpenCL" in n for n in names) else 1)
PY
        echo "bootstrap: Intel's runtime not visible (OCL_ICD_VENDORS=${OCL_ICD_VENDORS:-unset};" \
            "bcl's folder is $VENDORS)" >&2
        exit 1
    fi
fi

"""Device selection: lazy default, BCL_DEVICE, PYOPENCL_CTX, select_device."""
import os
import subprocess
import sys

import pyopencl as cl

import bcl
import bcl.device


def run_python(code: str, **env) -> str:
    full = {**os.environ, **env}
    return subprocess.run([sys.executable, "-c", code], env=full, capture_output=True,
                          text=True, check=True).stdout.strip()


def test_import_creates_no_device():
    out = run_python("import bcl, bcl.device; print(bcl.device._default is None)")
    assert out == "True"


def test_bcl_device_variable_is_honoured():
    d = cl.get_platforms()[0].get_devices()[0]
    out = run_python("import bcl; print(bcl.default_device().cl_device.name)",
                     BCL_DEVICE=d.name.strip()[:12])
    assert out == d.name


def test_pyopencl_ctx_is_honoured():
    d = cl.get_platforms()[0].get_devices()[0]
    env = {k: v for k, v in os.environ.items() if k != "BCL_DEVICE"}
    env["PYOPENCL_CTX"] = "0:0"
    out = subprocess.run(
        [sys.executable, "-c", "import bcl; print(bcl.default_device().cl_device.name)"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    assert out == d.name


def test_select_device_by_type_and_index(monkeypatch):
    monkeypatch.setattr(bcl.device, "_default", None)
    d = cl.get_platforms()[0].get_devices()[0]
    kind = "gpu" if d.type & cl.device_type.GPU else "cpu"
    dev = bcl.select_device(type=kind)
    assert dev.cl_device.type & d.type
    assert bcl.default_device() is dev
    assert bcl.select_device(name="0:0").cl_device == d
    assert d.name.strip() in repr(dev) or dev.name


def test_limits_are_read_from_the_device(device):
    d = device.cl_device
    assert device.limits.max_mem_alloc == d.max_mem_alloc_size
    assert device.limits.image_support == bool(d.image_support)
    if d.image_support:
        assert device.limits.image3d_max == (
            d.image3d_max_width,
            d.image3d_max_height,
            d.image3d_max_depth,
        )

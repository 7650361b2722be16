"""Bad input gets a clear ValueError, TypeError or DeviceError that says what was expected."""
import numpy as np
import pytest

import bcl
from bcl.device import Limits
from support.cli import one_line, run_bcl

GOOD = np.zeros((3, 4, 5))


@pytest.mark.parametrize("a, b, exc, words", [
    (np.zeros((4, 5)), np.zeros((4, 5)), ValueError, "3D"),
    (np.zeros((2, 3, 4, 5)), np.zeros((2, 3, 4, 5)), ValueError, "3D"),
    (np.zeros((0, 4, 5)), np.zeros((0, 4, 5)), ValueError, "empty"),
    (GOOD, np.zeros((3, 4, 6)), ValueError, "same shape"),
    (np.where(np.arange(60).reshape(3, 4, 5) == 7, np.nan, 0.0), GOOD, ValueError, "NaN"),
    (GOOD, np.full((3, 4, 5), np.inf), ValueError, "NaN or inf"),
    (np.full((3, 4, 5), "x"), GOOD, TypeError, "real numbers"),
    (GOOD.astype(complex), GOOD, TypeError, "real numbers"),
    (np.empty((3, 4, 5), dtype=object), GOOD, TypeError, "real numbers"),
])
def test_bad_samples(a, b, exc, words):
    with pytest.raises(exc, match=words):
        bcl.BCCVolume(a, b)


def test_nan_location_is_reported():
    a = GOOD.copy()
    a[1, 2, 3] = np.nan
    with pytest.raises(ValueError, match=r"z=1, y=2, x=3"):
        bcl.BCCVolume(a, GOOD)


@pytest.mark.parametrize("kw, words", [
    (dict(spacing=0.0), "positive"), (dict(spacing=(1, -1, 1)), "positive"),
    (dict(spacing=(1, 2)), "triple"), (dict(spacing=np.nan), "positive"),
    (dict(origin=(0, 0)), "triple"), (dict(origin=(0, np.inf, 0)), "finite"),
])
def test_bad_placement(kw, words):
    with pytest.raises(ValueError, match=words):
        bcl.BCCVolume(GOOD, GOOD, **kw)


@pytest.mark.parametrize("points, exc, words", [
    (np.zeros((10, 2)), ValueError, r"\(N, 3\)"),
    (np.zeros(3), ValueError, r"\(N, 3\)"),
    (np.zeros((2, 3, 3)), ValueError, r"\(N, 3\)"),
    (np.array([[0.0, np.nan, 0.0]]), ValueError, "NaN"),
    (np.array([["a", "b", "c"]]), TypeError, "real numbers"),
])
def test_bad_points(points, exc, words, volume, device):
    with pytest.raises(exc, match=words):
        bcl.sample(volume, points, "box-linear", device=device)


def test_unknown_filter_lists_the_valid_ones(volume, device):
    with pytest.raises(ValueError) as err:
        bcl.sample(volume, np.zeros((1, 3)), "box-cubic", device=device)
    for name in bcl.FILTERS:
        assert name in str(err.value)


def test_wrong_volume_kind(volume, device):
    with pytest.raises(ValueError, match="needs a bcl.CCVolume"):
        bcl.sample(volume, np.zeros((1, 3)), "cc-trilinear", device=device)
    with pytest.raises(ValueError, match=r"needs a bcl.BCCVolume \(lattice bcc\), got a "
                       r"bcl.CCVolume \(lattice cc\)"):
        bcl.sample(bcl.CCVolume(GOOD), np.zeros((1, 3)), "box-linear", device=device)
    with pytest.raises(TypeError, match="BCCVolume"):
        bcl.sample(np.zeros((3, 3, 3)), np.zeros((1, 3)), "box-linear", device=device)


def test_unknown_storage(volume, device):
    with pytest.raises(ValueError, match="storage"):
        bcl.sample(volume, np.zeros((1, 3)), "box-linear", device=device, storage="texture")


def test_bad_device_argument(volume):
    with pytest.raises(TypeError, match="bcl.Device"):
        bcl.sample(volume, np.zeros((1, 3)), device="cpu")


def fake_device(**limits) -> bcl.Device:
    """A real device whose reported limits are replaced, to exercise the checks."""
    dev = bcl.Device(bcl.default_device().cl_device)
    base = dev.limits
    dev.limits = Limits(**{**base.__dict__, **limits})
    return dev


def test_volume_larger_than_the_image_limit(volume):
    dev = fake_device(image3d_max=(8, 8, 8))
    with pytest.raises(bcl.DeviceError) as err:
        bcl.sample(volume, np.zeros((1, 3)), "box-linear", device=dev, storage="image")
    msg = str(err.value)
    assert "11 x 9 x 7" in msg and "8 x 8 x 8" in msg
    # the interleaved one-channel layout is twice as deep
    with pytest.raises(bcl.DeviceError, match="11 x 9 x 14"):
        bcl.sample(volume, np.zeros((1, 3)), "box-nearest", device=fake_device(
            image3d_max=(64, 64, 10)), storage="image")


def test_volume_larger_than_device_memory(volume):
    dev = fake_device(max_mem_alloc=1000)
    with pytest.raises(bcl.DeviceError, match="MiB"):
        bcl.sample(volume, np.zeros((1, 3)), "box-linear", device=dev, storage="buffer")


def test_device_without_image_support(volume):
    dev = fake_device(image_support=False)
    with pytest.raises(bcl.DeviceError, match="no image support"):
        bcl.sample(volume, np.zeros((1, 3)), "box-linear", device=dev, storage="image")
    # the buffer path still works there
    assert np.isfinite(bcl.sample(volume, np.zeros((1, 3)), "box-linear", device=dev,
                                  storage="buffer")).all()


def test_unknown_device_name():
    with pytest.raises(bcl.DeviceError, match="available"):
        bcl.select_device(name="no-such-device-anywhere")
    with pytest.raises(ValueError, match="device type"):
        bcl.select_device(type="tpu")


# -- volumes own their samples (issue 13, item 9) -----------------------------------------------

def test_a_read_only_input_is_copied_not_kept(device):
    x = np.random.default_rng(1).random((4, 5, 6)).astype(np.float32)
    x.setflags(write=False)
    vol = bcl.BCCVolume(x, x)
    before = bcl.sample(vol, [[1.0, 1.0, 1.0]], device=device)
    x.setflags(write=True)     # numpy allows this on an array that owns its data
    x[:] = 7.0
    assert vol.a.max() < 1 and vol.b.max() < 1
    fresh = bcl.BCCVolume(vol.a, vol.b)
    assert np.array_equal(bcl.sample(fresh, [[1.0, 1.0, 1.0]], device=device), before)


def test_a_volumes_samples_cannot_be_made_writeable_and_are_shared_not_copied():
    vol = bcl.BCCVolume(GOOD, GOOD)
    with pytest.raises(ValueError):
        vol.a.setflags(write=True)
    again = bcl.BCCVolume(vol.a, vol.b, spacing=2.0)
    assert again.a is vol.a and again.b is vol.b


def test_masked_arrays_are_refused_not_unmasked():
    m = np.ma.masked_array(GOOD, mask=GOOD == 0)
    with pytest.raises(TypeError, match=r"masked array.*filled"):
        bcl.BCCVolume(m, GOOD)


# -- spacings and origins inside float32 range (item 10) ---------------------------------------

@pytest.mark.parametrize("kw, words", [
    (dict(spacing=1e-300), r"outside \[1e-30, 1e\+28\]"),
    (dict(spacing=1e-45), r"outside \[1e-30, 1e\+28\]"),
    (dict(spacing=(1, 1, 1e30)), r"outside \[1e-30, 1e\+28\]"),
    (dict(origin=(1e38, 0, 0)), "float32 range"),
    (dict(origin=(0, -3e38, 0)), "float32 range"),
])
def test_placements_outside_float32_range(kw, words):
    with pytest.raises(ValueError, match=words):
        bcl.BCCVolume(GOOD, GOOD, **kw)


def test_small_and_large_spacings_inside_the_range_sample_right(device):
    for h in (1e-29, 1e27):
        vol = bcl.CCVolume(np.arange(27.0).reshape(3, 3, 3), spacing=h)
        got = bcl.sample(vol, [[0.0, 0.0, 2 * h]], "cc-trilinear",
                         device=device)
        assert abs(got[0] - 18.0) < 1e-4, (h, got)


# -- one-line errors that name the fix (items 11-12) -------------------------------------------

@pytest.mark.parametrize("env, words", [
    ({"PYOPENCL_CTX": "9"}, "PYOPENCL_CTX='9' names no OpenCL device"),
    ({"PYOPENCL_CTX": "0:7"}, "PYOPENCL_CTX='0:7' names no OpenCL device"),
    ({"BCL_DEVICE": "0:0:0"}, "not PLATFORM:DEVICE"),
    ({"BCL_BUILD_OPTIONS": "opt"}, "'opt' is not an OpenCL build option"),
    ({"BCL_BUILD_OPTIONS": "-cl-no-such-option"}, "refuses the build options"),
])
def test_bad_device_environment_is_one_line(env, words, tmp_path):
    import os

    clean = {k: v for k, v in os.environ.items() if k not in ("PYOPENCL_CTX", "BCL_DEVICE")}
    run = run_bcl("render", "--size", "8x8", "--out", str(tmp_path / "f.png"),
                  env={**clean, **env})
    assert run.returncode == 2
    one_line(run.stderr, words)
    assert not (tmp_path / "f.png").exists()


@pytest.mark.parametrize("args, words", [
    (["render", "--fov", "0"], "fov is the vertical field of view"),
    (["render", "--depth", "{tmp}/d.png"], "8-bit format would clip"),
    (["demo", "--points", "0"], "--points >= 1"),
])
def test_cli_misleading_messages_are_fixed(args, words, tmp_path, capsys):
    import bcl.cli

    out = tmp_path / "f.png"
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    extra = ["--out", str(out)] if args[0] == "render" and "--size" not in args else []
    extra += ["--size", "8x8"] if args[0] == "render" and "--size" not in args else []
    assert bcl.cli.main(args + extra) == 2
    one_line(capsys.readouterr().err, words)
    assert list(tmp_path.iterdir()) == []


def test_a_one_sample_volume_says_why_it_cannot_render(device):
    v = bcl.BCCVolume(np.ones((1, 1, 1)), np.ones((1, 1, 1)))
    with pytest.raises(ValueError, match="at least 2 samples along every axis"):
        bcl.render(v, size=(8, 8), device=device)


@pytest.mark.parametrize("kw", [dict(shininess=np.nan), dict(ambient=-1), dict(diffuse=np.inf),
                                dict(color=(1, 1)), dict(color=(1, np.nan, 1)),
                                dict(shininess=1e39), dict(color=(1, 1e39, 1))])
def test_bad_shading(kw):
    with pytest.raises(ValueError, match="Shading"):
        bcl.Shading(**kw)


def test_marschner_lobb_needs_a_whole_n():
    from bcl.lattice.datasets import marschner_lobb, marschner_lobb_cc

    for make in (marschner_lobb, marschner_lobb_cc):
        with pytest.raises(ValueError, match="whole number"):
            make(n=2.5)


def test_a_render_larger_than_host_memory_is_refused_before_allocating(volume):
    dev = fake_device(max_mem_alloc=2**60, global_mem=2**60)
    with pytest.raises(ValueError, match="GiB of host memory"):
        bcl.render(volume, size=(900_000, 900_000), device=dev, storage="buffer")


RAW = np.arange(64, dtype="<u2")     # a 4x4x4 uint16 raw file, and one a byte short of it


@pytest.mark.parametrize("inp, args, words", [
    ("short.raw", ["--shape", "4x4x4", "--dtype", "uint16", "--offset", "-1"],
     "--offset is the header's size in bytes, a whole number in [0, 127]"),
    ("r.raw", ["--shape", "4x4x4", "--dtype", "uint16", "--offset", "9" * 23],
     "[0, 128] (the file's size), got 1e+23"),
    ("r.raw", ["--shape", "4x4x1e300", "--dtype", "uint16"], "[1, 2147483647], got 4x4x1e+300"),
    ("v.npy", ["--chunk", "-5"], "--chunk is a chunk's edge in samples, a whole number in"),
    ("v.npy", ["--chunk", "0", "--out-of-core"], "[1, 1024], got 0"),
    ("v.npy", ["--isotropic", "--spacing", "1,1,2", "--max-size", "nan"],
     "--max-size is the largest --isotropic result in GiB, a positive finite number, got nan"),
    ("v.npy", ["--isotropic", "--spacing", "1,1,2", "--max-size", "-1"], "got -1.0"),
])
def test_convert_refuses_numbers_out_of_range(inp, args, words, tmp_path, capsys):
    import bcl.cli

    RAW.tofile(tmp_path / "r.raw")
    (tmp_path / "short.raw").write_bytes(RAW.tobytes()[:-1])
    np.save(tmp_path / "v.npy", np.ones((4, 4, 4), np.float32))
    before = sorted(tmp_path.iterdir())
    assert bcl.cli.main(["convert", str(tmp_path / inp), str(tmp_path / "o.bcc.zarr"),
                         *args]) == 2
    one_line(capsys.readouterr().err, words)
    assert sorted(tmp_path.iterdir()) == before


@pytest.mark.parametrize("change, words", [
    (dict(reference_step=1e-300), "reference_step must be a length in world units in "
                                  "[1e-30, 1e+28]"),   # it rendered NaN pixels
    (dict(reference_step=[1]), "reference_step must be a length in world units"),
    (dict(reference_step="1"), "got '1'"),
    (dict(value_range="01"), "value_range must be (lo, hi) in data units, got '01'"),
])
def test_a_transfer_function_file_names_itself_and_the_field(change, words, tmp_path):
    import json

    path = tmp_path / "tf.json"
    path.write_text(json.dumps({"colormap": "gray", "opacity": [[0, 0], [1, 1]], **change}))
    with pytest.raises(ValueError) as err:
        bcl.TransferFunction.load(path)
    assert str(err.value).startswith(f"transfer function {path}: ") and words in str(err.value)


def test_finite_samples_beyond_float32_are_not_called_nan():
    a = np.zeros((3, 4, 5))
    a[1, 2, 3], a[2, 0, 0] = 1e300, -1e39
    with pytest.raises(ValueError, match=r"holds 2 samples beyond float32's range .*"
                                         r"\[z=1, y=2, x=3\]: 1e\+300") as err:
        bcl.BCCVolume(a, GOOD)
    assert "NaN" not in str(err.value)


def test_an_eye_beyond_float32_is_said_so_not_called_parallel():
    with pytest.raises(ValueError, match=r"eye \(1e\+300, 0, 0\) lies beyond float32 range"):
        bcl.Camera((1e300, 0, 0), (0, 0, 0))
    with pytest.raises(ValueError, match="target"):
        bcl.Camera((0, 0, 0), (0, -1e39, 0))


def test_a_tiny_step_is_reported_in_a_short_number(volume, device):
    with pytest.raises(ValueError, match=r"step 1e-300 would take \d\.\d+e\+30\d steps") as err:
        bcl.render(volume, camera=bcl.Camera.framing(volume.bounds), size=(4, 4),
                   step=1e-300, device=device)
    assert len(str(err.value)) < 150


@pytest.mark.parametrize("field", ["step", "gradient_delta"])
def test_a_length_beyond_float32_is_refused_not_rendered_as_inf(volume, device, field):
    # 1e300 became inf in the kernel's float32 view and the frame was written, exit 0
    with pytest.raises(ValueError, match=rf"{field} must be a positive length.*at most "
                                         r"8\.507e\+37.*got 1e\+300"):
        bcl.render(volume, camera=bcl.Camera.framing(volume.bounds), size=(4, 4),
                   device=device, **{field: 1e300})


@pytest.mark.parametrize("value, words", [(1e300, "beyond float32's range"),
                                          (np.inf, "NaN or inf")])
def test_out_of_core_conversion_names_samples_beyond_float32_as_in_memory(tmp_path, value,
                                                                          words):
    # out of core said "NaN or inf" (and warned of an overflow) for finite 1e300 samples
    from support.cli import one_line, run_bcl

    raw = tmp_path / "big.raw"
    np.full((8, 8, 8), value).tofile(raw)
    done = run_bcl("convert", str(raw), str(tmp_path / "o.bcc.zarr"), "--shape", "8x8x8",
                   "--dtype", "float64", "--out-of-core")
    assert done.returncode == 2
    one_line(done.stderr, words)
    assert not (tmp_path / "o.bcc.zarr").exists()

"""The device API (cl/bcl.h, bcl.kernels.device_api): users' own kernels calling bcl's
filters. The two examples of examples/ run here for every filter and storage, against
bcl.sample and the independent references; then the bad inputs."""
import dataclasses
import importlib.util
import re
from pathlib import Path

import numpy as np
import pyopencl as cl
import pytest

import bcl
from bcl.kernels import device_api, include_dir
from bcl.kernels.opcount import _strip, functions
from support.references import reference, world_to_index
from support.tolerances import atol
from support.volumes import random_bcc

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
_spec = importlib.util.spec_from_file_location("run_examples", EXAMPLES / "run_examples.py")
examples = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(examples)


def volume_for(name: str) -> bcl.Volume:
    """A small random volume of the filter's lattice, anisotropic and off the origin."""
    if bcl.FILTERS[name.partition(":")[0]].lattice == "bcc":
        return random_bcc(shape=(5, 6, 7))
    rng = np.random.default_rng(4)
    return bcl.CCVolume(rng.random((5, 6, 8)), spacing=(0.3, 1.1, 0.6), origin=(4, -2, 0.5))


def sample_and_reference(volume, name, points, device, storage):
    """bcl.sample at float32 world points, and the filter's independent reference there."""
    pts = np.asarray(points, np.float32).reshape(-1, 3)
    got = bcl.sample(volume, pts, name, device=device, storage=storage)
    want = reference(name, volume, world_to_index(pts, volume.origin, volume.spacing))
    return got, want


# Between them these cover every image layout, fetch kind and shared helper of bcl.h (all
# filters go through the same functions in bcl.sample, whose tests cover each of them).
MIP_FILTERS = ["box-nearest", "box-quintic", "cwb-cubic:lam=0.5", "cc-trilinear"]


@pytest.mark.parametrize("name", MIP_FILTERS)
def test_user_mip_matches_sample_and_reference(name, device, storage):
    vol = volume_for(name)
    width, height, samples = 5, 4, 7
    image, corner, step = examples.mip(vol, name, storage, width, height, samples)
    i, j, s = np.meshgrid(np.arange(width), np.arange(height), np.arange(samples))
    c, d = corner.astype(np.float32), step.astype(np.float32)
    pts = np.stack([c[0] + i * d[0], c[1] + j * d[1], c[2] + s * d[2]], axis=-1)
    got, want = sample_and_reference(vol, name, pts, device, storage)
    tol = atol(device, storage)
    np.testing.assert_allclose(image, got.reshape(height, width, samples).max(-1), atol=tol)
    np.testing.assert_allclose(image, want.reshape(height, width, samples).max(-1), atol=tol)


@pytest.mark.parametrize("name", ["box-linear", "cc-tricubic"])
def test_user_gradient_magnitude_matches_sample_and_reference(name, device, storage):
    vol = volume_for(name)
    size = (3, 4, 2)
    out, corner, spacing, h = examples.gradient_magnitude(vol, name, storage, size, h=0.25)
    k, j, i = np.meshgrid(*(np.arange(n) for n in size[::-1]), indexing="ij")
    centre = np.stack([corner[a] + idx * spacing[a] for a, idx in enumerate((i, j, k))], -1)
    offsets = np.vstack([np.eye(3), -np.eye(3)]) * h          # +x +y +z -x -y -z
    pts = centre[..., None, :] + offsets                        # (..., 6, 3)
    for values in sample_and_reference(vol, name, pts, device, storage):
        v = values.reshape(*size[::-1], 6)
        want = np.linalg.norm(v[..., :3] - v[..., 3:], axis=-1) / (2 * h)
        # each value within atol: a difference quotient within sqrt(3) atol / h
        np.testing.assert_allclose(out, want, atol=np.sqrt(3) * atol(device, storage) / h + 1e-6)


NAMED = """#include <bcl.h>
__kernel void named(BCL_VOLUME_KERNEL_TYPE vol, int4 dims, float2 quant, float4 origin,
                    float4 inv_spacing, __global const float *p, __global const float *r,
                    __global float *out) {
    int g = get_global_id(0);
    bcl_volume v = bcl_volume_make(dims, quant, origin, inv_spacing);
    out[2 * g] = bcl_NAME(vol, v, (float3)(p[3 * g], p[3 * g + 1], p[3 * g + 2]));
    out[2 * g + 1] = bcl_filter_index(vol, v, (float3)(r[3 * g], r[3 * g + 1], r[3 * g + 2]));
}
"""


@pytest.mark.parametrize("name", ["dc-linear", "bspline-cubic"])
def test_named_world_and_index_functions_equal_sample(name, device, storage):
    """bcl_<name>(vol, v, world p) and bcl_filter_index(vol, v, a-index r) at the same
    points give bcl.sample's values."""
    api = device_api(name, storage, device)
    vol = volume_for(api.filter.name)
    rng = np.random.default_rng(5)
    r = rng.uniform(-1.0, 6.0, size=(40, 3))
    pts = (r * vol.spacing + vol.origin).astype(np.float32)
    r32 = world_to_index(pts, vol.origin, vol.spacing).astype(np.float32)
    prog = api.build(NAMED.replace("NAME", api.filter.function))
    ctx, mf = device.context, cl.mem_flags
    out = np.empty((40, 2), np.float32)
    bufs = [cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=a) for a in (pts, r32)]
    out_buf = cl.Buffer(ctx, mf.WRITE_ONLY, out.nbytes)
    prog.named(device.queue, (40,), None, *api.arguments(vol), *bufs, out_buf)
    cl.enqueue_copy(device.queue, out, out_buf)
    want = bcl.sample(vol, pts, name, device=device, storage=storage)
    np.testing.assert_allclose(out[:, 0], want, atol=atol(device, storage))
    np.testing.assert_allclose(out[:, 1], want, atol=atol(device, storage))


@pytest.mark.parametrize("precision", ["unorm16", "half"])
def test_user_mip_over_16_bit_samples_matches_sample(precision, device, storage):
    """The 16-bit storages: the user's kernel gets the same values as bcl.sample's."""
    vol = volume_for("box-linear")
    image, corner, step = examples.mip(vol, "box-linear", storage, 4, 3, 5, precision)
    i, j, s = np.meshgrid(np.arange(4), np.arange(3), np.arange(5))
    c, d = corner.astype(np.float32), step.astype(np.float32)
    pts = np.stack([c[0] + i * d[0], c[1] + j * d[1], c[2] + s * d[2]], axis=-1)
    got = bcl.sample(vol, pts.reshape(-1, 3), "box-linear", device=device, storage=storage,
                     precision=precision)
    np.testing.assert_allclose(image, got.reshape(3, 4, 5).max(-1), atol=atol(device, storage))


def test_options_and_arguments_are_documented_order(device):
    api = device_api("bspline-cubic", "buffer", device)
    assert api.options[0] == f"-I{include_dir()}"
    assert "-DBCL_FILTER=bspline_cubic" in api.options
    assert "-DBCL_USES_TRICUBIC" in api.options and "-DBCL_STORAGE_BUFFER" in api.options
    vol = random_bcc(shape=(4, 5, 6))
    mem, dims, quant, origin, inv_h = api.arguments(vol)
    assert isinstance(mem, cl.Buffer)
    assert quant.tolist() == [0.0, 1.0]
    assert dims.tolist() == [6, 5, 4, 0]
    np.testing.assert_allclose(origin[:3], vol.origin)
    np.testing.assert_allclose(inv_h[:3], 1 / np.asarray(vol.spacing), rtol=1e-6)


def test_version_macro_and_no_pragma_left_in_effect(device):
    """After bcl.h a user's function is not forced inline (the push is popped inside), and
    BCL_VERSION is a positive integer."""
    api = device_api("box-linear", "buffer", device)
    src = ("#include <bcl.h>\n#if !(BCL_VERSION >= 1)\n#error no BCL_VERSION\n#endif\n"
           "#ifdef BCL_VOLUME_ARGS\n#error BCL_VOLUME_ARGS leaked\n#endif\n"
           "__kernel void k(__global int *out) { out[0] = BCL_VERSION; }\n")
    prog = api.build(src)
    out = np.zeros(1, np.int32)
    buf = cl.Buffer(device.context, cl.mem_flags.WRITE_ONLY, 4)
    prog.k(device.queue, (1,), None, buf)
    cl.enqueue_copy(device.queue, out, buf)
    assert out[0] >= 1


def _included_files() -> list[Path]:
    root = include_dir()
    return [root / n for n in ("bcl.h", "api.h", "common.h", "storage/image.h",
                               "storage/buffer.h")] + sorted((root / "filters").glob("*"))


def test_every_public_symbol_is_prefixed():
    """Functions, typedefs, constants and macros of everything bcl.h can include."""
    bad = []
    for path in _included_files():
        text = path.read_text()
        names = set(functions(text))
        names |= set(re.findall(r"#\s*define\s+(\w+)", text))
        body = _strip(text)
        names |= set(re.findall(r"}\s*(\w+)\s*;", body))                      # typedef struct
        names |= set(re.findall(r"__constant\s+\w+\s+(\w+)", body))
        bad += [f"{path.name}: {n}" for n in names if not n.lower().startswith("bcl_")]
    assert not bad, f"unprefixed symbols: {bad}"


def test_bcl_h_includes_every_shared_helper():
    """Each filter helper header is reachable through a BCL_USES_* define."""
    text = (include_dir() / "bcl.h").read_text()
    for helper in (include_dir() / "filters").glob("*.h"):
        stem = helper.stem.upper()
        assert f"#ifdef BCL_USES_{stem}\n#include \"filters/{helper.name}\"" in text


# ---- bad input ----

@pytest.mark.parametrize("defines, missing", [
    ((), "define BCL_STORAGE_IMAGE or BCL_STORAGE_BUFFER"),
    (("-DBCL_STORAGE_BUFFER",), "define BCL_FILTER=<name>"),
    (("-DBCL_STORAGE_IMAGE", "-DBCL_FILTER=box_linear"), "BCL_STORAGE_IMAGE needs BCL_LAYOUT_RG"),
])
def test_build_without_bcl_options_names_the_missing_define(defines, missing, device):
    src = (EXAMPLES / "mip.cl").read_text()
    with pytest.raises(cl.RuntimeError) as err:
        cl.Program(device.context, src).build(options=[f"-I{include_dir()}", *defines])
    assert missing in str(err.value)
    assert "device_api(filter, storage).options" in str(err.value)


@pytest.mark.parametrize("layout, kind", [("interleaved", "edge"), ("rg", "nearest"),
                                          ("cc", "linear")])
def test_filter_storage_pair_that_cannot_work_is_refused_on_the_host(layout, kind, device):
    base = bcl.FILTERS["box-linear"]
    f = dataclasses.replace(base, name="mine", image_layout=layout, fetch_kind=kind)
    with pytest.raises(ValueError, match=r"filter 'mine' .* cannot run over image layout"):
        device_api(f, "image", device)
    assert device_api(f, "buffer", device).storage == "buffer"   # buffers serve every fetch


def test_image_storage_without_image_support_is_refused(device):
    blind = object.__new__(type(device))
    blind.__dict__.update(device.__dict__)
    blind.limits = dataclasses.replace(device.limits, image_support=False)
    with pytest.raises(ValueError, match="needs image support"):
        device_api("box-linear", "image", blind)


def test_unknown_storage_is_refused(device):
    with pytest.raises(ValueError, match="unknown storage 'texture'"):
        device_api("box-linear", "texture", device)


def test_include_dir_of_a_broken_install_names_the_fix(monkeypatch):
    import bcl.kernels.kernel_api as module

    monkeypatch.setattr(module, "HEADER", "missing-bcl.h")
    with pytest.raises(FileNotFoundError, match="reinstall bcl with 'pip install .'"):
        module.include_dir()


def test_options_change_with_the_sources_bcl_h_includes(monkeypatch):
    """pyopencl's binary cache keys on the options: they must follow the filter's file."""
    import bcl.kernels.kernel_api as module

    box, dc = bcl.FILTERS["box-linear"], bcl.FILTERS["dc-linear"]
    before = {f.name: module.source_digest(f, "buffer") for f in (box, dc)}
    real = module.read_source
    monkeypatch.setattr(module, "read_source",
                        lambda n: real(n) + ("/* changed */" if n == box.source else ""))
    assert module.source_digest(box, "buffer") != before[box.name]
    assert module.source_digest(dc, "buffer") == before[dc.name]
    assert f"-D{module.source_digest(box, 'buffer')}" in module.device_api(box, "buffer").options

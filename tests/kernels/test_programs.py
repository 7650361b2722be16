"""Program assembly: #line markers, build defines from the registry, the generated struct."""
import uuid
import warnings

import numpy as np
import pyopencl as cl
import pytest

import bcl
import bcl.kernels.programs
from bcl.filters.registry import FILTERS, fetch_only, get_filter
from bcl.kernels.programs import build, build_options, program_source
from bcl.kernels.structs import c_struct, pack
from bcl.rendering.view import VIEW_DTYPE, VIEW_FIELDS


def test_every_part_starts_with_a_line_marker():
    src = program_source(get_filter("dc-linear"), "buffer", "sample.cl")
    markers = [ln for ln in src.splitlines() if ln.startswith("#line")]
    assert markers == ['#line 1 "common.h"', '#line 1 "storage/buffer.h"',
                       '#line 1 "filters/dc_linear.cl"', '#line 1 "api.h"', '#line 1 "sample.cl"']


def test_a_compile_error_names_the_real_file_and_line(device):
    """A broken filter source: the build log points into that file, not into the joined text."""
    good = program_source(get_filter("box-linear"), "buffer", "sample.cl")
    broken = good.replace("float two_y = 2.0f * t.y;", "float two_y = 2.0f * t.y +;")
    assert broken != good
    with pytest.raises(cl.RuntimeError) as err:
        cl.Program(device.context, broken).build(
            options=build_options(get_filter("box-linear"), "buffer"))
    line = next(i for i, ln in enumerate(
        bcl.kernels.programs.read_source("filters/box_linear.cl").splitlines(), 1)
        if "float two_y" in ln)
    assert f"filters/box_linear.cl:{line}" in str(err.value)


@pytest.mark.parametrize("name", list(FILTERS))
def test_options_hold_the_filter_and_storage_defines(name):
    f = FILTERS[name]
    opts = build_options(f, "image")
    assert opts[0] == f"-DBCL_FILTER={f.function}"
    assert "-DBCL_STORAGE_IMAGE" in opts and f"-DBCL_LAYOUT_{f.image_layout.upper()}" in opts
    assert not any("LAYOUT" in o for o in build_options(f, "buffer"))


def test_fetch_only_defines_are_its_own():
    f = fetch_only(get_filter("box-nearest"))
    assert f.defines == ("BCL_FILTER=fetch_only", "BCL_FETCH_ONLY_N=4", "BCL_FETCH_ONLY_NEAREST")
    assert fetch_only(get_filter("cc-trilinear")).extra_defines[-1] == "BCL_FETCH_ONLY_SINGLE"
    assert fetch_only(get_filter("bspline-linear")).extra_defines == ("BCL_FETCH_ONLY_N=2",)


def test_unknown_storage_is_refused():
    with pytest.raises(ValueError, match="unknown storage"):
        program_source(get_filter("box-linear"), "texture", "sample.cl")


C_TYPES = {"float32": "float", "int32": "int"}   # and cltypes.float4: float4


def c_type(dtype):
    return C_TYPES.get(dtype.name, "float4")


def test_view_struct_is_generated_from_the_dtype(device):
    name, decl = c_struct(device, "bcl_view", VIEW_DTYPE)
    assert name == "<generated: bcl_view>"
    for field in VIEW_FIELDS:
        assert f"{c_type(field.dtype)} {field.name};" in decl
    # the modes' settings by name, not by position in a float4
    for named in ("iso", "step", "refine_steps", "termination", "window_low", "window_tf"):
        assert named in VIEW_DTYPE.names


def test_the_kernel_reads_the_struct_by_field_name(device):
    """A probe kernel copies every field of the packed struct back: the host packing and the
    generated typedef agree on every offset and type."""
    name, decl = c_struct(device, "bcl_view", VIEW_DTYPE)
    fields = VIEW_DTYPE.names
    body = "".join(f"out[{i}] = (float4)(v->{f});\n" if c_type(VIEW_DTYPE[f]) != "float4"
                   else f"out[{i}] = v->{f};\n" for i, f in enumerate(fields))
    src = decl + f"__kernel void probe(__constant bcl_view *v, __global float4 *out) {{ {body} }}"
    prog = cl.Program(device.context, src).build()
    values = {f: (i, i + 0.25, i + 0.5, i + 0.75) if c_type(VIEW_DTYPE[f]) == "float4" else
              i + (0.5 if c_type(VIEW_DTYPE[f]) == "float" else 0) for i, f in enumerate(fields)}
    view = pack(VIEW_DTYPE, **values)
    mf = cl.mem_flags
    vbuf = cl.Buffer(device.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=view)
    out = np.zeros((len(fields), 4), np.float32)
    obuf = cl.Buffer(device.context, mf.WRITE_ONLY, out.nbytes)
    prog.probe(device.queue, (1,), None, vbuf, obuf)
    cl.enqueue_copy(device.queue, out, obuf)
    np.testing.assert_array_equal(out, [np.broadcast_to(values[f], 4) for f in fields])


def test_pack_refuses_missing_and_unknown_fields():
    values = {f: (0, 0, 0, 0) for f in VIEW_DTYPE.names}
    with pytest.raises(ValueError, match="missing"):
        pack(VIEW_DTYPE, **{k: v for k, v in values.items() if k != "eye"})
    with pytest.raises(ValueError, match="unknown"):
        pack(VIEW_DTYPE, **values, extra=(1, 2, 3))


def test_a_clean_build_does_not_warn(device):
    """Not on Intel either, whose build log is never empty (Device.chatty_build_log)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", cl.CompilerWarning)
        build(device, "__kernel void k(__global float *x) { x[0] = 1.0f; }", [])


def test_a_real_compiler_warning_still_reaches_the_caller(device):
    """A unique source, so pyopencl builds it from source (its cache's reload logs none)."""
    src = f'#warning "bcl {uuid.uuid4().hex}"\n__kernel void k(__global float *x) {{ x[0] = 1; }}'
    with pytest.warns(cl.CompilerWarning):
        build(device, src, [])

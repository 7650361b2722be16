"""On PoCL's CPU devices every filter's sampling kernel (and its fetch-only bound) must come
out as SIMD code: its loop over points vectorized by LLVM (cl/common.h says what stops that:
a vector-typed value, a vector built-in, a call left in the loop); so must every phase loop
of the ray caster (cl/rendering/raycast.cl), with every BCC filter. Checked from PoCL's
vectorizer remarks, which PoCL prints (on stdout) only when POCL_VECTORIZER_REMARKS is set
before it starts: hence one child process that builds and launches every kernel and prints
a marker after each. The child builds what users run (not the suite's unoptimized render
programs: support/suite_build.py), so it also saves frames, which must equal the suite
build's."""
import os
import subprocess
import sys

import pytest

from bcl.filters.registry import FILTERS, filters_for
from bcl.kernels.programs import read_source
from support.coverage import FULL

pytestmark = FULL   # the second tier: optimized builds of every filter (tests/conftest.py)

CHILD = r"""
import sys
import numpy as np
import pyopencl as cl
import bcl
from bcl.filters.registry import FILTERS, fetch_only
from bcl.filters.sampling import launch, placement_args
from bcl.kernels import get_kernel, upload
from bcl.kernels.precision import precision_defines

dev = bcl.select_device(sys.argv[1])
frames = {}
bcc, cc = bcl.datasets.marschner_lobb(8), bcl.datasets.marschner_lobb_cc(8)
volumes = {"bcc": bcc, "cc": cc, "fcc": bcl.datasets.marschner_lobb(6, lattice="fcc")}
pts = np.zeros((4096, 3), np.float32)
mf = cl.mem_flags
pts_buf = cl.Buffer(dev.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=pts)
out_buf = cl.Buffer(dev.context, mf.WRITE_ONLY, 4 * len(pts))
for name, f in FILTERS.items():
    for label, part in ((name, f), ("fetch-only " + name, fetch_only(f))):
        vol = volumes[f.lattice]
        kernel = get_kernel(dev, part, "buffer", "bcl_sample")
        launch(dev, kernel, upload(vol, part, "buffer", dev), placement_args(vol), pts_buf,
               out_buf, len(pts)).wait()
        print(f"\n@@ {label}", flush=True)
    if name in RENDERED:
        frames[f"render {name}"] = bcl.Renderer(bcc, name, device=dev,
                                                storage="buffer").frame(size=(32, 32))
        print(f"\n@@ render {name}", flush=True)
for precision in PRECISIONS_16:
    for name in ("box-nearest", "box-linear"):
        f = FILTERS[name]
        kernel = get_kernel(dev, f, "buffer", "bcl_sample", defines=precision_defines(precision))
        launch(dev, kernel, upload(bcc, f, "buffer", dev, precision), placement_args(bcc),
               pts_buf, out_buf, len(pts)).wait()
        print(f"\n@@ {name} {precision}", flush=True)
    bcl.Renderer(bcc, "box-linear", device=dev, storage="buffer",
                 precision=precision).frame(size=(32, 32))
    print(f"\n@@ render box-linear {precision}", flush=True)
tf = bcl.TransferFunction.from_colormap("bone", [(0.3, 0.0), (0.8, 0.5)])
for label, mode, skipping, kw in MODE_CASES:
    r = bcl.Renderer(bcc, "box-linear", mode=mode, device=dev, storage="buffer",
                     skipping=skipping)
    kw = {k: (tf if v == "tf" else bcl.Shading() if v == "shading" else v) for k, v in kw.items()}
    frames[f"mode {label}"] = r.frame(size=(32, 32), **kw)
    print(f"\n@@ mode {label}", flush=True)
for name, mode, kw in GRADIENT_CASES:
    kw = {k: (tf if v == "tf" else bcl.Shading() if v == "shading" else v) for k, v in kw.items()}
    bcl.Renderer(bcc, name, mode=mode, device=dev, storage="buffer").frame(
        size=(32, 32), gradient="analytic", **kw)
    print(f"\n@@ exact gradient {name} {mode}", flush=True)
np.savez("frames.npz", **frames)
"""


# Modes dvr and mip (box-linear), with and without skipping, and dvr's variants: (label,
# mode, skipping, frame keywords; "tf" / "shading" stand for the objects the child makes).
MODE_CASES = [
    ("dvr", "dvr", False, {"tf": "tf"}),
    ("dvr skipping", "dvr", True, {"tf": "tf"}),
    ("dvr shaded", "dvr", False, {"tf": "tf", "shading": "shading"}),
    ("dvr pre-integrated", "dvr", True, {"tf": "tf", "preintegrated": True}),
    ("mip", "mip", False, {}),
    ("mip skipping", "mip", True, {}),
    # iso skips by default in packets, so "render box-linear" above built (and checked) the
    # skipping variant; this case builds the other one, which a cached build would hide
    ("iso no skipping", "iso", False, {"iso": 0.5}),
]

# The exact gradient's programs (BCL_EXACT_GRADIENT) of a BCC cubic B-spline, two tricubic
# cosets: iso's (its gradient loop at the hits) and shaded dvr's (its march takes each
# sample's value and gradient from one call), where reading each coset's derivatives through
# linear fetches (256 loads) had left them scalar; and shaded dvr's of the trilinear one, whose
# cosets' gradients read their cells' 8 corners on buffers (sublattice.h).
GRADIENT_CASES = [("bspline-cubic", "iso", {"iso": 0.5}),
                  ("bspline-cubic", "dvr", {"tf": "tf", "shading": "shading"}),
                  ("bspline-linear", "dvr", {"tf": "tf", "shading": "shading"})]

# Every BCC filter's ray caster, built optimized (20-40 s each at PoCL's -O2): why this
# module is in the second tier.
RENDERED = tuple(filters_for("bcc"))

# 16-bit samples (bcl/kernels/precision.py): their loads must not stop the loops vectorizing
PRECISIONS_16 = ("unorm16", "half")


def remarks_per_kernel(device, cwd) -> dict[str, str]:
    """The remarks printed while each kernel was built, by kernel. The child runs in `cwd`,
    away from the checkout, so that it imports the installed bcl, as the tests do."""
    env = {k: v for k, v in os.environ.items() if k != "BCL_BUILD_OPTIONS"}
    env.update(POCL_VECTORIZER_REMARKS="1", POCL_KERNEL_CACHE="0")
    label = f"{device.cl_device.platform.name.strip()} / {device.cl_device.name.strip()}"
    child = (CHILD.replace("MODE_CASES", repr(MODE_CASES))
             .replace("PRECISIONS_16", repr(PRECISIONS_16)).replace("RENDERED", repr(RENDERED))
             .replace("GRADIENT_CASES", repr(GRADIENT_CASES)))
    proc = subprocess.run([sys.executable, "-c", child, label], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=1800, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    found, text = {}, ""
    for line in (proc.stdout + "\n").splitlines():
        if line.startswith("@@ "):
            found[line[3:]], text = text, ""
        else:
            text += line + "\n"
    return found


@pytest.fixture(scope="module")
def child_dir(tmp_path_factory):
    """Where the child runs and leaves frames.npz."""
    return tmp_path_factory.mktemp("vectorize")


@pytest.fixture(scope="module")
def remarks(device, child_dir):
    if not device.simd_width:
        pytest.skip(f"{device.name}: bcl asks for SIMD loops on PoCL's CPU devices only")
    return remarks_per_kernel(device, child_dir)


# The optimized frames compared with the suite's build: every mode case, and iso with the
# filters whose code is largest (cubic, quintic), where the optimizer has the most to change.
# On PoCL 3.1 they were equal bit for bit; 1e-6 leaves room for a compiler that contracts
# a multiply-add differently at -O0.
COMPARED_FILTERS = ("box-linear", "bspline-cubic", "box-quintic")


@pytest.mark.parametrize("label", [f"render {n}" for n in COMPARED_FILTERS]
                         + [f"mode {case[0]}" for case in MODE_CASES])
def test_optimized_build_draws_what_the_suite_build_draws(remarks, child_dir, label, device):
    import numpy as np

    import bcl

    optimized = np.load(child_dir / "frames.npz")[label]
    bcc = bcl.datasets.marschner_lobb(8)
    tf = bcl.TransferFunction.from_colormap("bone", [(0.3, 0.0), (0.8, 0.5)])
    if label.startswith("render "):
        r = bcl.Renderer(bcc, label[7:], device=device, storage="buffer")
        kw = {}
    else:
        _, mode, skipping, kw = next(c for c in MODE_CASES if c[0] == label[5:])
        r = bcl.Renderer(bcc, "box-linear", mode=mode, device=device, storage="buffer",
                         skipping=skipping)
        kw = {k: (tf if v == "tf" else bcl.Shading() if v == "shading" else v)
              for k, v in kw.items()}
    ours = r.frame(size=(32, 32), **kw)
    assert optimized.shape == ours.shape and (ours[..., 3] > 0).any()
    np.testing.assert_allclose(ours, optimized, rtol=0, atol=1e-6, err_msg=label)


# fcc-tricubic and fcc-cwb-cubic read 4 cosets x 64 samples = 256 values per point in a
# buffer (and their fetch-only bounds as many), over the ~250 pointers of one alias set at
# which LLVM gives up on proving them apart ("cannot identify array bounds";
# docs/architecture.md): they run as scalar code on CPUs. Strict: a PoCL that vectorizes
# them fails here, to drop the mark.
SCALAR = ("fcc-tricubic", "fcc-cwb-cubic")
TOO_MANY_LOADS = pytest.mark.xfail(strict=True, reason="256 loads per point: over LLVM's "
                                   "alias-set limit of about 250")


@pytest.mark.parametrize("name", [pytest.param(n, marks=TOO_MANY_LOADS)
                                  if n in SCALAR else n for n in FILTERS])
def test_sampling_kernel_is_vectorized(remarks, name, device):
    for label in (name, "fetch-only " + name):
        assert f"vectorized loop (vectorization width: {device.simd_width}" in remarks[label], (
            f"{label}: PoCL did not vectorize the loop over points; its reasons:\n"
            + "\n".join(sorted({ln for ln in remarks[label].replace("<unknown>", "\n").split("\n")
                                if "not vectorized" in ln})))


@pytest.mark.parametrize("name", RENDERED)
def test_render_kernel_phases_are_vectorized(remarks, name, device):
    lines = [ln.strip() for ln in read_source("rendering/raycast.cl").splitlines()]
    # each BCL_VECTORIZE loop (the gradient's is one loop, run once per difference term)
    loops = lines.count("BCL_VECTORIZE")
    found = remarks["render " + name].count(
        f"vectorized loop (vectorization width: {device.simd_width}")
    assert loops >= 5 and found >= loops, (
        f"render {name}: {found} of the ray caster's {loops} phase loops vectorized")


@pytest.mark.parametrize("label", [case[0] for case in MODE_CASES])
def test_render_modes_march_is_vectorized(remarks, label, device):
    # every mode's set-up loops (2) and its march (1); iso's refinement, gradient position
    # and gradient phases too (the other modes' compile away); with skipping, the rays'
    # set-up in block units and the look at the grid between rounds too
    skipping = {case[0]: case[2] for case in MODE_CASES}[label]
    expected = (6 if label.startswith("iso") else 3) + (2 if skipping else 0)
    found = remarks["mode " + label].count(
        f"vectorized loop (vectorization width: {device.simd_width}")
    assert found >= expected, f"mode {label}: {found} of {expected} ray-caster loops vectorized"


@pytest.mark.parametrize("name, mode", [case[:2] for case in GRADIENT_CASES])
def test_exact_gradient_programs_are_vectorized(remarks, name, mode, device):
    # every loop under BCL_VECTORIZE vectorized: PoCL names one it had to leave scalar
    # "Force=true"; and as many vectorized loops as the mode's case above (its march among them)
    text = remarks[f"exact gradient {name} {mode}"]
    found = text.count(f"vectorized loop (vectorization width: {device.simd_width}")
    assert "loop not vectorized (Force=true" not in text, (
        f"{name} {mode}, exact gradient: a phase loop stayed scalar")
    assert found >= (6 if mode == "iso" else 3), f"{name} {mode}: {found} loops vectorized"


@pytest.mark.parametrize("precision", PRECISIONS_16)
def test_16_bit_kernels_are_vectorized(remarks, precision, device):
    width = f"vectorized loop (vectorization width: {device.simd_width}"
    for name in ("box-nearest", "box-linear"):
        assert width in remarks[f"{name} {precision}"], f"{name} {precision}: not vectorized"
    found = remarks[f"render box-linear {precision}"].count(width)
    assert found >= 5, f"render box-linear {precision}: {found} phase loops vectorized"

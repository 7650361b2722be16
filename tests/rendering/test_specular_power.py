"""shade.h's bcl_pow01 (the specular power x^s every shaded sample pays) against numpy's
float64 power: its text taken from the header as it is, with common.h's helpers, built alone
(one tiny program, no filter), run over x in [0, 1] (a fine grid, random points, 0, 1 and
numbers near the smallest normal float) for shininesses from 0 to 10^4."""
import re

import numpy as np
import pyopencl as cl
import pytest

from bcl.kernels.programs import read_source

KERNEL = """
__kernel void power(__global const float *x, float s, __global float *out) {
    size_t i = get_global_id(0);
    out[i] = bcl_pow01(x[i], s);
}
"""


ABSOLUTE = 2e-7   # shade.h's claim: within 2e-7 of x^s,
RELATIVE = 1e-5   # and within 1e-5 relative where x^s > 1e-30 (s up to 128)


def helper(name: str, source: str) -> str:
    """The text of inline function `name` from `source`: its one line, else its braced
    block up to the first line that is a lone closing brace."""
    one_line = re.search(rf"inline float {name}\([^\n]*}}\n", source)
    match = one_line or re.search(rf"inline float {name}\(.*?\n}}\n", source, re.S)
    assert match, f"{name} not found"
    return match[0]


@pytest.fixture(scope="module")
def pow01(device):
    common, shade = read_source("common.h"), read_source("rendering/shade.h")
    source = "".join(helper(n, common) for n in ("bcl_max", "bcl_floor"))
    program = cl.Program(device.context, source + helper("bcl_pow01", shade) + KERNEL).build()
    kernel = cl.Kernel(program, "power")

    def run(x: np.ndarray, s: float) -> np.ndarray:
        x = np.ascontiguousarray(x, np.float32)
        mf = cl.mem_flags
        x_buf = cl.Buffer(device.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=x)
        out = np.empty_like(x)
        out_buf = cl.Buffer(device.context, mf.WRITE_ONLY, out.nbytes)
        kernel(device.queue, (len(x),), None, x_buf, np.float32(s), out_buf)
        cl.enqueue_copy(device.queue, out, out_buf)
        return out

    return run


X = np.concatenate([np.linspace(0.0, 1.0, 20001), np.random.default_rng(7).random(20000),
                    [0.0, 1.0, 1.1754944e-38, 2e-38, 1e-30, 0.5, 0.70710677, 0.70710683]])


@pytest.mark.parametrize("s", [0.0, 0.5, 1.0, 3.7, 20.0, 40.0, 100.0, 128.0, 1e4])
def test_specular_power_matches_numpy(pow01, s):
    x = X.astype(np.float32)
    want = x.astype(np.float64) ** s
    got = pow01(x, s).astype(np.float64)
    np.testing.assert_allclose(got, want, rtol=0, atol=ABSOLUTE)
    big = want > 1e-30
    if s <= 128:
        assert np.max(np.abs(got[big] - want[big]) / want[big]) < RELATIVE
    assert np.all(got[x == 1.0] == 1.0)   # a surface facing the eye: the full highlight


def test_below_the_smallest_normal_float_counts_as_zero(pow01):
    x = np.array([0.0, 1e-39, 1e-45], np.float32)
    assert pow01(x, 2.0).tolist() == [0.0, 0.0, 0.0]
    assert pow01(x, 0.0).tolist() == [1.0, 1.0, 1.0]

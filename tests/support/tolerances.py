"""Every numeric tolerance of the suite, in one place.

Errors are absolute, for data of range about 1. On a CPU (PoCL) interpolation runs in float32
with full-precision weights: the error is float32 rounding of the point coordinates and a few
operations, well below 1e-5. GPU texture units interpolate with about 8-bit fixed-point
weights (1/256 steps), so a linear fetch can be off by up to about 1/512 of the local data
difference; with up to 6 fetches that is up to about 1e-2 on random data of range 1.
"""
import bcl

CPU_ATOL = 2e-5
GPU_ATOL = 1.5e-2


def atol(device: "bcl.Device", storage: str) -> float:
    """Buffers interpolate in float32 on any device; images follow the texture unit."""
    return GPU_ATOL if (storage == "image" and device.is_gpu) else CPU_ATOL


def derivative_atol(device: "bcl.Device", storage: str, order: int,
                    spacing: float) -> tuple[float, ...]:
    """Tolerances of (value, gradient, Hessian) in world units, for data of range 1 on a
    lattice of smallest spacing `spacing` (a derivative of order k scales as 1 / spacing^k).
    On a CPU the kernel's derivatives are sums of differences of a few to 184 fetches with
    float32 weights (the point coordinates themselves are rounded to ~1e-6 cells at 10 cells,
    times a second or third derivative of a few): CPU_ATOL times 2 per order, in index units.
    Measured on 300 random points of tests/filters/test_derivatives.py: at most 4e-6 (gradient)
    and 2e-5 (Hessian) in index units, so this leaves a margin of 10 or more; the central
    differences of the float64 reference are good to ~1e-7. On a GPU image each fetch is off
    by up to 1/512 of the local data difference (module docstring), which a derivative's
    differences of fetches amplify by its weights' size, about 4 per order."""
    base = GPU_ATOL if (storage == "image" and device.is_gpu) else CPU_ATOL
    scale = 4.0 if base == GPU_ATOL else 2.0
    return tuple(base * scale ** k / spacing ** k for k in range(order + 1))

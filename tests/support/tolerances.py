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


# Bricked against whole frames (bcl/rendering/bricks.py). Every brick takes the whole frame's
# samples along each ray, so what differs is float32 rounding:
# - positions: a brick reads its upload at index r - offset, exact, but a filter that fetches
#   at fractional positions (bspline-cubic's trilinear fetches, any image sampler) rounds
#   them at the brick's smaller magnitudes: ~2^-24 x 16 cells ~ 1e-6 cells at 16^3, so values,
#   colours and depths move by ~1e-6 (measured at most 1.5e-6); an iso-value crossing that
#   moves to the next sample keeps the surface in its bracket, so the refined hit moves by
#   at most the last bisection bracket, step / 2^refine_steps;
# - dvr's compositing order: each brick composites its own samples from zero, then over the
#   ones in front: float32 sums of the same terms associated differently, ~samples x 2^-24
#   (about 100 samples per ray here; measured at most 3.6e-7).
BRICK_ROUNDING = 2e-5
# dvr with early ray termination: a ray stops once the opacity of its own brick's samples,
# not the whole ray's, reaches termination_opacity, so a brick behind may add what the whole
# ray would have dropped: at most the transmittance left, 1 - termination_opacity, per
# channel (measured 0.008 at 0.99).

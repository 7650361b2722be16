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

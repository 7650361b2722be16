"""Run the two device-API examples (mip.cl, gradient.cl) on a volume: how a user's own
kernel calls a bcl filter. `python examples/run_examples.py [filter] [storage]` prints a
summary of each result on a small Marschner-Lobb volume; tests/kernels/test_device_api.py
checks both against bcl.sample and independent references."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pyopencl as cl

import bcl
from bcl.kernels import device_api

HERE = Path(__file__).resolve().parent


def _program(name: str, filter: str, storage: str | None, precision: str = "float32"):
    api = device_api(filter, storage, precision=precision)
    return api, api.build((HERE / name).read_text())


def _box(volume: bcl.Volume) -> tuple[np.ndarray, np.ndarray]:
    """The world corners (x, y, z) of the volume's a samples: the examples stay inside."""
    lo = np.asarray(volume.origin, np.float64)
    hi = lo + (np.array(volume.shape[::-1]) - 1) * np.asarray(volume.spacing)
    return lo, hi


def _float4(v) -> np.ndarray:
    return np.array([*v, 0.0], dtype=np.float32)


def mip(volume: bcl.Volume, filter: str = "box-linear", storage: str | None = None,
        width: int = 16, height: int = 12, samples: int = 20, precision: str = "float32"):
    """(image (height, width), corner, step): the maximum along +z rays over the box."""
    api, prog = _program("mip.cl", filter, storage, precision)
    lo, hi = _box(volume)
    step = (hi - lo) / np.array([width - 1, height - 1, samples - 1])
    image = np.empty((height, width), np.float32)
    buf = cl.Buffer(api.device.context, cl.mem_flags.WRITE_ONLY, image.nbytes)
    prog.mip(api.device.queue, (width, height), None, *api.arguments(volume), _float4(lo),
             _float4(step), np.int32(width), np.int32(samples), buf)
    cl.enqueue_copy(api.device.queue, image, buf)
    return image, lo, step


def gradient_magnitude(volume: bcl.Volume, filter: str = "box-linear",
                       storage: str | None = None, size=(6, 5, 4), h: float = 0.25):
    """(|grad| [z][y][x] of shape size[::-1], corner, spacing, h) on a grid inside the box."""
    api, prog = _program("gradient.cl", filter, storage)
    lo, hi = _box(volume)
    spacing = (hi - lo) / (np.array(size) + 1)
    corner = lo + spacing
    out = np.empty(size[::-1], np.float32)
    buf = cl.Buffer(api.device.context, cl.mem_flags.WRITE_ONLY, out.nbytes)
    prog.gradient_magnitude(api.device.queue, tuple(size), None, *api.arguments(volume),
                            _float4(corner), _float4(spacing),
                            np.array([*size, 0], np.int32), np.float32(h), buf)
    cl.enqueue_copy(api.device.queue, out, buf)
    return out, corner, spacing, h


def main(argv: list[str]) -> None:
    filter = argv[0] if argv else "box-linear"
    storage = argv[1] if len(argv) > 1 else None
    cc = bcl.FILTERS[filter.partition(":")[0]].lattice == "cc"
    volume = bcl.datasets.marschner_lobb_cc(21) if cc else bcl.datasets.marschner_lobb(16)
    image = mip(volume, filter, storage)[0]
    grad = gradient_magnitude(volume, filter, storage)[0]
    print(f"mip: {image.shape} max {image.max():.4f}; |grad|: {grad.shape} "
          f"mean {grad.mean():.4f}")


if __name__ == "__main__":
    main(sys.argv[1:])

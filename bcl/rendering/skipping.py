"""The skipping grid on a device and the distance field a frame reads from it
(cl/rendering/skip.h): which blocks can matter comes from the mode's own block test
(`_matters`), run over every block by the render program's bcl_block_matters kernel, so the
rule has one source; the host turns it into distances (blocks.distance_field) and uploads
them. Made again only when the frame's mode settings or transfer function change.
"""
from __future__ import annotations

import numpy as np
import pyopencl as cl

from ..device import Device
from .blocks import distance_field
from .view import FRAME_FIELDS, VIEW_FIELDS

# the view's fields a block test may read: the modes' settings, not the camera's
_SETTINGS_FIELDS = tuple(f.name for f in VIEW_FIELDS
                         if f.name not in {g.name for g in FRAME_FIELDS})


class SkipGrid:
    """A block grid ((nbz, nby, nbx, 2) float32 ranges, blocks.block_grid) uploaded to
    `device`, with the distance field of the last settings it was asked for."""

    def __init__(self, device: Device, grid: np.ndarray) -> None:
        self.device = device
        self.shape = grid.shape[:3]
        self.count = grid.shape[2::-1]   # blocks along x, y, z (the view's block_count)
        flat = np.ascontiguousarray(grid.reshape(-1, 2))
        device.check_buffer(flat.nbytes * 3 // 2, "the skipping grid")   # with the distances
        self.blocks = cl.Buffer(device.context, cl.mem_flags.READ_ONLY |
                                cl.mem_flags.COPY_HOST_PTR, hostbuf=flat)
        self.nbytes = flat.nbytes * 3 // 2
        self._key: tuple | None = None
        self._distances: cl.Buffer | None = None

    def distances(self, queue: cl.CommandQueue, kernel: cl.Kernel, volume_args: tuple,
                  view: np.ndarray, view_buf: cl.Buffer, tables: tuple) -> cl.Buffer:
        """The distance field for a frame of `kernel` (its program's bcl_block_matters) with
        `view` (uploaded as view_buf) and the transfer function's `tables`: made on the
        first call and again where the settings, tables or program differ from the last."""
        key = (kernel, *tables, b"".join(view[name].tobytes() for name in _SETTINGS_FIELDS))
        if self._key != key:
            matters = self.matters(queue, kernel, volume_args, view_buf, tables)
            d = distance_field(matters)
            self._distances = cl.Buffer(self.device.context, cl.mem_flags.READ_ONLY |
                                        cl.mem_flags.COPY_HOST_PTR, hostbuf=d)
            self._key = key   # holds the tables, so their ids are not reused meanwhile
        return self._distances

    def matters(self, queue: cl.CommandQueue, kernel: cl.Kernel, volume_args: tuple,
                view_buf: cl.Buffer, tables: tuple) -> np.ndarray:
        """Which blocks can matter (bool, the grid's shape), by the mode's own test on the
        device (every block, for a mode whose test reads each ray's state)."""
        program = kernel.get_info(cl.kernel_info.PROGRAM)
        test = cl.Kernel(program, "bcl_block_matters")
        out = np.empty(self.shape, np.uint8)
        buf = cl.Buffer(self.device.context, cl.mem_flags.WRITE_ONLY, out.nbytes)
        test(queue, (out.size,), None, *volume_args, view_buf, self.blocks, *tables, buf)
        cl.enqueue_copy(queue, out, buf)
        return out.astype(bool)

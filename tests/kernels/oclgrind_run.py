"""Run by tests/kernels/test_oclgrind.py inside Oclgrind: every kernel variant (each filter x
storage x skeleton) on tiny inputs, then a deliberate out-of-bounds write (the control that
shows the checker is on). Prints the variant count on stdout; Oclgrind reports on stderr."""
import numpy as np
import pyopencl as cl

import bcl
from bcl.filters.registry import FILTERS

dev = bcl.select_device("oclgrind")
rng = np.random.default_rng(0)
bcc = bcl.BCCVolume(rng.random((4, 4, 4)), rng.random((4, 4, 4)))
cc = bcl.CCVolume(rng.random((4, 4, 4)))
pts = rng.uniform(-1.5, 5.5, (24, 3))      # inside, on the border and outside (clamp-to-edge)
volumes = {"bcc": bcc, "cc": cc, "fcc": bcl.FCCVolume(*(rng.random((4, 4, 4)) for _ in range(4)))}
n = 0
for name, f in FILTERS.items():
    vol = volumes[f.lattice]
    for storage in ("image", "buffer"):
        assert np.isfinite(bcl.sample(vol, pts, name, device=dev, storage=storage)).all()
        n += 1
        bcl.render(vol, name, iso=0.5, size=(5, 3), device=dev, storage=storage)
        n += 1
ctx, queue = dev.context, dev.queue
buf = cl.Buffer(ctx, cl.mem_flags.WRITE_ONLY, 4 * 4)
prg = cl.Program(ctx, "__kernel void oob(__global float *x) { x[get_global_id(0) + 4] = 1; }")
prg.build().oob(queue, (1,), None, buf)
queue.finish()
print(f"variants {n}")

"""The CC-to-BCC upsampling chunk by chunk with dask, writing straight into the BCC file.

The half-sample shift is separable: pass `axis` rechunks the data so that each block holds
whole lines along `axis` (chunked `chunk` x `chunk` across the other two) and shifts them with
a 1D FFT (bcl.conversion.shift_lines). A task holds one block: its line length L times
chunk^2 float32 samples, about 6 such arrays at its peak with the mirror boundary (the
doubled line and the FFT's spectrum); peak memory is about
workers x 6 x L x chunk^2 x 4 bytes, plus dask's rechunk buffers, whatever the volume's size.
On a dask.distributed cluster (pass `client`) every worker must see the input and output
paths (a shared file system).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from .conversion import check_boundary, shift_lines
from .io import chunks_for


def _finite_float32(block: np.ndarray) -> np.ndarray:
    out = np.asarray(block, dtype=np.float32)
    if not np.all(np.isfinite(out)):
        raise ValueError("the input holds NaN or inf samples; replace them before converting")
    return out


def upsample_dask(data: Any, boundary: str = "mirror", chunk: int = 64):
    """(a, b) as lazy float32 dask arrays for CC `data` [z, y, x] (any array-like, e.g. a
    memmap or a zarr array, or a dask array)."""
    import dask.array as da

    check_boundary(boundary)
    if chunk < 1:
        raise ValueError(f"chunk must be positive, got {chunk}")
    x = data if isinstance(data, da.Array) else da.from_array(data, chunks=(chunk,) * 3)
    a = x.map_blocks(_finite_float32, dtype=np.float32)
    b = a
    for axis in range(3):
        shape = [chunk] * 3
        shape[axis] = -1
        b = b.rechunk(tuple(shape)).map_blocks(shift_lines, axis=axis, boundary=boundary,
                                               dtype=np.float32)
    return a, b


def store(arrays: dict, group, client: Any = None, progress: bool = False) -> None:
    """Compute dask arrays into the zarr arrays of `group`, chunk-aligned (no two tasks
    write one zarr chunk), on the local threads or on `client`'s cluster."""
    import dask
    import dask.array as da

    sources, targets = [], []
    for name, arr in arrays.items():
        sources.append(arr.rechunk(chunks_for(arr.shape)))
        targets.append(group[name])
    job = da.store(sources, targets, lock=False, compute=False)
    if client is not None:
        futures = client.compute(job)
        if progress:
            from distributed import progress as dprogress
            dprogress(futures)
        client.gather(futures)
    elif progress:
        from dask.diagnostics import ProgressBar
        with ProgressBar():
            dask.compute(job)
    else:
        dask.compute(job)

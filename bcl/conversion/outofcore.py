"""The CC-to-BCC upsampling chunk by chunk with dask, writing straight into the BCC file.

The half-sample shift is separable, and each pass over the data is embarrassingly parallel:
0. `a`: the input, checked finite, stored in chunk^3 chunks (the file's chunking);
1. slabs of `chunk/4` z-layers (whole lines along x and y) are shifted along x and y and
   stored in an uncompressed scratch array inside the (still hidden) output folder, chunked
   (chunk/4, chunk, chunk);
2. columns of (nz, chunk, chunk) (whole lines along z) are read back, shifted along z and
   stored as `b`; the scratch array is deleted.
No pass rechunks across the whole volume, so memory is bounded by what the tasks in flight
hold: a task in pass 2 holds about 6 x nz x chunk^2 x 4 bytes (the mirror doubles the line,
the FFT adds a spectrum), one in pass 1 about 6 x (chunk/4) x ny x nx x 4 bytes. The scratch
array costs disk, not memory: 4 bytes a sample. On a dask.distributed cluster (pass `client`)
every worker must see the input and output paths (a shared file system).
"""
from __future__ import annotations

import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..files.lattice_file.write import every_chunk
from ..lattice.volume import F32_MAX
from .fourier import check_boundary, shift_axis


class _Lazy:
    """An array-like over a numpy array (a memmap): dask's from_array copies real ndarrays
    into its graph up front (for a memmap: reads the whole file into memory), but reads a
    plain array-like chunk by chunk, in the tasks. (Each from_array below also passes
    name=False: hashing an unknown array-like for a name pickles all of it.)"""

    def __init__(self, data: np.ndarray) -> None:
        self.data, self.shape, self.dtype, self.ndim = data, data.shape, data.dtype, data.ndim

    def __getitem__(self, index) -> np.ndarray:
        return np.array(self.data[index])


def _finite_float32(block: np.ndarray) -> np.ndarray:
    """The block in float32, or the in-memory path's reasons: finite samples beyond
    float32's range (other units) are said to be so, not called NaN or inf."""
    with np.errstate(over="ignore", invalid="ignore"):   # said below, not warned
        out = np.asarray(block, dtype=np.float32)
    if not np.all(np.isfinite(out)):
        if np.all(np.isfinite(block)):
            raise ValueError(f"the input holds samples beyond float32's range (|value| <= "
                             f"{F32_MAX:.4g}); rescale them (other units) before converting")
        raise ValueError("the input holds NaN or inf samples; replace them before converting")
    return out


def _shift_xy(block: np.ndarray, boundary: str, kinds: Sequence[str]) -> np.ndarray:
    return shift_axis(shift_axis(_finite_float32(block), 2, boundary, kinds[0]), 1, boundary,
                      kinds[1])


def _run(job: Any, client: Any, progress: bool) -> None:
    """Compute a dask store job on local threads or on `client`'s cluster. On Ctrl-C (or any
    error) no local write is left in flight: tasks not started are cancelled and the running
    ones finish before this returns, so the caller can remove the partial output. On a
    cluster the futures are cancelled; tasks already running on remote workers cannot be
    stopped from here."""
    import os
    from concurrent.futures import ThreadPoolExecutor
    from contextlib import nullcontext

    import dask

    if client is not None:
        futures = client.compute(job)
        try:
            if progress:
                from distributed import progress as dprogress
                dprogress(futures)
            client.gather(futures)
        except BaseException:
            client.cancel(futures)
            raise
        return
    from dask.diagnostics import ProgressBar

    pool = ThreadPoolExecutor(os.cpu_count() or 1)
    try:
        with ProgressBar() if progress else nullcontext():
            dask.compute(job, scheduler="threads", pool=pool)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def upsample_into(data: Any, a_array, b_array, folder: Path, boundary: str = "mirror",
                  chunk: int = 64, client: Any = None, progress: bool = False,
                  kinds: Sequence[str] = ("fourier",) * 3) -> None:
    """Fill the zarr arrays `a_array` and `b_array` (of the file being written at `folder`,
    chunked in cubes of `chunk`) from CC `data` [z, y, x] (any array-like: a memmap, a zarr
    array), interpolating along x, y, z by `kinds` (bcl.conversion.fourier.shift_axis)."""
    import dask.array as da
    import zarr

    check_boundary(boundary)
    if chunk < 4:
        raise ValueError(f"chunk must be at least 4, got {chunk}")
    if isinstance(data, np.ndarray):
        data = _Lazy(data)
    nz, ny, nx = data.shape
    slab = chunk // 4
    _, cy, cx = b_array.chunks          # every write below covers whole zarr chunks
    a = da.from_array(data, chunks=a_array.chunks, name=False)
    a = a.map_blocks(_finite_float32, dtype=np.float32)
    _run(da.store(a, every_chunk(a_array), lock=False, compute=False), client, progress)

    scratch_path = folder / "_scratch"
    scratch = zarr.open_group(str(scratch_path), mode="w-").create_array(
        "b_xy",
        shape=(nz, ny, nx),
        dtype="float32",
        chunks=(min(slab, nz), cy, cx),
        compressors=None,
    )
    try:
        slabs = da.from_array(data, chunks=(slab, ny, nx), name=False)
        shifted_xy = slabs.map_blocks(_shift_xy, boundary, kinds, dtype=np.float32)
        _run(da.store(shifted_xy, scratch, lock=False, compute=False), client, progress)
        columns = da.from_zarr(scratch, chunks=(nz, cy, cx))
        b = columns.map_blocks(shift_axis, axis=0, boundary=boundary, kind=kinds[2],
                               dtype=np.float32)
        _run(da.store(b, every_chunk(b_array), lock=False, compute=False), client, progress)
    finally:
        shutil.rmtree(scratch_path, ignore_errors=True)

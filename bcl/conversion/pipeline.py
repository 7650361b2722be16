"""Convert a CC scan file to a BCC (or FCC) file: read, (optionally) make isotropic, upsample
or resample, write atomically. Used by `bcl convert` and callable from Python."""
from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..files.atomic import atomic_directory, deferred_interrupt
from ..files.lattice_file.attributes import check_modality, describe
from ..files.lattice_file.output import check_output, check_replaceable
from ..files.lattice_file.write import checksum, create_file
from ..files.readers import Scan, read_scan
from ..lattice.lattices import get_lattice
from ..lattice.statistics import compute
from ..lattice.volume import BCCVolume, CCVolume, Volume, owned
from ..memory import available_memory
from .fourier import check_boundary, half_shift, resample_axis, resample_cc_to_bcc, upsample_cc
from .interpolation import axis_interpolations, check_interpolation, describe_choice
from .pyramid import check_levels, save

METHODS = ("upsample", "resample")


def in_memory_peak(shape: Sequence[int], levels: int = 1, cosets: int = 2) -> int:
    """Bytes the in-memory upsampling needs: input as float32, the lattice's `cosets` (BCC's
    a and b), slab temporaries; with a pyramid (levels > 1) also the first halving's: b's
    whole-volume half-sample shift (its mirrored copy, spectrum and result: about 6
    sub-lattices), then (a + b) / 2 and its DCT (2 more)."""
    pyramid = 8 * int(np.prod(shape)) * 4 if levels > 1 else 0
    return (1 + cosets) * int(np.prod(shape)) * 4 + pyramid + (256 << 20)


MAX_SIZE_GIB = 1.0   # default cap on the BCC volume --isotropic may make (a + b, float32)


def isotropic_shape(shape, spacing) -> tuple[int, int, int]:
    """(nz, ny, nx) after resampling every axis to the smallest spacing."""
    h = np.asarray(spacing, dtype=float)
    ratio = h.min() / h                          # new step in old index units, (x, y, z)
    return tuple(int(np.floor((n - 1) / r + 1e-9)) + 1
                 for n, r in zip(shape, ratio[::-1]))  # type: ignore[return-value]


def check_isotropic_size(shape, spacing, max_gib: float) -> None:
    """Refuse before any work when --isotropic would make a BCC volume above `max_gib`."""
    out = isotropic_shape(shape, spacing)
    gib = 2 * 4 * float(np.prod(out)) / 2**30
    if gib > max_gib:
        raise ValueError(f"--isotropic would resample {shape[::-1]} (x, y, z) at spacing "
                         f"{tuple(spacing)} to {out[::-1]}: a {gib:.3g} GiB BCC volume, above "
                         f"the {max_gib:g} GiB limit; check the spacing, or pass --max-size "
                         f"{np.ceil(gib):g} (GiB) to allow it")


MAX_CHUNK = 1024   # a chunk of 1024^3 float32 samples is 4 GiB, each held whole in memory


def check_numbers(chunk: int, max_size: float) -> None:
    """Refuse a chunk edge or an --isotropic cap that is no usable number (zarr's message
    for a negative chunk named neither, and a NaN cap let any size through)."""
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or not (
            1 <= chunk <= MAX_CHUNK):
        raise ValueError(f"--chunk is a chunk's edge in samples, a whole number in "
                         f"[1, {MAX_CHUNK}], got {chunk!r}")
    if not (isinstance(max_size, (int, float)) and math.isfinite(max_size) and max_size > 0):
        raise ValueError(f"--max-size is the largest --isotropic result in GiB, a positive "
                         f"finite number, got {max_size!r}")


def make_isotropic(scan: Scan, boundary: str, kinds: Sequence[str] = ("fourier",) * 3) -> Scan:
    """Resample every axis to the smallest spacing (in memory), by the interpolation `kinds`
    gives along x, y, z."""
    h = np.asarray(scan.spacing, dtype=float)
    hmin = float(h.min())
    data = np.asarray(scan.data, dtype=np.float32)
    for axis_xyz in range(3):
        if h[axis_xyz] == hmin:
            continue
        axis = 2 - axis_xyz                     # data is [z, y, x]
        n = data.shape[axis]
        ratio = hmin / h[axis_xyz]              # new step in old index units
        count = int(np.floor((n - 1) / ratio + 1e-9)) + 1
        data = resample_axis(data, axis, np.arange(count) * ratio, boundary, kinds[axis_xyz])
    return dataclasses.replace(scan, data=np.ascontiguousarray(data), spacing=(hmin,) * 3,
                               source={**scan.source, "isotropic_from": list(scan.spacing)})


def convert(input: str | os.PathLike, output: str | os.PathLike, *, method: str = "upsample",
            boundary: str = "mirror", shape: tuple[int, int, int] | None = None,
            dtype: str | None = None, endian: str = "little", offset: int = 0,
            spacing: Sequence[float] | None = None, origin: Sequence[float] | None = None,
            isotropic: bool = False, max_size: float = MAX_SIZE_GIB,
            out_of_core: bool | None = None, chunk: int = 64,
            client: Any = None, force: bool = False, progress: bool = False,
            source: dict | None = None, prefilter: str | None = None,
            prefilter_method: str = "interpolating", series: str | None = None,
            levels: int = 1, modality: str | None = None, interpolation: str = "auto",
            say: Callable[[str], None] | None = None, lattice: str = "bcc") -> Path:
    """Convert the CC scan at `input` into a BCC file at `output` and return its path; with
    `lattice="fcc"` an FCC file instead (bcl.upsample_cc: the scan is coset 0, the other
    three its interpolation at their offsets; upsample only, in memory, no pyramid).

    `out_of_core=None` decides by size: dask when the in-memory peak would exceed half the
    available memory (or when a dask `client` is given). The input is never modified; the
    output is written under a temporary name and renamed at the end. `source` adds
    provenance to the file's `source` attribute. `prefilter` (a filter spec) stores the
    coefficients of that filter instead of the samples (bcl.prefilter, in memory), marked as
    such in the file. `series` picks one SeriesInstanceUID of a DICOM folder holding several.
    A scan's scanner space and direction matrix (NRRD, NIfTI, DICOM) go into the file.
    `levels` > 1 adds a BCC-aware pyramid of that many levels (in memory, with `boundary`:
    bcl.conversion.pyramid). `modality` ("ct", "mr", "other") overrides what the scan says
    (DICOM's Modality); the file records it, with the statistics of the scan's values that
    defaults come from (bcl.lattice.statistics). `interpolation` ("auto", "fourier",
    "cubic", "linear") is how `b` (and --isotropic) interpolate: "auto" is band-limited
    except along an axis more than twice as coarse as the finest, where it rings
    (bcl/conversion/interpolation.py); `say` receives a line for each axis that is not
    band-limited."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {METHODS}")
    cosets = check_conversion_lattice(lattice, method, levels, out_of_core)
    check_levels(levels)
    check_numbers(chunk, max_size)
    if levels > 1 and prefilter is not None:
        raise ValueError("--levels and --prefilter cannot be combined: a pyramid is made of "
                         "samples (convert with --levels, then prefilter a level you load)")
    if levels > 1 and out_of_core:
        raise ValueError("--levels runs in memory; it cannot be combined with --out-of-core "
                         "(convert without --levels for a scan this large)")
    if prefilter is not None:
        from ..filters.prefilter import check_prefilter_request
        from ..filters.registry import filters_for, get_filter
        f = get_filter(prefilter)
        if f.lattice != lattice:   # before the filter's stencil is measured (a build)
            raise ValueError(f"--prefilter {f.spec} reconstructs {f.lattice.upper()} volumes, "
                             f"and this conversion's lattice is {lattice}: use --lattice "
                             f"{f.lattice}, or one of {', '.join(filters_for(lattice))}")
        check_prefilter_request(f, prefilter_method)
        if out_of_core:
            raise ValueError("--prefilter runs in memory; it cannot be combined with "
                             "--out-of-core (convert first, then prefilter a smaller volume)")
    check_boundary(boundary)
    if modality is not None:
        check_modality(modality)
    check_interpolation(interpolation)
    out = check_output(output, force, inputs=(input,))
    scan = read_scan(input, shape, dtype, endian, offset, series)
    scan.modality = modality or scan.modality
    if spacing is not None:
        scan.spacing = tuple(float(v) for v in spacing)
    if origin is not None:
        scan.origin = tuple(float(v) for v in origin)
    CCVolume(np.zeros((1, 1, 1)), spacing=scan.spacing, origin=scan.origin)  # validates both
    kinds = axis_interpolations(scan.spacing, interpolation)
    resampled: dict = {}
    if isotropic and len(set(scan.spacing)) > 1:
        check_isotropic_size(scan.data.shape, scan.spacing, max_size)
        lines = describe_choice(scan.spacing, kinds, scan.unit, "resampling to the finest")
        scan = make_isotropic(scan, boundary, kinds)
        resampled = {"isotropic_interpolation": dict(zip("xyz", kinds))}   # what it used
        kinds = axis_interpolations(scan.spacing, interpolation)
    else:
        lines = describe_choice(scan.spacing, kinds, scan.unit)
    for line in lines if say else ():
        say(line)
    dask_mode = out_of_core
    if dask_mode is None:
        dask_mode = (client is not None
                     or in_memory_peak(scan.data.shape, levels, cosets)
                     > available_memory() // 2)
    if dask_mode and lattice != "bcc":
        need = in_memory_peak(scan.data.shape, 1, cosets) / 2**30
        raise ValueError(f"this scan is too large for the in-memory {lattice.upper()} "
                         f"conversion (about {need:.1f} GiB); crop or downsample it, or "
                         f"convert it to BCC (out of core)")
    if dask_mode and levels > 1:
        raise ValueError("this scan is too large for the in-memory pyramid; convert it without "
                         "--levels")
    if dask_mode and prefilter is not None:
        raise ValueError("this scan is too large for the in-memory prefilter (it needs about "
                         "250 bytes per lattice point); convert it without --prefilter")
    if dask_mode and method != "upsample":
        raise ValueError("out-of-core conversion supports method 'upsample' only; "
                         "resampling runs in memory (use out_of_core=False)")
    source = {**scan.source, "method": method, "boundary": boundary,
              "interpolation": dict(zip("xyz", kinds)), **resampled,
              "cc_shape": list(scan.data.shape), "cc_spacing": list(scan.spacing),
              "out_of_core": bool(dask_mode), **(source or {})}
    if dask_mode:
        from .outofcore import upsample_into
        attrs = describe("bcc", scan.data.shape, scan.spacing, scan.origin, source,
                         unit=scan.unit, space=scan.space, direction=scan.direction,
                         modality=scan.modality)
        with atomic_directory(out, check_replaceable if force else None) as tmp:
            group, (arrays,) = create_file(tmp, attrs, ("a", "b"), chunk)
            upsample_into(scan.data, arrays["a"], arrays["b"], tmp, boundary, chunk, client,
                          progress, kinds)
            # the CRC-32s of what is now on disk (one read of the output), for load to verify
            attrs["checksums"] = {name: checksum(arr, arr.chunks[0])
                                  for name, arr in arrays.items()}
            attrs["statistics"] = compute(scan.data).to_json()   # checked finite by now
            with deferred_interrupt():
                group.attrs["bcl"] = attrs
        return out
    vol = (bcc_in_memory(scan, method, boundary, progress, kinds) if lattice == "bcc" else
           upsampled_in_memory(scan, lattice, boundary, kinds))
    if prefilter is not None:
        from ..filters.prefilter import prefilter as make_coefficients
        samples = vol
        vol = make_coefficients(vol, prefilter, prefilter_method)
        vol.space, vol.direction = scan.space, scan.direction
        vol.modality, vol.statistics = samples.modality, samples.statistics   # of the samples
        source = {**source, "prefilter": {"filter": vol.coefficients_for,
                                          "method": prefilter_method}}
    return save(vol, out, source=source, force=force, unit=scan.unit, levels=levels,
                boundary=boundary)


def check_conversion_lattice(lattice: str, method: str, levels: int,
                             out_of_core: bool | None) -> int:
    """The coset count of `lattice` if a scan converts to it with these options: BCC with
    any; another lattice (FCC) by upsampling in memory, without a pyramid."""
    lat = get_lattice(lattice)
    if lat.name == "bcc":
        return lat.cosets
    if lat.name == "cc":
        raise ValueError("a scan is already a CC volume: convert it to 'bcc' or 'fcc'")
    for bad, what in ((method != "upsample", f"--method {method} (resampling is BCC only)"),
                      (levels > 1, "--levels (the pyramid is BCC only)"),
                      (bool(out_of_core), "--out-of-core")):
        if bad:
            raise ValueError(f"--lattice {lattice} upsamples in memory; it cannot be combined "
                             f"with {what}")
    return lat.cosets


def upsampled_in_memory(scan: Scan, lattice: str, boundary: str,
                        kinds: Sequence[str]) -> Volume:
    """The volume of `lattice` upsampled from a CC scan (bcl.upsample_cc), with the scan's
    placement and orientation."""
    vol = upsample_cc(CCVolume(scan.data, spacing=scan.spacing, origin=scan.origin), lattice,
                      boundary=boundary, interpolation=kinds)
    vol.space, vol.direction, vol.modality = scan.space, scan.direction, scan.modality
    return vol


def bcc_in_memory(scan: Scan, method: str, boundary: str, progress: bool,
                  kinds: Sequence[str]) -> BCCVolume:
    """The BCC volume of a CC scan, made in memory by `method` (docs/conversion.md) with the
    interpolation `kinds` along x, y, z, with the scan's placement and orientation."""
    cc = CCVolume(scan.data, spacing=scan.spacing, origin=scan.origin)
    if method == "upsample":
        # half_shift's result is a fresh C-contiguous float32 array, ours alone (owned's
        # condition); np.ascontiguousarray would make a view of a '<f4' one (a raw float32
        # scan read as little-endian), which owned rightly refuses
        b = half_shift(cc.a, boundary, progress, kinds)
        vol = BCCVolume(cc.a, owned(b), spacing=cc.spacing, origin=cc.origin)
    else:
        vol = resample_cc_to_bcc(cc, boundary=boundary, interpolation=kinds)
    vol.space, vol.direction, vol.modality = scan.space, scan.direction, scan.modality
    return vol


def scan_volume(input: str | os.PathLike, *, boundary: str = "mirror",
                progress: bool = False, series: str | None = None) -> BCCVolume:
    """A CC scan (any input `convert` reads) as a BCC volume in memory by the upsample
    method, nothing written: what `bcl view SCAN` shows. A scan too large for memory is
    refused with the way round (convert it out of core to a file, then view the file);
    other methods (resample needs far more memory) go through `convert` to a file."""
    method = "upsample"
    check_boundary(boundary)
    scan = read_scan(input, series=series)
    need, have = in_memory_peak(scan.data.shape), available_memory() // 2
    if need > have:
        raise ValueError(f"{input}: converting this scan in memory needs about "
                         f"{need / 2**30:.1f} GiB ({have / 2**30:.1f} GiB is the limit here); "
                         f"run bcl convert --out-of-core to a file first and view that")
    return bcc_in_memory(scan, method, boundary, progress, axis_interpolations(scan.spacing))


"""Read CC scans into (data[z, y, x], spacing (x, y, z), origin (x, y, z), source) with the
field's own libraries: pynrrd, nibabel, pydicom, tifffile, zarr (OME-Zarr), numpy. The grid is
kept as it is; per-axis spacing is carried. Raw and .npy inputs are memory-mapped and
OME-Zarr arrays read chunk by chunk (out-of-core friendly). Formats that carry an
orientation (NRRD, NIfTI, DICOM) are reordered onto the world axes of their scanner space
(`orientation.orient`), and the Scan keeps that space and the file's direction matrix.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .jsonfile import check_zarr_metadata
from .orientation import as_rows, orient, split_steps

RAW_DTYPES = ("uint8", "int8", "uint16", "int16", "uint32", "int32", "float32", "float64")


@dataclass
class Scan:
    """A CC scan as read: data indexed [z, y, x] (possibly a read-only memmap or a view of
    one) along the world axes. `space` ("LPS", "RAS" or "unknown") and `direction` (the
    file's 3x3 direction matrix, rows; column c the world direction of the file's index axis
    c) are None where the format has no orientation."""

    data: Any
    spacing: tuple[float, float, float] = (1.0, 1.0, 1.0)
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: dict = field(default_factory=dict)
    space: str | None = None
    direction: tuple[tuple[float, float, float], ...] | None = None
    unit: str | None = None     # the length unit of spacing and origin, where the file says
    modality: str | None = None  # "ct", "mr", "other" where the file says (DICOM's Modality)


def oriented_scan(data: Any, spacing, origin, direction, space: str, path: Path,
                  source: dict) -> Scan:
    """The Scan of a file that gives its orientation: data [k, j, i] with `spacing` along its
    index axes, `origin` and `direction` as in the file (orientation module docstring)."""
    placed = orient(data, spacing, origin, direction, str(path))
    rows = tuple(tuple(row) for row in as_rows(direction))
    return Scan(placed.data, placed.spacing, placed.origin, source, space, rows)


def _check_3d(data: Any, path: Path) -> Any:
    shape = tuple(data.shape)
    if len(shape) == 4 and 1 in shape:      # a singleton channel or time axis
        data = np.squeeze(np.asarray(data)) if shape.count(1) == 1 else data
        shape = tuple(data.shape)
    if len(shape) != 3:
        raise ValueError(f"{path}: expected a 3D volume, got {len(shape)}D data of shape {shape}")
    if 0 in shape:
        raise ValueError(f"{path}: the volume has a zero-length axis (shape {shape})")
    kind = np.dtype(data.dtype)
    if not (np.issubdtype(kind, np.integer) or np.issubdtype(kind, np.floating)):
        raise ValueError(f"{path}: samples must be real numbers, got dtype {kind}")
    return data


MAX_AXIS = 2**31 - 1   # samples per axis: the kernels index in 32 bits


def _g(n) -> str:
    """A number as %g (a 300-digit integer is unreadable), anything else as Python shows it."""
    return f"{n:g}" if isinstance(n, (int, float, np.number)) else repr(n)


def _whole(n, low: int, high: int) -> bool:
    return (isinstance(n, (int, np.integer)) and not isinstance(n, bool)
            and low <= n <= high)


def read_raw(path: Path, shape: tuple[int, int, int] | None, dtype: str | None,
             endian: str = "little", offset: int = 0) -> Scan:
    """Headerless samples; `shape` is (x, y, z), x fastest."""
    if shape is None or dtype is None:
        raise ValueError(f"{path}: a raw file needs its shape and dtype "
                         f"(--shape XxYxZ --dtype one of {', '.join(RAW_DTYPES)})")
    if dtype not in RAW_DTYPES:
        raise ValueError(f"unknown dtype {dtype!r}; expected one of {', '.join(RAW_DTYPES)}")
    if endian not in ("little", "big"):
        raise ValueError(f"endian must be 'little' or 'big', got {endian!r}")
    if len(shape) != 3 or not all(_whole(n, 1, MAX_AXIS) for n in shape):
        raise ValueError(f"{path}: --shape must be three whole numbers of samples X, Y, Z in "
                         f"[1, {MAX_AXIS}], got {'x'.join(map(_g, shape))}")
    if not _whole(offset, 0, path.stat().st_size):
        raise ValueError(f"{path}: --offset is the header's size in bytes, a whole number in "
                         f"[0, {path.stat().st_size}] (the file's size), got {_g(offset)}")
    dt = np.dtype(dtype).newbyteorder("<" if endian == "little" else ">")
    nx, ny, nz = shape
    want = offset + nx * ny * nz * dt.itemsize
    size = path.stat().st_size
    if size != want:
        raise ValueError(f"{path}: {size} bytes, but shape {nx}x{ny}x{nz} of {dtype} needs "
                         f"{want} bytes{f' (with a {offset}-byte header)' if offset else ''}; "
                         f"check --shape and --dtype")
    data = np.memmap(path, dtype=dt, mode="r", offset=offset, shape=(nz, ny, nx))
    return Scan(data, source={"format": "raw", "dtype": dtype, "endian": endian})


def read_dat(path: Path) -> Scan:
    """The classic .dat volumes: three little-endian uint16 sizes (x, y, z), then uint16
    samples, x fastest."""
    size = path.stat().st_size
    if size < 6:
        raise ValueError(f"{path}: truncated .dat header ({size} bytes, need 6)")
    nx, ny, nz = (int(v) for v in np.fromfile(path, dtype="<u2", count=3))
    want = 6 + 2 * nx * ny * nz
    if min(nx, ny, nz) == 0:
        raise ValueError(f"{path}: .dat header gives a zero size ({nx} x {ny} x {nz})")
    if size != want:
        raise ValueError(f"{path}: .dat header says {nx} x {ny} x {nz} (needs {want} bytes), "
                         f"file has {size}: corrupt or truncated")
    data = np.memmap(path, dtype="<u2", mode="r", offset=6, shape=(nz, ny, nx))
    return Scan(data, source={"format": "dat"})


def read_npy(path: Path) -> Scan:
    if path.stat().st_size == 0:
        raise ValueError(f"{path}: an empty file (0 bytes), not a .npy array; save the volume "
                         f"again with numpy.save")
    try:
        data = np.load(path, mmap_mode="r", allow_pickle=False)
    except (ValueError, EOFError, OSError) as exc:
        raise ValueError(f"{path}: not a readable .npy file ({exc})") from None
    return Scan(data, source={"format": "npy"})


NRRD_SPACES = {"left-posterior-superior": "LPS", "lps": "LPS",
               "right-anterior-superior": "RAS", "ras": "RAS"}


def read_nrrd(path: Path) -> Scan:
    """Spacing and orientation from `space directions` (rows: the index axes' world steps)
    and `space origin`; `spacings` alone gives an unoriented grid."""
    import nrrd

    try:
        data, header = nrrd.read(str(path), index_order="C")
    except Exception as exc:  # noqa: BLE001 - pynrrd raises several kinds for bad headers
        raise ValueError(f"{path}: cannot read NRRD ({exc})") from None
    data = _check_3d(data, path)
    origin = tuple(float(v) for v in header.get("space origin", (0.0, 0.0, 0.0)))
    source = {"format": "nrrd"}
    if "space directions" in header:
        dirs = np.asarray(header["space directions"], dtype=float)
        steps = dirs[~np.all(np.isnan(dirs), axis=1)] if dirs.ndim == 2 else dirs  # 'none' axes
        direction, spacing = split_steps(steps.T, f"{path}: space directions")
        space = NRRD_SPACES.get(str(header.get("space", "")).lower(), "unknown")
        return oriented_scan(data, spacing, origin, direction, space, path, source)
    spacing = (1.0, 1.0, 1.0)
    if "spacings" in header:
        spacing = tuple(float(s) for s in header["spacings"])
    return Scan(data, spacing, origin, source)


def read_nifti(path: Path) -> Scan:
    """The sform where its code is set, else the qform where its code is set (both in RAS);
    with neither, the voxel sizes alone and no orientation."""
    import nibabel as nib

    try:
        img = nib.load(str(path))
        data = np.asanyarray(img.dataobj)
        sform, scode = img.header.get_sform(coded=True)
        qform, qcode = img.header.get_qform(coded=True)
    except Exception as exc:  # noqa: BLE001
        raise ValueError(f"{path}: cannot read NIfTI ({exc})") from None
    # NIfTI indexes [i, j, k], i fastest; bcl's arrays are [k, j, i] (a view, no copy)
    data = np.transpose(_check_3d(data, path), (2, 1, 0))
    source = {"format": "nifti"}
    affine = sform if scode else qform if qcode else None
    if affine is None:
        zooms = img.header.get_zooms()[:3]
        return Scan(data, tuple(float(z) for z in zooms), source=source)
    source["affine"] = "sform" if scode else "qform"
    direction, spacing = split_steps(affine[:3, :3], f"{path}: {source['affine']}")
    return oriented_scan(data, spacing, affine[:3, 3], direction, "RAS", path, source)


def read_dicom(path: Path, series: str | None = None) -> Scan:
    """A folder holding one DICOM series (or `series`, a SeriesInstanceUID, of several) or
    one multi-frame file, placed in the patient (LPS) by its geometry (bcl/files/dicom.py);
    rescale slope and intercept applied."""
    from .dicom import read_series

    got = read_series(path, series)
    scan = oriented_scan(got.data, got.spacing, got.origin, got.direction, "LPS", path,
                         got.source)
    said = got.source.get("modality")
    scan.modality = {"CT": "ct", "MR": "mr"}.get(said, "other") if said else None
    return scan


def read_tiff(path: Path) -> Scan:
    """A multi-page TIFF or a folder of single-page TIFF slices (sorted by name)."""
    import tifffile

    files = [path]
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in (".tif", ".tiff"))
        if not files:
            raise ValueError(f"{path}: no .tif files in the folder")
    pages = []
    for f in files:
        try:
            pages.append(tifffile.imread(str(f)))
        except Exception as exc:  # noqa: BLE001 (tifffile's errors are ValueErrors and others)
            raise ValueError(f"{f}: cannot read it as TIFF ({exc}); is it a TIFF file, and "
                             f"complete?") from None
    try:
        data = np.stack(pages) if path.is_dir() else pages[0]
    except ValueError as exc:
        raise ValueError(f"{path}: the TIFF slices differ in shape ({exc})") from None
    return Scan(data, source={"format": "tiff"})


class _Leading:
    """A zarr array seen without its leading length-1 axes (an OME-Zarr image's time and
    channel), still read only where indexed, so out-of-core conversion reads it chunk by
    chunk."""

    def __init__(self, array: Any, lead: int) -> None:
        self.array, self.lead = array, lead
        self.shape, self.dtype = tuple(array.shape[lead:]), array.dtype
        self.ndim = len(self.shape)

    def __getitem__(self, index) -> np.ndarray:
        index = index if isinstance(index, tuple) else (index,)
        return np.asarray(self.array[(0,) * self.lead + index])

    def __array__(self, dtype=None, copy=None) -> np.ndarray:
        return self[...] if dtype is None else self[...].astype(dtype)


def is_zarr_group(path: Path) -> bool:
    """A zarr v3 (zarr.json) or v2 (.zgroup) group folder (whatever the metadata file is:
    `read_ome_zarr` refuses one that is not a regular JSON file)."""
    return path.is_dir() and any(os.path.lexists(path / name) for name in ("zarr.json",
                                                                          ".zgroup"))


def read_ome_zarr(path: Path) -> Scan:
    """An OME-Zarr (NGFF 0.4 or 0.5) image: its first, finest dataset, placed by its scale
    and translation (bcl/files/ngff.py says what is refused); length-1 time and channel
    axes are dropped."""
    import zarr

    from .ngff import placement

    try:        # before zarr reads any of it: a pipe or a deep nesting would hang or crash it
        check_zarr_metadata(path, "its metadata")
        group = zarr.open_group(str(path), mode="r")
        attrs = group.attrs.asdict()
    except Exception as exc:  # noqa: BLE001 - zarr raises many kinds for a broken group
        raise ValueError(f"{path}: cannot read the zarr group ({exc})") from None
    if "bcl" in attrs:
        raise ValueError(f"{path} is a BCC file already; bcl convert reads CC scans (open it "
                         f"with bcl.load, bcl render or bcl view)")
    where = placement(attrs, str(path))
    try:
        array = group[where.path]
        shape = tuple(array.shape)
    except Exception:  # noqa: BLE001
        raise ValueError(f"{path}: dataset {where.path!r} named by its multiscales metadata "
                         f"is missing or not an array") from None
    lead = len(where.extra_axes)
    if len(shape) != lead + 3:
        raise ValueError(f"{path}: array {where.path!r} has {len(shape)} axes but its metadata "
                         f"lists {lead + 3}")
    long = [f"{n!r} ({k})" for n, k in zip(where.extra_axes, shape) if k != 1]
    if long:
        raise ValueError(f"{path}: axis {', '.join(long)} is not a space axis and has more than "
                         f"one entry; bcl converts one 3D volume: write the time point or "
                         f"channel you want as its own image")
    return Scan(_Leading(array, lead), where.spacing, where.origin,
                {"format": "ome-zarr", "dataset": where.path}, unit=where.unit)


def _is_dicom_folder(path: Path) -> bool:
    for p in sorted(path.iterdir())[:20]:
        if p.is_file():
            with open(p, "rb") as fh:
                head = fh.read(132)
            if head[128:132] == b"DICM" or p.suffix.lower() == ".dcm":
                return True
    return False


def read_scan(
    path: str | os.PathLike,
    shape: tuple[int, int, int] | None = None,
    dtype: str | None = None,
    endian: str = "little",
    offset: int = 0,
    series: str | None = None,
) -> Scan:
    """Read any supported scan; the format is taken from the extension (a folder: an
    OME-Zarr image if it is a zarr group, else a DICOM series or TIFF slices). Unknown
    extensions are raw and need `shape` and `dtype`. `series` picks one SeriesInstanceUID of
    a DICOM folder holding several."""
    p = Path(path)
    if not p.exists():
        raise ValueError(f"no such input: {p}")
    name = p.name.lower()
    zarr_group = is_zarr_group(p)
    dicom = not zarr_group and (p.is_dir() and _is_dicom_folder(p) or
                                not p.is_dir() and name.endswith(".dcm"))
    if series is not None and not dicom:
        raise ValueError(f"{p}: --series (series=) picks a DICOM series, and this input is not "
                         f"DICOM")
    if zarr_group:
        scan = read_ome_zarr(p)
    elif dicom:
        scan = read_dicom(p, series)
    elif p.is_dir():
        scan = read_tiff(p)
    elif name.endswith((".nrrd", ".nhdr")):
        scan = read_nrrd(p)
    elif name.endswith((".nii", ".nii.gz")):
        scan = read_nifti(p)
    elif name.endswith((".tif", ".tiff")):
        scan = read_tiff(p)
    elif name.endswith(".npy"):
        scan = read_npy(p)
    elif name.endswith(".dat") and shape is None:
        scan = read_dat(p)
    else:
        scan = read_raw(p, shape, dtype, endian, offset)
    scan.data = _check_3d(scan.data, p)
    scan.source = {"path": str(p.resolve()), **scan.source}
    return scan

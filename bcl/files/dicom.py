"""DICOM series into one grid, placed by the patient geometry rather than by file names: the
files of one SeriesInstanceUID, ordered along the slice normal (the cross product of
ImageOrientationPatient's row and column cosines) by ImagePositionPatient, the spacing along
the normal taken from those positions and checked uniform. A damaged file is an error naming
it, never a slice silently left out.
"""
from __future__ import annotations

import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np

GAP_TOLERANCE = 0.01     # a slice gap may differ from the median gap by this fraction
AXIS_TOLERANCE = 1e-4    # row and column cosines: unit length and orthogonal to this


class Series(NamedTuple):
    """Pixels [k, j, i] (rescaled, float32) and the geometry orientation.orient takes."""

    data: np.ndarray
    spacing: tuple[float, float, float]      # along the row, the column and the normal
    origin: tuple[float, float, float]       # ImagePositionPatient of the first slice
    direction: np.ndarray                    # columns: row cosine, column cosine, normal
    source: dict


def _brief(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 160 else text[:157] + "..."


def _looks_dicom(f: Path) -> bool:
    with open(f, "rb") as fh:
        return fh.read(132)[128:132] == b"DICM" or f.suffix.lower() == ".dcm"


def _read(f: Path, alone: bool):
    """The dataset of file `f` if it holds an image; None for a file to pass over in a folder
    (not DICOM, or DICOM without an image such as a DICOMDIR). A file that claims to be
    DICOM but cannot be read, or an image file without its pixels (truncated), is an error."""
    import pydicom

    try:
        with warnings.catch_warnings():     # pydicom warns about damage it reads past
            warnings.simplefilter("ignore")
            ds = pydicom.dcmread(str(f))
    except Exception as exc:  # noqa: BLE001 - pydicom raises many kinds for damaged files
        if alone or _looks_dicom(f):
            raise ValueError(f"{f}: not a readable DICOM file ({_brief(exc)})") from None
        return None
    if "PixelData" in ds:
        return ds
    sop = getattr(getattr(ds, "file_meta", None), "MediaStorageSOPClassUID", None)
    sop = sop or getattr(ds, "SOPClassUID", None)
    kind = getattr(sop, "name", "") if sop is not None else ""
    if alone or len(ds) == 0 or "Image Storage" in kind:
        raise ValueError(f"{f}: a DICOM {kind or 'file'} without pixel data; it is truncated or "
                         f"damaged (remove it, or copy it again from the scanner)")
    return None


def _pick(path: Path, images: list, series: str | None) -> list:
    """The (file, dataset) pairs of one series: `series` if given, else the only one."""
    groups: dict[str, list] = {}
    for f, ds in images:
        groups.setdefault(str(getattr(ds, "SeriesInstanceUID", "")), []).append((f, ds))

    def listing() -> str:
        return "; ".join(f"{uid or '(no SeriesInstanceUID)'} ({len(g)} "
                         f"{'file' if len(g) == 1 else 'files'})" for uid, g in groups.items())

    if series is not None:
        if series not in groups:
            raise ValueError(f"{path}: no series {series!r} here; the series are: {listing()}")
        return groups[series]
    if len(groups) > 1:
        raise ValueError(f"{path} holds {len(groups)} DICOM series: {listing()}; pick one with "
                         f"--series UID (series= in Python)")
    return next(iter(groups.values()))


def _find(ds, keyword: str, frame: int | None = None):
    """`keyword` of the dataset, else of its per-frame (`frame`) or shared functional groups
    (enhanced multi-frame images keep the geometry there); None if absent."""
    if keyword in ds:
        return ds[keyword].value
    groups = []
    if frame is not None and "PerFrameFunctionalGroupsSequence" in ds:
        groups.append(ds.PerFrameFunctionalGroupsSequence[frame])
    if "SharedFunctionalGroupsSequence" in ds:
        groups.append(ds.SharedFunctionalGroupsSequence[0])
    for group in groups:
        for elem in group:
            if elem.VR == "SQ":
                for item in elem.value:
                    if keyword in item:
                        return item[keyword].value
    return None


def _needed(ds, keyword: str, tag: str, name: str, frame: int | None = None,
            count: int = 3) -> np.ndarray:
    value = _find(ds, keyword, frame)
    try:
        v = np.asarray([float(x) for x in value], dtype=np.float64)
    except (TypeError, ValueError):
        v = np.zeros(0)
    if v.shape != (count,) or not np.all(np.isfinite(v)):
        got = "has none" if value is None else f"has {value!r}"
        raise ValueError(f"{name}: needs {keyword} {tag} ({count} numbers) to place the image "
                         f"in the patient, and {got}; bcl cannot place this series")
    return v


def _pixels(ds, name: str) -> np.ndarray:
    """Rescaled pixels [row, column] or [frame, row, column], float32; a decoding failure is
    one ValueError naming the file."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            px = ds.pixel_array.astype(np.float32)
    except Exception as exc:  # noqa: BLE001 - missing Rows, corrupt JPEG, short data, ...
        raise ValueError(f"{name}: cannot decode its pixel data ({_brief(exc)})") from None
    slope = float(getattr(ds, "RescaleSlope", 1.0))
    intercept = float(getattr(ds, "RescaleIntercept", 0.0))
    return px * slope + intercept


def _axes(ds, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(row cosine, column cosine) of ImageOrientationPatient, checked unit and orthogonal."""
    iop = _needed(ds, "ImageOrientationPatient", "(0020,0037)", name, 0, count=6)
    row, col = iop[:3], iop[3:]
    if (abs(np.linalg.norm(row) - 1) > AXIS_TOLERANCE or abs(np.linalg.norm(col) - 1)
            > AXIS_TOLERANCE or abs(float(row @ col)) > AXIS_TOLERANCE):
        raise ValueError(f"{name}: ImageOrientationPatient {iop.tolist()} is not two orthogonal "
                         f"unit vectors; the file is damaged")
    return row, col


def _order(names: list[str], positions: np.ndarray, normal: np.ndarray, path: Path):
    """(order, spacing along the normal) of images at `positions`; the images must lie at
    equal gaps on one line along the normal (no gantry tilt)."""
    dist = positions @ normal
    order = np.argsort(dist, kind="stable")
    dist = dist[order]
    gaps = np.diff(dist)
    step = float(np.median(gaps))
    for n, gap in enumerate(gaps):
        if gap <= AXIS_TOLERANCE * max(step, 1.0):
            a, b = names[order[n]], names[order[n + 1]]
            raise ValueError(f"{path}: {a} and {b} are at the same position along the slice "
                             f"normal ({dist[n]:.6g} mm); remove the duplicate")
    for n, gap in enumerate(gaps):
        if abs(gap - step) > GAP_TOLERANCE * step:
            raise ValueError(f"{path}: slice {names[order[n + 1]]} is {gap:.6g} mm from the "
                             f"previous one ({names[order[n]]}), expected {step:.6g} mm (the "
                             f"median gap): a missing or extra slice? bcl needs equal gaps")
    offset = positions[order] - positions[order[0]]
    drift = np.linalg.norm(offset - np.outer(dist - dist[0], normal), axis=1)
    worst = int(np.argmax(drift))
    if drift[worst] > GAP_TOLERANCE * step:
        raise ValueError(f"{path}: slice {names[order[worst]]} is shifted {drift[worst]:.4g} mm "
                         f"sideways from the line along the slice normal (gantry tilt?): the "
                         f"volume is oblique and bcl does not resample oblique volumes")
    return order, step


def _geometry(images: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(row cosine, column cosine, PixelSpacing) of the first image, which every other image
    of the series must share."""
    first_file, first = images[0]
    row, col = _axes(first, str(first_file))
    pixel = _needed(first, "PixelSpacing", "(0028,0030)", str(first_file), 0, count=2)
    for f, ds in images[1:]:
        other = np.concatenate(_axes(ds, str(f)))
        if np.abs(other - np.concatenate([row, col])).max() > AXIS_TOLERANCE:
            raise ValueError(f"{f}: its ImageOrientationPatient {other.tolist()} differs from "
                             f"{first_file.name}'s; the series is not one volume")
        step = _needed(ds, "PixelSpacing", "(0028,0030)", str(f), 0, count=2)
        if np.abs(step - pixel).max() > GAP_TOLERANCE * pixel.min():
            raise ValueError(f"{f}: its PixelSpacing {step.tolist()} differs from "
                             f"{first_file.name}'s {pixel.tolist()}; the series is not one volume")
    return row, col, pixel


def read_series(path: Path, series: str | None = None) -> Series:
    """A folder of single-frame images or one multi-frame file; `series` picks a
    SeriesInstanceUID where a folder holds several."""
    alone = not path.is_dir()
    files = [path] if alone else sorted(p for p in path.iterdir() if p.is_file())
    images = [(f, ds) for f in files if (ds := _read(f, alone)) is not None]
    if not images:
        raise ValueError(f"{path}: no DICOM images found")
    images = _pick(path, images, series)
    first_file, first = images[0]
    frames = int(getattr(first, "NumberOfFrames", 1) or 1)
    if len(images) > 1 and any(int(getattr(ds, "NumberOfFrames", 1) or 1) > 1
                               for _, ds in images):
        raise ValueError(f"{path}: a series of multi-frame files; bcl reads one multi-frame "
                         f"file or a folder of single-frame slices")
    if len(images) == 1 and frames == 1:
        raise ValueError(f"{path}: one single-frame DICOM image is 2D; give the folder of "
                         f"the series")
    row, col, pixel = _geometry(images)
    normal = np.cross(row, col)
    if frames > 1:
        names = [f"{first_file} frame {n + 1}" for n in range(frames)]
        positions = _frame_positions(first, str(first_file), frames, normal)
    else:
        names = [str(f) for f, _ in images]
        positions = np.asarray([_needed(ds, "ImagePositionPatient", "(0020,0032)", str(f))
                                for f, ds in images])
    order, step = _order(names, positions, normal, path)
    if frames > 1:
        data = _pixels(first, str(first_file))[order]
    else:
        planes = [_pixels(images[n][1], names[n]) for n in order]
        shapes = {p.shape for p in planes}
        if len(shapes) > 1:
            raise ValueError(f"{path}: the images differ in size ({sorted(shapes)}); the series "
                             f"is not one volume")
        data = np.stack(planes)
    source = {"format": "dicom", "slices": len(order),
              "series": str(getattr(first, "SeriesInstanceUID", "")),
              "modality": str(getattr(first, "Modality", ""))}
    direction = np.stack([row, col, normal], axis=1)
    # PixelSpacing is (between rows, between columns): the column step runs along the row
    return Series(np.ascontiguousarray(data, dtype=np.float32),
                  (float(pixel[1]), float(pixel[0]), step),
                  tuple(float(v) for v in positions[order[0]]), direction, source)


def _frame_positions(ds, name: str, frames: int, normal: np.ndarray) -> np.ndarray:
    """Each frame's ImagePositionPatient (per-frame functional groups), or, for a legacy
    multi-frame image with one position, frames SpacingBetweenSlices (else SliceThickness)
    apart along the normal."""
    if "PerFrameFunctionalGroupsSequence" in ds:
        return np.asarray([_needed(ds, "ImagePositionPatient", "(0020,0032)",
                                   f"{name} frame {n + 1}", n) for n in range(frames)])
    start = _needed(ds, "ImagePositionPatient", "(0020,0032)", name)
    gap = _find(ds, "SpacingBetweenSlices") or _find(ds, "SliceThickness")
    if gap is None or not float(gap) > 0:
        raise ValueError(f"{name}: a multi-frame image without per-frame positions needs "
                         f"SpacingBetweenSlices or SliceThickness to place its frames")
    return start + np.outer(np.arange(frames) * float(gap), normal)

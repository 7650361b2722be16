"""DICOM files for the reader tests, written with pydicom: single-frame slices with a chosen
position, orientation and series, and one multi-frame file."""
from pathlib import Path

import numpy as np

ROW_MAJOR = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0)   # ImageOrientationPatient: rows along +x, columns +y


def dicom_image(pixels, position=(0.0, 0.0, 0.0), orientation=ROW_MAJOR,
                pixel_spacing=(1.0, 1.0), thickness=1.0, series_uid: str | None = None,
                slope=2.0, intercept=-1024.0):
    """A CT image (uint16 pixels [row, column], or [frame, row, column] for a multi-frame
    image) with the given geometry; `pixel_spacing` is DICOM's (row, column) order. Geometry
    attributes given as None are left out."""
    from pydicom.dataset import Dataset, FileMetaDataset
    from pydicom.uid import CTImageStorage, ExplicitVRLittleEndian, generate_uid

    pixels = np.ascontiguousarray(pixels, dtype=np.uint16)
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = CTImageStorage
    meta.MediaStorageSOPInstanceUID = generate_uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = Dataset()
    ds.file_meta = meta
    ds.SOPClassUID, ds.SOPInstanceUID = CTImageStorage, meta.MediaStorageSOPInstanceUID
    ds.Modality = "CT"
    if series_uid is not None:
        ds.SeriesInstanceUID = series_uid
    ds.Rows, ds.Columns = pixels.shape[-2:]
    ds.BitsAllocated, ds.BitsStored, ds.HighBit = 16, 16, 15
    ds.PixelRepresentation, ds.SamplesPerPixel = 0, 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.PixelSpacing = list(pixel_spacing)
    ds.SliceThickness = thickness
    if orientation is not None:
        ds.ImageOrientationPatient = list(orientation)
    if position is not None:
        ds.ImagePositionPatient = [float(v) for v in position]
    ds.RescaleSlope, ds.RescaleIntercept = slope, intercept
    if pixels.ndim == 3:
        ds.NumberOfFrames = pixels.shape[0]
    ds.PixelData = pixels.tobytes()
    return ds


def save(ds, path: Path) -> Path:
    ds.save_as(path, enforce_file_format=True)
    return path


SERIES = "1.2.826.0.1.3680043.1"


def write_series(folder: Path, slices, positions, names=None, series_uid=SERIES,
                 **geometry) -> Path:
    """One file per slice in `folder` (made if needed): slices[n] at positions[n], named
    names[n] (default img{n}.dcm); `geometry` goes to `dicom_image`."""
    folder.mkdir(exist_ok=True)
    names = names or [f"img{n}.dcm" for n in range(len(slices))]
    for pixels, pos, name in zip(slices, positions, names):
        save(dicom_image(pixels, pos, series_uid=series_uid, **geometry), folder / name)
    return folder


def write_dicom_slices(folder: Path, data, spacing, slope=2.0, intercept=-1024.0,
                       multiframe=False) -> Path:
    """`data` [z, y, x] with `spacing` (x, y, z) as a series whose files are not in slice
    order, or as one multi-frame file."""
    geometry = dict(pixel_spacing=(spacing[1], spacing[0]), thickness=spacing[2], slope=slope,
                    intercept=intercept)
    if multiframe:
        folder.mkdir()
        return save(dicom_image(data, (0.0, 0.0, 0.0), **geometry), folder / "multi.dcm")
    order = [3, 0, 4, 1, 2]                       # files not in slice order
    return write_series(folder, [data[k] for k in order],
                        [(0.0, 0.0, k * spacing[2]) for k in order], **geometry)

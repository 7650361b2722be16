"""DICOM series and geometry (issue 13, items 5 and 11): slices grouped by series, ordered and
placed along the slice normal whatever the file names, spacing from the positions (checked
uniform), ImageOrientationPatient applied; damaged files named in one line."""
import re
from pathlib import Path

import numpy as np
import pytest

from bcl.conversion.pipeline import convert
from bcl.files.readers import read_scan
from support.cli import one_line, run_bcl
from support.dicom import SERIES, dicom_image, save, write_series

RNG = np.random.default_rng(7)
SLICES = RNG.integers(0, 3000, size=(5, 4, 6)).astype(np.uint16)   # [n, row, column]
HU = SLICES * 2.0 - 1024.0                                          # the rescaled values


def reversed_names(folder: Path) -> Path:
    """IM0 .. IM4 with IM0 at z = 40 and IM4 at z = 0 (the issue's case), no extension."""
    return write_series(folder, SLICES, [(1.0, 2.0, 40.0 - 10 * n) for n in range(5)],
                        names=[f"IM{n}" for n in range(5)])


def test_origin_and_order_come_from_positions_not_names(tmp_path):
    scan = read_scan(reversed_names(tmp_path / "d"))
    assert scan.origin == pytest.approx((1.0, 2.0, 0.0))
    assert scan.spacing == pytest.approx((1.0, 1.0, 10.0))
    for k in range(5):                  # z = 10 k is file IM(4 - k)
        np.testing.assert_array_equal(np.asarray(scan.data)[k], HU[4 - k])
    assert scan.space == "LPS" and scan.direction == ((1, 0, 0), (0, 1, 0), (0, 0, 1))


def test_orientation_patient_flips_rows_and_columns(tmp_path):
    """Rows along -x and columns along -y (normal +z): x and y reversed, the origin at the
    last column and row of the first slice."""
    folder = write_series(tmp_path / "d", SLICES, [(50.0, 60.0, 2.0 * n) for n in range(5)],
                          orientation=(-1, 0, 0, 0, -1, 0), pixel_spacing=(0.7, 0.4))
    scan = read_scan(folder)
    want = np.empty((5, 4, 6), np.float32)
    for k in range(5):
        for j in range(4):
            for i in range(6):          # pixel (row j, column i) at x = 50 - 0.4 i, y = 60 - 0.7 j
                want[k, 3 - j, 5 - i] = HU[k, j, i]
    np.testing.assert_array_equal(np.asarray(scan.data), want)
    assert scan.origin == pytest.approx((50.0 - 0.4 * 5, 60.0 - 0.7 * 3, 0.0))
    assert scan.spacing == pytest.approx((0.4, 0.7, 2.0))
    assert scan.direction == ((-1, 0, 0), (0, -1, 0), (0, 0, 1))


def test_sagittal_series_is_permuted_onto_the_world_axes(tmp_path):
    """Rows along +y, columns along -z, slices along +x (normal = y x -z = -x, so the slices
    are written at decreasing x)."""
    folder = write_series(tmp_path / "d", SLICES, [(-3.0 * n, 0.0, 0.0) for n in range(5)],
                          orientation=(0, 1, 0, 0, 0, -1))
    scan = read_scan(folder)
    want = np.empty((4, 6, 5), np.float32)     # z from rows, y from columns, x from slices
    for n in range(5):                          # slice n at x = -3 n
        for j in range(4):                      # row j at z = -j
            for i in range(6):                  # column i at y = i
                want[3 - j, i, 4 - n] = HU[n, j, i]
    np.testing.assert_array_equal(np.asarray(scan.data), want)
    assert scan.origin == pytest.approx((-12.0, 0.0, -3.0))
    assert scan.spacing == pytest.approx((3.0, 1.0, 1.0))


def two_series(folder: Path) -> Path:
    write_series(folder, SLICES[:3], [(0, 0, 2.0 * n) for n in range(3)], series_uid="1.2.3")
    write_series(folder, SLICES[3:], [(0, 0, 5.0 * n) for n in range(2)], series_uid="1.2.4",
                 names=["other0.dcm", "other1.dcm"])
    return folder


def test_two_series_are_refused_with_a_listing_and_one_can_be_picked(tmp_path):
    folder = two_series(tmp_path / "d")
    with pytest.raises(ValueError, match=r"2 DICOM series: 1\.2\.3 \(3 files\); 1\.2\.4 "
                                         r"\(2 files\); pick one with --series UID"):
        read_scan(folder)
    first = read_scan(folder, series="1.2.3")
    np.testing.assert_array_equal(np.asarray(first.data), HU[:3])
    second = read_scan(folder, series="1.2.4")
    np.testing.assert_array_equal(np.asarray(second.data), HU[3:])
    assert second.spacing[2] == pytest.approx(5.0) and second.source["series"] == "1.2.4"
    with pytest.raises(ValueError, match="no series '9.9'"):
        read_scan(folder, series="9.9")


def test_series_option_of_bcl_convert(tmp_path):
    folder = two_series(tmp_path / "d")
    run = run_bcl("convert", str(folder), str(tmp_path / "o.bcc.zarr"))
    assert run.returncode == 2
    one_line(run.stderr, "1.2.3 (3 files); 1.2.4 (2 files)")
    run = run_bcl("convert", str(folder), str(tmp_path / "o.bcc.zarr"), "--series", "1.2.4")
    assert run.returncode == 0, run.stderr
    import bcl
    np.testing.assert_array_equal(bcl.load(tmp_path / "o.bcc.zarr").a, HU[3:])
    np.save(tmp_path / "v.npy", HU)
    with pytest.raises(ValueError, match="not DICOM"):
        convert(tmp_path / "v.npy", tmp_path / "n.bcc.zarr", series="1.2.3")


def test_unequal_gaps_name_the_slice(tmp_path):
    folder = write_series(tmp_path / "d", SLICES, [(0, 0, z) for z in (0, 2, 4, 7, 9)],
                          names=[f"s{n}.dcm" for n in range(5)])
    with pytest.raises(ValueError, match=r"s3\.dcm is 3 mm from the previous one \(.*s2\.dcm\), "
                                         r"expected 2 mm"):
        read_scan(folder)


def test_duplicate_and_sheared_slices_are_refused(tmp_path):
    dup = write_series(tmp_path / "dup", SLICES[:3], [(0, 0, 0), (0, 0, 1), (0, 0, 1)])
    with pytest.raises(ValueError, match="same position"):
        read_scan(dup)
    tilt = write_series(tmp_path / "tilt", SLICES[:3], [(0, 0.5 * n, n) for n in range(3)])
    with pytest.raises(ValueError, match="gantry tilt.*oblique"):
        read_scan(tilt)


def test_slices_of_different_geometry_are_refused(tmp_path):
    folder = write_series(tmp_path / "d", SLICES[:2], [(0, 0, 0), (0, 0, 1)])
    write_series(folder, SLICES[2:3], [(0, 0, 2)], names=["odd.dcm"], pixel_spacing=(2, 2))
    with pytest.raises(ValueError, match=r"odd\.dcm: its PixelSpacing \[2\.0, 2\.0\] differs"):
        read_scan(folder)
    write_series(folder, SLICES[2:3], [(0, 0, 2)], names=["odd.dcm"], orientation=(0, 1, 0,
                                                                                  1, 0, 0))
    with pytest.raises(ValueError, match=r"odd\.dcm: its ImageOrientationPatient"):
        read_scan(folder)


def test_oblique_orientation_is_refused(tmp_path):
    c, s = np.cos(0.3), np.sin(0.3)
    folder = write_series(tmp_path / "d", SLICES[:3], [(0, 0, n) for n in range(3)],
                          orientation=(c, s, 0, -s, c, 0))
    with pytest.raises(ValueError, match="oblique; bcl does not resample"):
        read_scan(folder)


@pytest.mark.parametrize("missing, words", [("position", "ImagePositionPatient (0020,0032)"),
                                            ("orientation", "ImageOrientationPatient")])
def test_missing_geometry_is_a_clear_error(missing, words, tmp_path):
    positions = [None if missing == "position" else (0, 0, n) for n in range(3)]
    extra = {"orientation": None} if missing == "orientation" else {}
    folder = write_series(tmp_path / "d", SLICES[:3], positions, **extra)
    with pytest.raises(ValueError, match=re.escape(words)):
        read_scan(folder)


def jpeg_garbage(folder: Path) -> list[str]:
    """A series whose middle slice claims JPEG pixel data that is garbage."""
    import pydicom
    from pydicom.encaps import encapsulate
    from pydicom.uid import JPEGBaseline8Bit

    write_series(folder, SLICES[:3], [(0, 0, n) for n in range(3)])
    ds = pydicom.dcmread(folder / "img1.dcm")
    ds.file_meta.TransferSyntaxUID = JPEGBaseline8Bit
    ds.BitsAllocated, ds.BitsStored, ds.HighBit = 8, 8, 7
    ds.PixelData = encapsulate([b"\xff\xd8 not a jpeg " * 4])
    ds.save_as(folder / "img1.dcm")
    return [str(folder)]


def no_rows(folder: Path) -> list[str]:
    write_series(folder, SLICES[:3], [(0, 0, n) for n in range(3)])
    import pydicom
    ds = pydicom.dcmread(folder / "img1.dcm")
    del ds.Rows
    ds.save_as(folder / "img1.dcm")
    return [str(folder)]


def truncated(folder: Path) -> list[str]:
    """The middle file cut short: pydicom reads what is there without complaint."""
    write_series(folder, SLICES[:3], [(0, 0, n) for n in range(3)])
    data = (folder / "img1.dcm").read_bytes()
    (folder / "img1.dcm").write_bytes(data[:len(data) // 2])
    return [str(folder)]


def garbage_file(folder: Path) -> list[str]:
    folder.mkdir()
    (folder / "x.dcm").write_bytes(b"not DICOM at all" * 8)
    return [str(folder / "x.dcm")]


def garbage_after_preamble(folder: Path) -> list[str]:
    folder.mkdir()
    (folder / "x.dcm").write_bytes(b"\0" * 128 + b"DICM" + b"\xff" * 50)
    return [str(folder / "x.dcm")]


def empty_npy(folder: Path) -> list[str]:
    folder.mkdir()
    (folder / "v.npy").write_bytes(b"")
    return [str(folder / "v.npy")]


def header_only_npy(folder: Path) -> list[str]:
    folder.mkdir()
    np.save(folder / "full.npy", np.zeros((3, 3, 3), np.float32))
    (folder / "v.npy").write_bytes((folder / "full.npy").read_bytes()[:128])
    return [str(folder / "v.npy")]


def zero_size_npy(folder: Path) -> list[str]:
    folder.mkdir()
    np.save(folder / "v.npy", np.zeros((0, 4, 4), np.float32))
    return [str(folder / "v.npy")]


DAMAGED = [
    (jpeg_garbage, "img1.dcm: cannot decode its pixel data"),
    (no_rows, "img1.dcm: cannot decode its pixel data"),
    (truncated, "img1.dcm: a DICOM CT Image Storage without pixel data"),
    (garbage_file, "x.dcm: not a readable DICOM file"),
    (garbage_after_preamble, "x.dcm: a DICOM file without pixel data"),
    (empty_npy, "v.npy: an empty file (0 bytes)"),
    (header_only_npy, "v.npy: not a readable .npy file"),
    (zero_size_npy, "zero-length axis"),
]


@pytest.mark.parametrize("make, words", DAMAGED, ids=[d[0].__name__ for d in DAMAGED])
def test_damaged_inputs_are_one_line_through_bcl_convert(make, words, tmp_path):
    args = make(tmp_path / "in")
    run = run_bcl("convert", *args, str(tmp_path / "o.bcc.zarr"))
    assert run.returncode == 2, run.stderr
    one_line(run.stderr, words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]


def test_multiframe_with_per_frame_positions_is_ordered(tmp_path):
    """An enhanced multi-frame image: per-frame positions (here in reverse) decide the order."""
    from pydicom.dataset import Dataset
    from pydicom.sequence import Sequence

    ds = dicom_image(SLICES, position=None, series_uid=SERIES)
    frames = []
    for n in range(5):
        pos, group = Dataset(), Dataset()
        pos.ImagePositionPatient = [0.0, 0.0, 4.0 * (4 - n)]
        group.PlanePositionSequence = Sequence([pos])
        frames.append(group)
    ds.PerFrameFunctionalGroupsSequence = Sequence(frames)
    scan = read_scan(save(ds, tmp_path / "multi.dcm"))
    np.testing.assert_array_equal(np.asarray(scan.data), HU[::-1])
    assert scan.origin == pytest.approx((0, 0, 0)) and scan.spacing[2] == pytest.approx(4.0)

"""Orientation (issue 13, item 6): NRRD space directions and NIfTI sform/qform that flip or
permute the axes are applied exactly (data reordered so spacing is positive, origin at the new
first sample), recorded in the BCC file as `space` and `direction`; oblique scans refused.

Every expected array is built here with plain numpy indexing, sample by sample from the file's
own placement formula, not with bcl's orientation code."""
import json

import numpy as np
import pytest

import bcl
from bcl.conversion.pipeline import convert
from bcl.files.readers import read_scan
from support.cli import one_line, run_bcl

RNG = np.random.default_rng(5)
FILE = RNG.integers(0, 1000, size=(4, 5, 6)).astype(np.float32)  # [k, j, i] as stored


def world_grid(data, steps, origin):
    """{world point: value} of every sample of `data` [k, j, i], where index axis c steps
    by steps[c] (a world vector): the file's own placement, written out."""
    nk, nj, ni = data.shape
    return {tuple(np.round(origin + i * steps[0] + j * steps[1] + k * steps[2], 6)):
            data[k, j, i] for k in range(nk) for j in range(nj) for i in range(ni)}


def expected_volume(data, steps, origin):
    """(volume [z, y, x], spacing, origin) on the world axes, gathered point by point."""
    points = world_grid(data, steps, np.asarray(origin, float))
    coords = [sorted({p[a] for p in points}) for a in range(3)]   # x, y, z values
    out = np.empty([len(c) for c in coords[::-1]], dtype=np.float32)
    for (x, y, z), v in points.items():
        out[coords[2].index(z), coords[1].index(y), coords[0].index(x)] = v
    spacing = tuple(float(c[1] - c[0]) for c in coords)
    return out, spacing, tuple(float(c[0]) for c in coords)


def write_nrrd(path, steps, origin, space="left-posterior-superior"):
    import nrrd

    header = {"space directions": np.asarray(steps, float), "space origin": np.asarray(origin)}
    if space:
        header["space"] = space
    nrrd.write(str(path), FILE, header, index_order="C")
    return path


def assert_scan(scan, steps, origin):
    want, spacing, start = expected_volume(FILE, np.asarray(steps, float), origin)
    np.testing.assert_array_equal(np.asarray(scan.data), want)
    np.testing.assert_allclose(scan.spacing, spacing, rtol=1e-6)   # NIfTI stores float32
    np.testing.assert_allclose(scan.origin, start, atol=1e-5)


FLIPS = [(-0.5, 0, 0), (0, 0.7, 0), (0, 0, -2.0)]      # rows: index axes i, j, k
PERMUTED = [(0, 0.7, 0), (0, 0, -2.0), (0.5, 0, 0)]    # i along +y, j along -z, k along +x


def test_nrrd_negative_space_directions_flip_the_data(tmp_path):
    origin = (10.0, 20.0, 30.0)
    scan = read_scan(write_nrrd(tmp_path / "v.nrrd", FLIPS, origin))
    assert_scan(scan, FLIPS, origin)
    # the same, by hand: x and z reversed; the first sample is the file's last along i and k
    np.testing.assert_array_equal(np.asarray(scan.data), FILE[::-1, :, ::-1])
    assert scan.origin == pytest.approx((10 - 0.5 * 5, 20.0, 30 - 2.0 * 3))
    assert scan.spacing == pytest.approx((0.5, 0.7, 2.0))
    assert scan.space == "LPS"
    assert scan.direction == ((-1, 0, 0), (0, 1, 0), (0, 0, -1))


def test_nrrd_permuted_directions_transpose_the_data(tmp_path):
    origin = (-3.0, 4.0, 5.0)
    scan = read_scan(write_nrrd(tmp_path / "v.nrrd", PERMUTED, origin, space="RAS"))
    assert_scan(scan, PERMUTED, origin)
    assert np.asarray(scan.data).shape == (5, 6, 4)   # z from j, y from i, x from k
    assert scan.spacing == pytest.approx((0.5, 0.7, 2.0)) and scan.space == "RAS"
    assert scan.direction == ((0, 0, 1), (1, 0, 0), (0, -1, 0))


def test_nrrd_without_a_known_space_and_nearly_aligned_directions(tmp_path):
    steps = [(0.5, 1e-6, 0), (0, -0.7, 0), (0, 0, 2.0)]   # 2e-6 off-axis: taken as aligned
    scan = read_scan(write_nrrd(tmp_path / "v.nrrd", steps, (0, 0, 0), space=None))
    assert scan.space == "unknown"
    np.testing.assert_array_equal(np.asarray(scan.data), FILE[:, ::-1, :])
    assert scan.origin == pytest.approx((0, -0.7 * 4, 0))


def write_nifti(path, sform=None, qform=None):
    import nibabel as nib

    img = nib.Nifti1Image(np.transpose(FILE, (2, 1, 0)), None)   # nibabel indexes [i, j, k]
    if sform is not None:
        img.set_sform(sform, code=1)
    if qform is not None:
        img.set_qform(qform, code=1)
    nib.save(img, str(path))
    return path


def affine(steps, origin):
    m = np.eye(4)
    m[:3, :3] = np.asarray(steps, float).T    # columns: the world steps of i, j, k
    m[:3, 3] = origin
    return m


@pytest.mark.parametrize("which", ["sform", "qform", "sform over qform"])
def test_nifti_flipping_affine(which, tmp_path):
    steps, origin = [(-0.8, 0, 0), (0, 0.9, 0), (0, 0, 1.5)], (7.0, -8.0, 9.0)
    other = affine([(1, 0, 0), (0, 1, 0), (0, 0, 1)], (0, 0, 0))
    kw = {"sform": {"sform": affine(steps, origin)},
          "qform": {"qform": affine(steps, origin)},
          "sform over qform": {"sform": affine(steps, origin), "qform": other}}[which]
    scan = read_scan(write_nifti(tmp_path / "v.nii", **kw))
    assert_scan(scan, steps, origin)
    np.testing.assert_array_equal(np.asarray(scan.data), FILE[:, :, ::-1])
    assert scan.origin == pytest.approx((7.0 - 0.8 * 5, -8.0, 9.0))
    assert scan.space == "RAS" and scan.direction[0][0] == pytest.approx(-1)


def test_nifti_memory_mapped_input_stays_a_view(tmp_path):
    steps = [(-0.8, 0, 0), (0, 0.9, 0), (0, 0, 1.5)]
    scan = read_scan(write_nifti(tmp_path / "v.nii", sform=affine(steps, (0, 0, 0))))
    base = scan.data
    while getattr(base, "base", None) is not None and not isinstance(base, np.memmap):
        base = base.base
    assert isinstance(base, np.memmap)


OBLIQUE = [(np.cos(0.5), np.sin(0.5), 0), (-np.sin(0.5), np.cos(0.5), 0), (0, 0, 1)]


def test_oblique_volumes_are_refused(tmp_path):
    with pytest.raises(ValueError, match="oblique.*does not resample"):
        read_scan(write_nrrd(tmp_path / "v.nrrd", OBLIQUE, (0, 0, 0)))
    with pytest.raises(ValueError, match=r"direction matrix \[\[0.877583, -0.479426, 0\]"):
        read_scan(write_nifti(tmp_path / "v.nii", sform=affine(OBLIQUE, (0, 0, 0))))
    run = run_bcl("convert", str(tmp_path / "v.nrrd"), str(tmp_path / "o.bcc.zarr"))
    assert run.returncode == 2
    one_line(run.stderr, "bcl does not resample oblique volumes")
    assert not (tmp_path / "o.bcc.zarr").exists()


@pytest.mark.parametrize("out_of_core", [False, True])
def test_orientation_is_recorded_in_the_bcc_file(out_of_core, tmp_path):
    import zarr

    src = write_nrrd(tmp_path / "v.nrrd", PERMUTED, (-3.0, 4.0, 5.0))
    out = convert(src, tmp_path / "o.bcc.zarr", out_of_core=out_of_core, chunk=4)
    attrs = zarr.open_group(str(out), mode="r").attrs["bcl"]
    assert attrs["space"] == "LPS"
    assert attrs["direction"] == [[0, 0, 1], [1, 0, 0], [0, -1, 0]]
    vol = bcl.load(out)
    assert vol.space == "LPS" and vol.direction == ((0, 0, 1), (1, 0, 0), (0, -1, 0))
    want, spacing, start = expected_volume(FILE, np.asarray(PERMUTED, float), (-3.0, 4.0, 5.0))
    np.testing.assert_array_equal(vol.a, want)
    assert vol.origin == pytest.approx(start) and vol.spacing == pytest.approx(spacing)
    again = bcl.load(bcl.save(vol, tmp_path / "again.bcc.zarr"))
    assert again.space == "LPS" and again.direction == vol.direction


def test_unoriented_inputs_write_no_orientation(tmp_path):
    import zarr

    np.save(tmp_path / "v.npy", FILE)
    out = convert(tmp_path / "v.npy", tmp_path / "o.bcc.zarr")
    attrs = zarr.open_group(str(out), mode="r").attrs["bcl"]
    assert "space" not in attrs and "direction" not in attrs
    vol = bcl.load(out)
    assert vol.space is None and vol.direction is None


@pytest.mark.parametrize("key, value", [("space", "XYZ"), ("direction", [[1, 0], [0, 1]]),
                                        ("direction", [[1, 0, 0], [0, 1, 0], [0, 0, "z"]])])
def test_damaged_orientation_attributes_are_refused(key, value, tmp_path):
    path = bcl.save(bcl.CCVolume(FILE), tmp_path / "v.bcc.zarr")
    meta = json.loads((path / "zarr.json").read_text())
    meta["attributes"]["bcl"][key] = value
    (path / "zarr.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=f"damaged: {key}"):
        bcl.load(path)

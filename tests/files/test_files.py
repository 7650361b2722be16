"""Readers (round trips through each format's own library), the BCC file, the dask path and
`bcl convert`, bad input included."""
import hashlib
from pathlib import Path

import numpy as np
import pytest

import bcl
import bcl.cli
from bcl.conversion.pipeline import convert
from bcl.files.readers import read_scan
from support.dicom import write_dicom_slices

RNG = np.random.default_rng(11)
DATA = RNG.integers(0, 4000, size=(5, 6, 7)).astype(np.uint16)   # [z, y, x]
SPACING = (0.6, 0.7, 2.5)                                       # x, y, z


def digest(path: Path) -> str:
    h = hashlib.sha256()
    for p in sorted([path] if path.is_file() else path.rglob("*")):
        if p.is_file():
            h.update(p.read_bytes())
    return h.hexdigest()


def write(fmt: str, tmp: Path) -> Path:
    if fmt == "npy":
        np.save(tmp / "v.npy", DATA)
        return tmp / "v.npy"
    if fmt == "raw-big":
        DATA.astype(">u2").tofile(tmp / "v.raw")
        return tmp / "v.raw"
    if fmt == "dat":
        p = tmp / "v.dat"
        with open(p, "wb") as fh:
            np.array(DATA.shape[::-1], "<u2").tofile(fh)
            DATA.astype("<u2").tofile(fh)
        return p
    if fmt == "nrrd":
        import nrrd
        nrrd.write(str(tmp / "v.nrrd"), DATA, {"spacings": list(SPACING)}, index_order="C")
        return tmp / "v.nrrd"
    if fmt == "nifti":
        import nibabel as nib
        img = nib.Nifti1Image(np.transpose(DATA, (2, 1, 0)), np.diag([*SPACING, 1.0]))
        img.header.set_zooms(SPACING)
        nib.save(img, str(tmp / "v.nii.gz"))
        return tmp / "v.nii.gz"
    if fmt == "tiff":
        import tifffile
        tifffile.imwrite(str(tmp / "v.tif"), DATA)
        return tmp / "v.tif"
    if fmt == "tiff-folder":
        import tifffile
        (tmp / "slices").mkdir()
        for k in range(DATA.shape[0]):
            tifffile.imwrite(str(tmp / "slices" / f"s{k:03d}.tif"), DATA[k])
        return tmp / "slices"
    if fmt == "dicom-series":
        return write_dicom_slices(tmp / "dcm", DATA, SPACING)
    if fmt == "dicom-multiframe":
        return write_dicom_slices(tmp / "dcm", DATA, SPACING, multiframe=True)
    raise KeyError(fmt)


RAW_OPTS = {"raw-big": dict(shape=DATA.shape[::-1], dtype="uint16", endian="big")}
HAS_SPACING = {"nrrd", "nifti", "dicom-series"}


@pytest.mark.parametrize("fmt", ["npy", "raw-big", "dat", "nrrd", "nifti", "tiff", "tiff-folder",
                                 "dicom-series", "dicom-multiframe"])
def test_reader_round_trip(fmt, tmp_path):
    scan = read_scan(write(fmt, tmp_path), **RAW_OPTS.get(fmt, {}))
    want = DATA * 2.0 - 1024.0 if fmt.startswith("dicom") else DATA
    np.testing.assert_array_equal(np.asarray(scan.data), want)
    if fmt in HAS_SPACING:
        np.testing.assert_allclose(scan.spacing, SPACING)


def test_bcc_file_round_trip_is_lossless_and_readable_by_zarr(tmp_path):
    import zarr
    rng = np.random.default_rng(2)
    vol = bcl.BCCVolume(rng.random((4, 5, 6)), rng.random((4, 5, 6)), spacing=(0.5, 1, 2),
                        origin=(1, 2, 3))
    path = bcl.save(vol, tmp_path / "v.bcc.zarr", source={"note": "test"})
    back = bcl.load(path)
    assert np.array_equal(back.a, vol.a) and np.array_equal(back.b, vol.b)
    assert back.spacing == vol.spacing and back.origin == vol.origin
    group = zarr.open_group(str(path), mode="r")       # no bcl needed
    attrs = group.attrs["bcl"]
    assert attrs["lattice"] == "bcc" and attrs["shape"] == [4, 5, 6]
    assert attrs["spacing"] == [0.5, 1.0, 2.0] and attrs["source"] == {"note": "test"}
    assert np.array_equal(group["b/0"][:], vol.b)                 # version 2: b/0
    cc = bcl.CCVolume(vol.a, spacing=2)
    assert np.array_equal(bcl.load(bcl.save(cc, tmp_path / "c.zarr")).a, cc.a)
    ml = bcl.datasets.marschner_lobb(8)
    assert bcl.load(bcl.save(ml, tmp_path / "ml.zarr")).signal == ml.signal


def test_dask_path_equals_in_memory_path(tmp_path):
    data = np.random.default_rng(3).random((13, 10, 17)).astype(np.float32)
    np.save(tmp_path / "in.npy", data)
    mem = bcl.load(convert(tmp_path / "in.npy", tmp_path / "m.zarr", out_of_core=False))
    dsk = bcl.load(convert(tmp_path / "in.npy", tmp_path / "d.zarr", out_of_core=True, chunk=4))
    assert not (tmp_path / "d.zarr" / "_scratch").exists()
    assert np.array_equal(mem.a, dsk.a)
    np.testing.assert_allclose(dsk.b, mem.b, atol=1e-6)
    np.testing.assert_allclose(mem.b, bcl.upsample_cc_to_bcc(data).b, atol=1e-6)


def test_dask_distributed_client(tmp_path):
    from distributed import Client
    data = np.random.default_rng(4).random((9, 8, 7)).astype(np.float32)
    np.save(tmp_path / "in.npy", data)
    with Client(processes=False, n_workers=1, threads_per_worker=2,
                dashboard_address=None) as client:
        out = convert(tmp_path / "in.npy", tmp_path / "c.zarr", client=client, chunk=4)
    np.testing.assert_allclose(bcl.load(out).b, bcl.upsample_cc_to_bcc(data).b, atol=1e-6)


def test_anisotropic_spacing_is_carried_and_isotropic_option(tmp_path):
    src = write("nrrd", tmp_path)
    vol = bcl.load(convert(src, tmp_path / "a.zarr"))
    assert vol.spacing == pytest.approx(SPACING)
    iso = bcl.load(convert(src, tmp_path / "i.zarr", isotropic=True))
    assert iso.spacing == pytest.approx((0.6, 0.6, 0.6))
    assert iso.shape == (int((5 - 1) * 2.5 / 0.6) + 1, int((6 - 1) * 0.7 / 0.6 + 1e-9) + 1, 7)


def test_convert_cli_then_render(tmp_path, capsys):
    cc = bcl.datasets.marschner_lobb_cc(24)
    np.save(tmp_path / "ml.npy", cc.a)
    out = tmp_path / "ml.bcc.zarr"
    assert (
        bcl.cli.main(["convert", str(tmp_path / "ml.npy"), str(out), "--spacing", "0.1,0.1,0.1"])
        == 0
    )
    assert bcl.load(out).spacing == (0.1, 0.1, 0.1)
    assert (
        bcl.cli.main(["render", str(out), "--size", "24x16", "--out", str(tmp_path / "f.png")]) == 0
    )
    assert (tmp_path / "f.png").is_file()


def put(path: Path, content, args):
    """Write a bad input file (bytes or an array for .npy) and return the CLI arguments."""
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        np.save(path, content)
    return args


DAT_HEADER = np.array([7, 6, 5], "<u2").tobytes()
BAD = [
    (
        "raw size",
        lambda t: put(t / "v.raw", b"\0" * 100, ["v.raw", "--shape", "7x6x5", "--dtype", "uint16"]),
        "bytes",
    ),
    ("raw no shape", lambda t: put(t / "v.raw", b"\0" * 100, ["v.raw"]), "shape and dtype"),
    (
        "unknown dtype",
        lambda t: put(
            t / "v.raw", b"\0" * 210, ["v.raw", "--shape", "7x6x5", "--dtype", "float16"]
        ),
        "unknown dtype",
    ),
    ("truncated dat", lambda t: put(t / "v.dat", DAT_HEADER + b"\0" * 10, ["v.dat"]), "truncated"),
    ("short dat header", lambda t: put(t / "v.dat", b"\1\0", ["v.dat"]), "truncated"),
    (
        "corrupt nrrd",
        lambda t: put(t / "v.nrrd", b"NRRD0004\ntype: nonsense\n\n", ["v.nrrd"]),
        "cannot read NRRD",
    ),
    ("2D", lambda t: put(t / "v.npy", np.zeros((4, 4)), ["v.npy"]), "3D"),
    ("4D", lambda t: put(t / "v.npy", np.zeros((2, 3, 4, 5)), ["v.npy"]), "3D"),
    ("NaN", lambda t: put(t / "v.npy", np.full((3, 3, 3), np.nan), ["v.npy"]), "NaN"),
    (
        "inf out of core",
        lambda t: put(t / "v.npy", np.full((3, 3, 3), np.inf), ["v.npy", "--out-of-core"]),
        "NaN",
    ),
    ("zero axis", lambda t: put(t / "v.npy", np.zeros((0, 3, 3)), ["v.npy"]), "zero-length"),
    ("missing input", lambda t: ["nothing.npy"], "no such input"),
]


@pytest.mark.parametrize("name, make, words", BAD, ids=[b[0] for b in BAD])
def test_convert_bad_input_is_one_clean_line(name, make, words, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = make(tmp_path)
    before = {p.name: digest(p) for p in tmp_path.iterdir()}
    assert bcl.cli.main(["convert", *args, "out.bcc.zarr"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err
    assert {p.name: digest(p) for p in tmp_path.iterdir()} == before  # input untouched, no output


def test_convert_refuses_existing_output_and_input_as_output(tmp_path, capsys):
    np.save(tmp_path / "v.npy", DATA)
    (tmp_path / "out.zarr").mkdir()
    assert bcl.cli.main(["convert", str(tmp_path / "v.npy"), str(tmp_path / "out.zarr")]) == 2
    assert "exists" in capsys.readouterr().err
    assert (
        bcl.cli.main(["convert", str(tmp_path / "v.npy"), str(tmp_path / "v.npy"), "--force"]) == 2
    )
    assert "is the input" in capsys.readouterr().err
    assert bcl.cli.main(["convert", str(tmp_path / "v.npy"), str(tmp_path / "no" / "o.zarr")]) == 2
    assert "does not exist" in capsys.readouterr().err
    h = digest(tmp_path / "v.npy")
    assert (
        bcl.cli.main(["convert", str(tmp_path / "v.npy"), str(tmp_path / "out.zarr"), "--force"])
        == 0
    )
    assert digest(tmp_path / "v.npy") == h
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.zarr", "v.npy"]


def test_interrupted_write_leaves_no_partial_output(tmp_path, monkeypatch):
    import bcl.conversion.pipeline

    np.save(tmp_path / "v.npy", DATA)

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(bcl.conversion.pipeline, "half_shift", boom)
    with pytest.raises(KeyboardInterrupt):
        convert(tmp_path / "v.npy", tmp_path / "o.zarr")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.npy"]


def test_convert_prefilter_stores_marked_coefficients(tmp_path, capsys):
    """--prefilter: the file holds the coefficients (marked), which reproduce the samples with
    their filter and are refused by every other one and by the report."""
    cc = bcl.datasets.marschner_lobb_cc(12)
    np.save(tmp_path / "ml.npy", cc.a)
    out = tmp_path / "c.bcc.zarr"
    assert bcl.cli.main(["convert", str(tmp_path / "ml.npy"), str(out), "--prefilter",
                         "cwb-cubic:lam=0.5", "--no-progress"]) == 0
    coef = bcl.load(out)
    assert coef.coefficients_for == "cwb-cubic:lam=0.5"
    import zarr
    attrs = zarr.open_group(str(out), mode="r").attrs["bcl"]
    assert attrs["content"] == "coefficients" and attrs["coefficients_for"] == "cwb-cubic:lam=0.5"
    plain = convert(tmp_path / "ml.npy", tmp_path / "s.bcc.zarr")
    samples = bcl.load(plain)
    assert samples.coefficients_for is None
    k, j, i = np.meshgrid(*map(np.arange, samples.shape), indexing="ij")
    pts = np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1) * samples.spacing + samples.origin
    got = bcl.sample(coef, pts, "cwb-cubic:lam=0.5", storage="buffer")
    np.testing.assert_allclose(got, samples.a.ravel(), atol=2e-5)
    with pytest.raises(ValueError, match="coefficients"):
        bcl.sample(coef, pts[:3], "box-linear")
    capsys.readouterr()
    assert bcl.cli.main(["report", "--datasets", str(out), "--out", str(tmp_path / "r")]) == 2
    assert "holds coefficients" in capsys.readouterr().err


@pytest.mark.parametrize("args, words", [
    (["--prefilter", "box-linear"], "interpolates the samples already"),
    (["--prefilter", "bspline-cubic"], "no interpolating prefilter"),
    (["--prefilter", "nosuch"], "unknown filter"),
    (["--prefilter", "cwb-cubic", "--out-of-core"], "in memory"),
])
def test_convert_bad_prefilter_is_one_line_and_writes_nothing(args, words, tmp_path, capsys):
    np.save(tmp_path / "v.npy", DATA)
    assert bcl.cli.main(["convert", str(tmp_path / "v.npy"), str(tmp_path / "o.zarr"),
                         *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.npy"]


def test_isotropic_refuses_a_huge_result_unless_allowed(tmp_path, capsys):
    np.save(tmp_path / "v.npy", np.zeros((4, 6, 10), np.float32))   # 960 bytes
    args = ["convert", str(tmp_path / "v.npy"), str(tmp_path / "o.zarr"), "--isotropic",
            "--spacing", "1,1,0.001"]
    assert bcl.cli.main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--max-size" in err and "GiB" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.npy"]
    assert bcl.cli.main(["convert", str(tmp_path / "v.npy"), str(tmp_path / "o.zarr"),
                         "--isotropic", "--spacing", "1,1,0.5", "--max-size", "0.001"]) == 0

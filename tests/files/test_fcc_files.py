"""FCC files: bcl.save / bcl.load of four cosets, each an OME-NGFF image at its offset,
`bcl info`, `bcl convert --lattice fcc` against the signal itself, and what is refused.
(Damaged FCC files are in the bad-input corpus, tests/support/corpus.py.) No OpenCL
program is built here."""
import json

import numpy as np
import pytest

import bcl
import bcl.cli
from bcl.filters.registry import filters_for
from support.cli import one_line
from support.references import FCC_OFFSETS

SPACING = (0.5, 0.6, 0.7)
ORIGIN = (1.0, -2.0, 3.0)


@pytest.fixture
def fcc():
    rng = np.random.default_rng(4)
    return bcl.FCCVolume(*(rng.random((5, 6, 7)) for _ in range(4)), spacing=SPACING,
                         origin=ORIGIN)


def test_save_and_load_keep_every_coset_and_the_placement(fcc, tmp_path):
    f = bcl.save(fcc, tmp_path / "v.fcc.zarr")
    back = bcl.load(f)
    assert isinstance(back, bcl.FCCVolume)
    assert (back.spacing, back.origin, back.shape) == (SPACING, ORIGIN, fcc.shape)
    for s, (got, want) in enumerate(zip(back.planes, fcc.planes, strict=True)):
        assert np.array_equal(got, want), f"coset {s}"
    assert sorted(p.name for p in f.iterdir()) == ["c0", "c1", "c2", "c3", "zarr.json"]


def test_each_coset_is_an_ngff_image_at_its_offset(fcc, tmp_path):
    """Read without bcl: coset s's translation is origin + spacing * offset_s (the offsets as
    the FCC lattice's definition has them), its scale the spacing, (z, y, x) order."""
    f = bcl.save(fcc, tmp_path / "v.fcc.zarr")
    attrs = json.loads((f / "zarr.json").read_text())["attributes"]["bcl"]
    assert attrs["lattice"] == "fcc" and attrs["version"] == 2
    for s, offset in enumerate(FCC_OFFSETS):
        meta = json.loads((f / f"c{s}" / "zarr.json").read_text())["attributes"]["ome"]
        scale, shift = meta["multiscales"][0]["datasets"][0]["coordinateTransformations"]
        want = np.asarray(ORIGIN) + np.asarray(SPACING) * offset
        np.testing.assert_allclose(shift["translation"][::-1], want, rtol=1e-12)
        np.testing.assert_allclose(scale["scale"][::-1], SPACING, rtol=1e-12)


def test_a_pyramid_of_an_fcc_volume_is_refused(fcc, tmp_path):
    with pytest.raises(ValueError, match="a pyramid .* is made of BCC volumes; this is an? FCC"):
        bcl.save(fcc, tmp_path / "v.fcc.zarr", levels=2)
    assert list(tmp_path.iterdir()) == []


def test_info_names_the_lattice_and_its_cosets(fcc, tmp_path, capsys):
    f = bcl.save(fcc, tmp_path / "v.fcc.zarr")
    assert bcl.cli.main(["info", str(f), "--check"]) == 0
    out = capsys.readouterr().out
    assert "FCC lattice" in out and "7 x 6 x 5 per sub-lattice (c0, c1, c2, c3)" in out
    assert "4 arrays read, every chunk decodes; 4 CRC-32s recorded, all match" in out
    c0 = fcc.planes[0]   # the range said is the first coset's, named as the file names it
    assert f"values of c0        {c0.min():.6g} .. {c0.max():.6g};" in out


# A band-limited periodic signal over the CC grid (every wave below Nyquist on its axes).
SHAPE = (8, 9, 10)
WAVES = ((1, 0, 0, 0.3, 1.0), (0, 2, 0, -0.7, 0.5), (0, 0, 3, 1.1, 0.4), (2, -1, 1, 0.2, 0.3))


def at_points(offset):
    """The signal at the points origin + h * ((i, j, k) + offset), float64, [k, j, i]."""
    k, j, i = np.meshgrid(*map(np.arange, SHAPE), indexing="ij")
    n = SHAPE[::-1]
    u = [(g + d) / m for g, d, m in zip((i, j, k), offset, n)]   # periodic over n h
    return sum(a * np.cos(2 * np.pi * (kx * u[0] + ky * u[1] + kz * u[2]) + p)
               for kx, ky, kz, p, a in WAVES)


def test_convert_to_fcc_puts_the_signal_at_every_coset(tmp_path, capsys):
    scan = tmp_path / "scan.npy"
    np.save(scan, at_points((0, 0, 0)).astype(np.float32))
    out = tmp_path / "out.fcc.zarr"
    assert bcl.cli.main(["convert", str(scan), str(out), "--lattice", "fcc", "--boundary",
                         "periodic", "--spacing", "0.5,0.6,0.7", "--origin", "1,-2,3"]) == 0
    vol = bcl.load(out)
    assert isinstance(vol, bcl.FCCVolume) and vol.spacing == SPACING and vol.origin == ORIGIN
    for s, (plane, offset) in enumerate(zip(vol.planes, FCC_OFFSETS, strict=True)):
        np.testing.assert_allclose(plane, at_points(offset), rtol=0, atol=1e-5,
                                   err_msg=f"coset {s}")


@pytest.mark.parametrize("extra, words", [
    (["--method", "resample"], "--lattice fcc upsamples in memory; it cannot be combined "
                               "with --method resample (resampling is BCC only)"),
    (["--levels", "2"], "cannot be combined with --levels (the pyramid is BCC only)"),
    (["--out-of-core"], "cannot be combined with --out-of-core"),
    (["--prefilter", "cwb-cubic"], "--prefilter cwb-cubic reconstructs BCC volumes, and this "
                                   "conversion's lattice is fcc: use --lattice bcc, or one of "
                                   + ", ".join(filters_for("fcc"))),
])
def test_convert_to_fcc_refuses_what_it_cannot_do_in_one_line(extra, words, tmp_path,
                                                              capsys):
    scan = tmp_path / "scan.npy"
    np.save(scan, np.zeros((4, 4, 4), np.float32))
    assert bcl.cli.main(["convert", str(scan), str(tmp_path / "o.fcc.zarr"), "--lattice",
                         "fcc", *extra]) == 2
    one_line(capsys.readouterr().err, words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scan.npy"]


def test_force_replaces_an_fcc_file_bcl_wrote_and_nothing_else(fcc, tmp_path):
    f = bcl.save(fcc, tmp_path / "v.fcc.zarr")
    other = bcl.FCCVolume(*(p[::-1] for p in fcc.planes), spacing=SPACING, origin=ORIGIN)
    bcl.save(other, f, force=True)
    assert all(np.array_equal(a, b) for a, b in zip(bcl.load(f).planes, other.planes))
    (f / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="holds other things too"):
        bcl.save(fcc, f, force=True)
    assert (f / "notes.txt").read_text() == "mine"

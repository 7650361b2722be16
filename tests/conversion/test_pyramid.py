"""The BCC-aware pyramid (bcl/conversion/pyramid.py) against references written otherwise:
analytic cosines (periodic: each one kept or removed exactly by its frequency), a brute-force
mirror reference (explicit 3D mirror extension, one complex FFT), and the file: levels in
the NGFF metadata that the schema, ome-zarr and napari's reader accept, at hand-computed
world positions, read back by bcl.load(level=k), refused when damaged."""
import json

import numpy as np
import pytest
import zarr
from ome_zarr.io import parse_url
from ome_zarr.reader import Reader

import bcl
import bcl.cli
from bcl.conversion.pyramid import halve, lowpass, max_levels, pyramid
from support.ngff import validator

N, H = 16, 0.5
ORIGIN = np.array([0.1, -0.2, 0.3])
# cosines by their integer frequency m (x, y, z) in cycles per N samples of sub-lattice a,
# and a phase. The coarse lattice (cube side 2H) has the reciprocal FCC lattice of nearest
# points (1, 1, 0) / (2H), so its band (the Voronoi cell, a rhombic dodecahedron) is
# |m_i| + |m_j| <= N / 2 for every pair of axes; the fine lattice's is |m_i| + |m_j| <= N.
KEPT = [((2, 1, 0), 0.3), ((0, 2, 1), 1.1), ((1, 1, 2), -0.4), ((1, 0, 0), 0.2),
        ((5, 1, 0), 0.7), ((4, 3, 1), 0.1)]    # 7 of the edge's 8: near it, inside
REMOVED = [((6, 3, 0), 0.4), ((2, 7, 2), -0.8),  # 9: just outside, inside a's cube
           ((14, 1, 1), 0.5),    # beyond a's cube (|m_x| > N / 2): a alone aliases it to
                                 # (-2, 1, 1), inside the coarse band; with b it cancels
           ((2, 6, 5), -1.2)]


def cosines(x, y, z, parts):
    """The sum of the cosines `parts` at world (x, y, z), the lattice's origin their zero."""
    out = np.zeros(np.broadcast(x, y, z).shape)
    for (mx, my, mz), phase in parts:
        out += np.cos(2 * np.pi * (mx * (x - ORIGIN[0]) + my * (y - ORIGIN[1])
                                   + mz * (z - ORIGIN[2])) / (N * H) + phase)
    return out


def grid(n, spacing, offset=0.0):
    """World (x, y, z) of the samples [k, j, i] of an n^3 lattice."""
    k, j, i = np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij")
    return (ORIGIN[0] + spacing * (i + offset), ORIGIN[1] + spacing * (j + offset),
            ORIGIN[2] + spacing * (k + offset))


def bcc_of(parts, n=N, spacing=H):
    a = cosines(*grid(n, spacing), parts).astype(np.float32)
    b = cosines(*grid(n, spacing, 0.5), parts).astype(np.float32)
    return bcl.BCCVolume(a, b, spacing=spacing, origin=tuple(ORIGIN))


def test_each_frequency_is_kept_or_removed_by_the_coarse_band():
    coarse = halve(bcc_of(KEPT + REMOVED), boundary="periodic")
    assert coarse.shape == (N // 2,) * 3 and coarse.spacing == (2 * H,) * 3
    assert coarse.origin == tuple(ORIGIN) and coarse.signal is None
    want_a = cosines(*grid(N // 2, 2 * H), KEPT)
    want_b = cosines(*grid(N // 2, 2 * H, 0.5), KEPT)   # b half the coarse spacing on
    assert np.abs(coarse.a - want_a).max() < 1e-5 and np.abs(coarse.b - want_b).max() < 1e-5
    # the test sees the BCC part: low-passing a alone keeps (14, 1, 1)'s alias
    alias = lowpass(np.asarray(bcc_of(KEPT + REMOVED).a), "periodic")[::2, ::2, ::2]
    assert np.abs(alias - want_a).max() > 0.5


@pytest.mark.parametrize("shape", [(8, 8, 8), (20, 24, 30), (4, 16, 16)])
def test_as_many_levels_as_the_shape_allows(shape):
    """Down to a level of one sample along the shortest axis (1 x 1 x 1 for 8^3)."""
    rng = np.random.default_rng(2)
    vol = bcl.BCCVolume(rng.random(shape, dtype=np.float32), rng.random(shape, dtype=np.float32))
    levels = pyramid(vol, max_levels(shape))
    assert min(levels[-1].shape) == 1 and all(np.isfinite(v.a).all() for v in levels)


def test_levels_halve_again_each_band_with_it():
    levels = pyramid(bcc_of(KEPT + REMOVED), 3, boundary="periodic")
    assert [v.shape for v in levels] == [(16,) * 3, (8,) * 3, (4,) * 3]
    assert [v.spacing[0] for v in levels] == [H, 2 * H, 4 * H]
    # level 2's band, |m_i| + |m_j| <= N / 4 = 4, keeps the first four of KEPT
    inside = [p for p in KEPT if all(abs(p[0][i]) + abs(p[0][j]) <= N / 4
                                     for i, j in ((0, 1), (1, 2), (0, 2)))]
    assert inside == KEPT[:4]
    assert np.abs(levels[2].a - cosines(*grid(4, 4 * H), inside)).max() < 1e-5
    assert np.abs(levels[2].b - cosines(*grid(4, 4 * H, 0.5), inside)).max() < 1e-5


def test_mirror_is_the_explicit_mirror_extension_low_passed():
    rng = np.random.default_rng(3)
    shape = (6, 8, 10)
    vol = bcl.BCCVolume(rng.random(shape, dtype=np.float32), rng.random(shape, dtype=np.float32),
                        spacing=(0.5, 0.7, 1.1), origin=(1, 2, 3))
    got = halve(vol)   # boundary "mirror"

    def mirrored(x):   # half-sample symmetric along every axis: x, flip(x), period 2n
        for axis in range(3):
            x = np.concatenate([x, np.flip(x, axis)], axis=axis)
        return x
    # b at a's points: b's own mirror extension moved back half a sample per axis (complex
    # FFT of the whole extension; the Nyquist term, whose shift is ambiguous, dropped)
    b = mirrored(np.asarray(vol.b, np.float64))
    spectrum = np.fft.fftn(b)
    for axis, n in enumerate(b.shape):
        f = np.fft.fftfreq(n)
        phase = np.exp(-1j * np.pi * f)
        phase[n // 2] = 0
        spectrum *= phase.reshape([-1 if a == axis else 1 for a in range(3)])
    b_at_a = np.fft.ifftn(spectrum).real
    b_at_a = b_at_a[:shape[0], :shape[1], :shape[2]]
    # the same extension of (a + b) / 2, ideal low-pass to |u_i| + |u_j| <= 1/2, cropped
    c = mirrored(0.5 * (np.asarray(vol.a, np.float64) + b_at_a))
    spectrum = np.fft.fftn(c)
    uz, uy, ux = np.meshgrid(*[np.abs(np.fft.fftfreq(n)) for n in c.shape], indexing="ij")
    spectrum[(ux + uy > 0.5 + 1e-9) | (uy + uz > 0.5 + 1e-9) | (ux + uz > 0.5 + 1e-9)] = 0
    low = np.fft.ifftn(spectrum).real[:shape[0], :shape[1], :shape[2]]
    assert got.shape == (3, 4, 5) and got.spacing == (1.0, 1.4, 2.2)
    np.testing.assert_allclose(got.a, low[0:6:2, 0:8:2, 0:10:2], atol=2e-5)
    np.testing.assert_allclose(got.b, low[1:6:2, 1:8:2, 1:10:2], atol=2e-5)


@pytest.mark.parametrize("call, match", [
    (lambda v: pyramid(v, 0), "whole number >= 1"),
    (lambda v: pyramid(v, True), "whole number >= 1"),
    (lambda v: pyramid(v, max_levels(v.shape) + 1), "at most 5 levels"),
    (lambda v: bcl.save(v, "/nonexistent/x.bcc.zarr", levels=True), "whole number"),
    (lambda v: bcl.save(v, "/nonexistent/x.bcc.zarr", levels=2.0), "whole number"),
    (lambda v: halve(bcl.BCCVolume(np.zeros((1, 4, 4)), np.zeros((1, 4, 4)))),
     "at least 2 samples"),
    (lambda v: halve(v, "wrap"), "unknown boundary"),
    (lambda v: halve(bcl.prefilter(v, "cwb-cubic:lam=0.25")), "coefficients"),
])
def test_bad_requests_are_refused_clearly(call, match):
    with pytest.raises((ValueError, TypeError), match=match):
        call(bcc_of(KEPT))


def test_halve_takes_bcc_volumes_only():
    with pytest.raises(TypeError, match="BCCVolume"):
        halve(bcl.CCVolume(np.zeros((4, 4, 4))))


SPACING = (0.5, 0.7, 1.3)   # (x, y, z): anisotropic, so the axis order of scales shows


@pytest.fixture
def pyramid_file(tmp_path):
    rng = np.random.default_rng(5)
    vol = bcl.BCCVolume(rng.random((16, 12, 8), dtype=np.float32),
                        rng.random((16, 12, 8), dtype=np.float32), spacing=SPACING,
                        origin=tuple(ORIGIN))
    return vol, bcl.save(vol, tmp_path / "p.bcc.zarr", unit="millimeter", levels=3,
                         boundary="periodic")


def test_the_file_holds_every_level_as_ngff_datasets_at_their_world_positions(pyramid_file):
    vol, path = pyramid_file
    attrs = json.loads((path / "zarr.json").read_text())["attributes"]["bcl"]
    assert attrs["levels"] == 3 and {"a/1", "b/2"} <= set(attrs["checksums"])
    levels = pyramid(vol, 3, boundary="periodic")
    for name in "ab":
        meta = json.loads((path / name / "zarr.json").read_text())["attributes"]
        assert list(validator("image").iter_errors(meta)) == []
        (node,) = list(Reader(parse_url(str(path / name)))())
        assert len(node.data) == len(node.metadata["coordinateTransformations"]) == 3
        for k, transforms in enumerate(node.metadata["coordinateTransformations"]):
            np.testing.assert_array_equal(np.asarray(node.data[k]),
                                          getattr(levels[k], name))
            scale = next(t["scale"] for t in transforms if t["type"] == "scale")
            shift = next(t["translation"] for t in transforms if t["type"] == "translation")
            # sample [k=1, j=1, i=1] by hand: a at origin + 2^k spacing (1, 1, 1), b 1.5 on
            world = ORIGIN + 2 ** k * np.array(SPACING) * (1.5 if name == "b" else 1.0)
            np.testing.assert_allclose((np.asarray(shift) + np.asarray(scale))[::-1], world,
                                       atol=1e-12)


def test_load_reads_each_level_and_napari_gets_multiscale_layers(pyramid_file):
    vol, path = pyramid_file
    levels = pyramid(vol, 3, boundary="periodic")
    for k in range(3):
        got = bcl.load(path, level=k)
        np.testing.assert_array_equal(got.a, levels[k].a)
        np.testing.assert_array_equal(got.b, levels[k].b)
        assert got.spacing == levels[k].spacing and got.origin == levels[k].origin
    with pytest.raises(ValueError, match="3 level"):
        bcl.load(path, level=3)
    from bcl.napari.reader import read_bcc
    layers = read_bcc(str(path))
    assert [kw["multiscale"] for _, kw, _ in layers] == [True, True]
    assert [[lv.shape for lv in data] for data, _, _ in layers] == [
        [(16, 12, 8), (8, 6, 4), (4, 3, 2)]] * 2


def test_a_damaged_level_is_refused_naming_it(pyramid_file, tmp_path):
    _, path = pyramid_file
    chunk = next((path / "b" / "1").rglob("c/*/*/*"))
    chunk.write_bytes(b"garbage")
    with pytest.raises(ValueError, match="b/1"):
        bcl.load(path, level=1)
    bcl.load(path)   # level 0 is intact and reads
    meta_path = path / "a" / "zarr.json"
    meta = json.loads(meta_path.read_text())
    del meta["attributes"]["ome"]["multiscales"][0]["datasets"][2]
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="lists 2 OME-NGFF datasets.*3 level"):
        bcl.load(path)


@pytest.mark.parametrize("levels", [10**12, True, 0, 4, "3"])
def test_a_hostile_levels_attribute_is_refused_at_once(pyramid_file, levels):
    """4: a 16 x 12 x 8 volume allows 4 levels (8, 4, 2, 1), but the file holds 3; 10^12
    must not be walked level by level."""
    _, path = pyramid_file
    group = zarr.open_group(str(path), mode="r+")
    group.attrs["bcl"] = {**group.attrs["bcl"], "levels": levels}
    with pytest.raises(ValueError, match="levels .* in its bcl attribute|'a/3' is missing"):
        bcl.load(path)


def test_convert_writes_a_pyramid_and_refuses_it_out_of_core(tmp_path, capsys):
    scan = tmp_path / "scan.npy"
    np.save(scan, np.random.default_rng(1).random((8, 8, 8), dtype=np.float32))
    out = tmp_path / "s.bcc.zarr"
    assert bcl.cli.main(["convert", str(scan), str(out), "--levels", "2"]) == 0
    assert bcl.load(out, level=1).shape == (4, 4, 4)
    for extra in (["--out-of-core"], ["--prefilter", "cwb-cubic:lam=0.25"]):
        assert bcl.cli.main(["convert", str(scan), str(tmp_path / "t.bcc.zarr"), "--levels",
                             "2", *extra]) == 2
        assert "--levels" in capsys.readouterr().err
        assert not (tmp_path / "t.bcc.zarr").exists()
    assert zarr.open_group(str(out), mode="r").attrs["bcl"]["pyramid"]["boundary"] == "mirror"


def test_view_level_needs_a_file_with_that_level(pyramid_file, tmp_path, monkeypatch, capsys):
    import bcl.viewer.server

    def no_server(*args, **kwargs):
        raise AssertionError("the server must not start")
    monkeypatch.setattr(bcl.viewer.server, "serve", no_server)
    _, path = pyramid_file
    scan = tmp_path / "scan.npy"
    np.save(scan, np.zeros((4, 4, 4), np.float32))
    for argv, says in ((["view", "--level", "1"], "give one"),
                       (["view", str(scan), "--level", "1"], "is a scan"),
                       (["view", str(path), "--level", "3"], "3 level")):
        assert bcl.cli.main(argv) == 2
        assert says in capsys.readouterr().err


def test_render_level_renders_that_level(pyramid_file, tmp_path, capsys):
    from support.png import decode_png

    _, path = pyramid_file
    out = tmp_path / "l1.png"
    assert bcl.cli.main(["render", str(path), "--level", "1", "--iso", "0.5", "--size",
                         "24x24", "--out", str(out)]) == 0
    want = bcl.render(bcl.load(path, level=1), iso=0.5, size=(24, 24))
    other = bcl.render(bcl.load(path), iso=0.5, size=(24, 24))
    got = decode_png(out.read_bytes()) / 255.0
    assert np.abs(got - want).max() <= 0.5 / 255 + 1e-6 < np.abs(want - other).max()
    assert bcl.cli.main(["render", "--level", "1", "--out", str(out)]) == 2
    assert "give one" in capsys.readouterr().err

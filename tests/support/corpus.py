"""The bad-input corpus (issue 13, item 13): inputs made by code, not copied binaries, that
every reader, `bcl.load`, `bcl convert`, `bcl render` and `bcl report` are run over
(tests/test_corpus.py). Two kinds: damaged BCC and FCC files (DAMAGE: a good file, then one
change each, with the words bcl's error must hold; the "fcc: " ones start from an FCC file),
and bad CC scans (SCANS: a file or folder each).
`python tests/support/corpus.py DIR` writes them all under DIR, to try by hand.
"""
import gzip
import json
import os
import re
import shutil
import sys
from pathlib import Path

import numpy as np
import zarr

import bcl

RNG = np.random.default_rng(7)
A = RNG.random((70, 5, 6)).astype(np.float32)    # two chunks along z
B = RNG.random((70, 5, 6)).astype(np.float32)


def edit_json(path: Path, change) -> None:
    meta = json.loads(path.read_text())
    change(meta)
    path.write_text(json.dumps(meta))


def bcl_attr(change):
    return lambda f: edit_json(f / "zarr.json", lambda m: change(m["attributes"]["bcl"]))


def first_chunk(f: Path, name: str = "a") -> Path:
    return f / name / "0" / "c" / "0" / "0" / "0"


def truncate(f):
    p = first_chunk(f)
    p.write_bytes(p.read_bytes()[:20])


def garbage(f):
    p = first_chunk(f)
    p.write_bytes(np.random.default_rng(1).bytes(len(p.read_bytes())))


def empty(f):
    first_chunk(f).write_bytes(b"")


def other_values(f, name="b"):
    """A valid chunk holding other numbers: only the checksum can tell."""
    arr = zarr.open_group(str(f), mode="r+")[f"{name}/0"]
    arr[0:1] = arr[0:1] + 1


def huge(f):
    n = [100_000, 100_000, 100_000]
    bcl_attr(lambda a: a.update(shape=n))(f)
    for name in "ab":
        edit_json(f / name / "0" / "zarr.json", lambda m: m.update(shape=n))


DEEP = "[" * 100_000   # json recursed without bound on it (RecursionError)


def replace_file(path: Path, by: str) -> None:
    """`path` replaced by JSON text `by`, or by a FIFO for by="fifo" (a reader would block)."""
    path.unlink()
    if by == "fifo":
        os.mkfifo(path)
    else:
        path.write_text(by)


def chunk_shape_zero(f):
    edit_json(f / "a" / "0" / "zarr.json", lambda m: m["chunk_grid"]["configuration"].update(
        chunk_shape=[0, 5, 6]))


def ngff(name: str, change):
    """Edit the OME-NGFF multiscales entry of sub-lattice `name` (version 2)."""
    return lambda f: edit_json(f / name / "zarr.json",
                               lambda m: change(m["attributes"]["ome"]["multiscales"]))


def transforms(ms):
    return ms[0]["datasets"][0]["coordinateTransformations"]


def fcc(change):
    """The good file replaced by a good FCC file (four cosets c0..c3) of the same samples'
    shape, then `change` done to it."""
    def damage(f):
        shutil.rmtree(f)
        bcl.save(bcl.FCCVolume(A, B, B[::-1], A[::-1], spacing=0.5), f)
        change(f)
    return damage


DAMAGE = {
    "missing chunk": (lambda f: first_chunk(f).unlink(), "1 of 2 chunk files of array 'a/0'"),
    "missing b/c": (lambda f: shutil.rmtree(f / "b" / "0" / "c"),
                    "2 of 2 chunk files of array 'b/0'"),
    "missing b": (lambda f: shutil.rmtree(f / "b"), "array 'b/0' is missing"),
    "lattice fcc": (bcl_attr(lambda a: a.update(lattice="fcc")), "lattice 'fcc'"),
    "wrong shape": (bcl_attr(lambda a: a.update(shape=[70, 5, 7])), "has shape [70, 5, 6]"),
    "truncated chunk": (truncate, "does not decode"),
    "garbage chunk": (garbage, "does not decode"),
    "empty chunk": (empty, "does not decode"),
    "other values": (other_values, "CRC-32"),
    "no lattice": (bcl_attr(lambda a: a.pop("lattice")), "no 'lattice'"),
    "no spacing": (bcl_attr(lambda a: a.pop("spacing")), "no 'spacing'"),
    "bad spacing": (bcl_attr(lambda a: a.update(spacing=[1, "x", 1])), "spacing [1, 'x', 1]"),
    "zero spacing": (bcl_attr(lambda a: a.update(spacing=[1, 0, 1])), "spacing must be positive"),
    # an integer beyond float's range (JSON allows any): math.isfinite raised OverflowError
    "spacing 10^400": (bcl_attr(lambda a: a.update(spacing=[1, 10**400, 1])),
                       "need three finite numbers"),
    "a scale 10^400": (ngff("a", lambda ms: transforms(ms)[0].update(scale=[10**400, 1, 1])),
                       "must be 3 finite numbers"),
    "bad signal": (bcl_attr(lambda a: a.update(signal={"name": "marschner_lobb"})), "signal"),
    "signal a string": (bcl_attr(lambda a: a.update(signal="ml")), "signal 'ml'"),
    "version string": (bcl_attr(lambda a: a.update(version="2")), "whole number"),
    "chunk shape 0": (chunk_shape_zero, "array 'a/0'"),
    "huge shape": (huge, "needs"),   # host memory (load) or the device (render checks first)
    "float64 array": (lambda f: float64_array(f), "holds float64"),
    "deep b/0/zarr.json": (lambda f: replace_file(f / "b" / "0" / "zarr.json", DEEP),
                           "nests 100000 levels deep"),
    "deep zarr.json": (lambda f: replace_file(f / "zarr.json", DEEP), "nests 100000 levels"),
    "FIFO b/0/zarr.json": (lambda f: replace_file(f / "b" / "0" / "zarr.json", "fifo"),
                           "b/0/zarr.json is a pipe (FIFO), not a regular file"),
    "FIFO a/zarr.json": (lambda f: replace_file(f / "a" / "zarr.json", "fifo"),
                         "a/zarr.json is a pipe (FIFO)"),
    # version 2: each sub-lattice's NGFF metadata must place it where the root says
    "b not shifted": (ngff("b", lambda ms: transforms(ms)[1].update(translation=[0, 0, 0])),
                      "sub-lattice 'b' disagrees with the root attributes: its OME-NGFF "
                      "translation (x, y, z) (0.0, 0.0, 0.0), but the bcl attribute gives "
                      "(0.25, 0.25, 0.25)"),
    "a scale": (ngff("a", lambda ms: transforms(ms)[0].update(scale=[1, 1, 1])),
                "scale (x, y, z) (1.0, 1.0, 1.0), but the bcl attribute gives (0.5, 0.5, 0.5)"),
    "a unit": (ngff("a", lambda ms: [ax.update(unit="meter") for ax in ms[0]["axes"]]),
               "unit 'meter', but the bcl attribute gives None"),
    "a rotated": (ngff("a", lambda ms: transforms(ms).append({"type": "rotation"})),
                  "coordinate transformation 'rotation' is not supported"),
    "two multiscales": (ngff("b", lambda ms: ms.append(dict(ms[0], name="copy"))),
                        "holds 2 multiscales images ('b', 'copy')"),
    "no ome": (lambda f: edit_json(f / "a" / "zarr.json", lambda m: m["attributes"].pop("ome")),
               "not an OME-NGFF image"),
    # FCC files: a coset placed off its offset, one lost, one changed, a lattice that does
    # not match the cosets held, a pyramid (BCC only)
    "fcc: c2 not shifted": (fcc(ngff("c2", lambda ms: transforms(ms)[1].update(
        translation=[0, 0, 0]))), "sub-lattice 'c2' disagrees with the root attributes: its "
        "OME-NGFF translation (x, y, z) (0.0, 0.0, 0.0), but the bcl attribute gives "
        "(0.25, 0.0, 0.25)"),
    "fcc: missing c3": (fcc(lambda f: shutil.rmtree(f / "c3")),
                        "array 'c3/0' is missing: lattice 'fcc' in its bcl attribute stores "
                        "the cosets c0, c1, c2, c3, the file holds c0, c1, c2"),
    "fcc: other values in c1": (fcc(lambda f: other_values(f, "c1")), "CRC-32"),
    "fcc: lattice bcc": (fcc(bcl_attr(lambda a: a.update(lattice="bcc"))),
                         "array 'a/0' is missing: lattice 'bcc'"),
    "fcc: levels 2": (fcc(bcl_attr(lambda a: a.update(levels=2))), "levels 2"),
}


def float64_array(f):
    """An array of the wrong type, made by zarr itself."""
    group = zarr.open_group(str(f), mode="r+")["a"]
    del group["0"]
    group.create_array("0", data=A.astype(np.float64), chunks=(64, 5, 6))


def good_file(path: Path) -> Path:
    """The file DAMAGE starts from: two chunks along z per sub-lattice."""
    return bcl.save(bcl.BCCVolume(A, B, spacing=0.5), path)


def damaged_file(kind: str, path: Path) -> Path:
    """A good file at `path` with DAMAGE[kind] done to it."""
    f = good_file(path)
    DAMAGE[kind][0](f)
    return f


def _npy(data) -> bytes:
    import io

    buf = io.BytesIO()
    np.save(buf, data, allow_pickle=True)
    return buf.getvalue()


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _nrrd(path: Path, header: str, data: bytes) -> Path:
    return _write(path, header.encode() + b"\n" + data)


def _zarr_json(folder: Path, meta) -> Path:
    folder.mkdir()
    if meta == "fifo":
        os.mkfifo(folder / "zarr.json")
    else:
        (folder / "zarr.json").write_text(meta if isinstance(meta, str) else json.dumps(meta))
    return folder


NOISE = np.random.default_rng(3).bytes(4096)
CUBE = np.arange(6 * 5 * 4, dtype=np.float32).reshape(6, 5, 4)
NRRD = ("NRRD0004\ntype: float\ndimension: 3\nsizes: 4 5 6\nendian: little\n"
        "encoding: raw\n")

# name -> (make(folder) -> the input, words bcl's error must hold). Each is a CC scan input
# that bcl convert must refuse in one line without writing anything; the readers refuse all
# but READABLE (samples that read, and that conversion refuses).
SCANS = {
    "empty .npy": (lambda d: _write(d / "e.npy", b""), "e.npy"),
    "header-only .npy": (lambda d: _write(d / "h.npy", _npy(CUBE)[:128]), "h.npy"),
    "2D .npy": (lambda d: _write(d / "f.npy", _npy(np.zeros((4, 5), np.float32))), "3D"),
    "NaN in .npy": (lambda d: _write(d / "n.npy", _npy(np.where(CUBE == 7, np.nan, CUBE))),
                    "NaN"),
    "object .npy": (lambda d: _write(d / "o.npy", _npy(np.array([[[{}]]], dtype=object))),
                    "o.npy"),
    "text named .npy": (lambda d: _write(d / "t.npy", b"not an array\n"), "t.npy"),
    "truncated .dat": (lambda d: _write(d / "t.dat", np.array([8, 8, 8], "<u2").tobytes()
                                        + b"\0" * 10), "t.dat"),
    "zero-size .dat": (lambda d: _write(d / "z.dat", np.zeros(3, "<u2").tobytes()), "z.dat"),
    "noise .nrrd": (lambda d: _write(d / "g.nrrd", NOISE), "g.nrrd"),
    "truncated .nrrd": (lambda d: _nrrd(d / "t.nrrd", NRRD, CUBE.tobytes()[:40]), "t.nrrd"),
    "oblique .nrrd": (lambda d: _nrrd(
        d / "r.nrrd", NRRD.replace("sizes", "space: RAS\nspace directions: (0.8,0.6,0) "
                                   "(-0.6,0.8,0) (0,0,1)\nsizes"), CUBE.tobytes()), "oblique"),
    "noise .nii": (lambda d: _write(d / "g.nii", NOISE), "g.nii"),
    "noise .nii.gz": (lambda d: _write(d / "g.nii.gz", gzip.compress(NOISE)), "g.nii.gz"),
    "noise .tif": (lambda d: _write(d / "g.tif", NOISE), "g.tif"),
    "noise .dcm in a folder": (lambda d: (d / "s").mkdir() or _write(
        d / "s" / "1.dcm", b"\0" * 128 + b"DICM" + NOISE), "1.dcm"),
    "empty folder": (lambda d: (d / "empty").mkdir() or d / "empty", "no .tif files"),
    "zarr.json not JSON": (lambda d: _zarr_json(d / "j.zarr", "{not json"),
                           "cannot read the zarr group"),
    "zarr.json nested deep": (lambda d: _zarr_json(d / "d.zarr", DEEP), "nests 100000"),
    "zarr.json a FIFO": (lambda d: _zarr_json(d / "p.zarr", "fifo"), "pipe (FIFO)"),
    "zarr group, no multiscales": (lambda d: _zarr_json(
        d / "m.zarr", {"zarr_format": 3, "node_type": "group", "attributes": {}}),
        "multiscales"),
}
READABLE = {"NaN in .npy"}


def main(argv: list[str]) -> int:
    """Write every corpus input under argv[0]: bcc/<kind>/v.bcc.zarr, scans/<name>/..."""
    root = Path(argv[0])
    for kind in DAMAGE:
        d = root / "bcc" / re.sub(r"[^A-Za-z0-9.]+", "-", kind)
        d.mkdir(parents=True)
        damaged_file(kind, d / "v.bcc.zarr")
    for name, (make, _) in SCANS.items():
        d = root / "scans" / re.sub(r"[^A-Za-z0-9.]+", "-", name)
        d.mkdir(parents=True)
        make(d)
    print(f"wrote {len(DAMAGE)} damaged BCC files and {len(SCANS)} bad scans under {root}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

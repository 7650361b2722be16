"""Every command over every input of the bad-input corpus (tests/support/corpus.py; issue 13,
item 13): exit 2 with one `bcl: error:` line and no traceback, nothing written, the input
untouched (a digest of every byte of it, before and after); the API (`read_scan`,
`bcl.load`) raises a ValueError. Run in-process (bcl.cli.main, what `bcl` runs), so the
whole corpus takes seconds; tests/support/cli.py's subprocess runs cover the process
boundary elsewhere."""
import hashlib
from pathlib import Path

import pytest

import bcl
import bcl.cli
from bcl.files.readers import read_scan
from support.corpus import DAMAGE, READABLE, SCANS, damaged_file


def digest(path: Path) -> str:
    """Every file's relative name and bytes under `path` (or of the file itself)."""
    h = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    for p in files:
        h.update(str(p.relative_to(path) if path.is_dir() else p.name).encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def listing(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def refused(argv: list[str], inp: Path, work: Path, capsys, words: str) -> None:
    """`bcl ARGV` exits 2 with one line holding `words`, writes nothing, keeps `inp`."""
    before, files = digest(inp), listing(work)
    capsys.readouterr()
    assert bcl.cli.main(argv) == 2, argv
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("bcl: error:"), (argv, err)
    assert "Traceback" not in err and words in err, (argv, words, err)
    assert digest(inp) == before, f"{argv}: the input changed"
    assert listing(work) == files, f"{argv}: left {sorted(listing(work) - files)}"


COMMANDS_ON_SCANS = {
    "convert": lambda inp, w: ["convert", str(inp), str(w / "o.bcc.zarr")],
    "convert out of core": lambda inp, w: ["convert", str(inp), str(w / "o.bcc.zarr"),
                                           "--out-of-core"],
}

COMMANDS_ON_FILES = {
    "render": lambda inp, w: ["render", str(inp), "--out", str(w / "f.png"), "--size", "8x8"],
    "report": lambda inp, w: ["report", "--datasets", str(inp), "--quick", "--out",
                              str(w / "rep")],
    "info --check": lambda inp, w: ["info", str(inp), "--check"],
}


@pytest.mark.parametrize("command", COMMANDS_ON_SCANS)
@pytest.mark.parametrize("name", SCANS)
def test_every_bad_scan_is_refused_in_one_line(name, command, tmp_path, capsys):
    make, words = SCANS[name]
    work = tmp_path / "work"
    work.mkdir()
    inp = make(work)
    refused(COMMANDS_ON_SCANS[command](inp, work), inp, work, capsys, words)
    if name not in READABLE:
        with pytest.raises(ValueError, match="."):
            read_scan(inp)


# what `bcl info --check` says where it differs from loading: a huge claimed shape is the
# chunk files it lacks (counted from the disk, not walked through the claimed grid)
INFO_CHECK_WORDS = {"huge shape": "chunk files of array 'a/0' are missing"}


@pytest.mark.parametrize("command", COMMANDS_ON_FILES)
@pytest.mark.parametrize("kind", DAMAGE)
def test_every_damaged_file_is_refused_in_one_line(kind, command, tmp_path, capsys):
    words = DAMAGE[kind][1]
    if command == "info --check":   # reads slab by slab: no whole-volume memory check
        words = INFO_CHECK_WORDS.get(kind, words)
    work = tmp_path / "work"
    work.mkdir()
    inp = damaged_file(kind, work / "v.bcc.zarr")
    refused(COMMANDS_ON_FILES[command](inp, work), inp, work, capsys, words)
    with pytest.raises(ValueError, match="damaged|memory|version"):
        bcl.load(inp)


def test_the_corpus_script_writes_every_input(tmp_path):
    from support import corpus

    assert corpus.main([str(tmp_path / "c")]) == 0
    assert len(list((tmp_path / "c" / "bcc").iterdir())) == len(DAMAGE)
    assert len(list((tmp_path / "c" / "scans").iterdir())) == len(SCANS)

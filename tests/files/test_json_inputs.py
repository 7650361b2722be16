"""JSON files handed to bcl (a transfer function, a camera file, the zarr.json of an output
`--force` replaces) are read by one guarded reader: a deep nesting, a binary file and a
FIFO are each one `bcl: error:` line naming the file, exit 2, within seconds (they were a
RecursionError, a message without the file, and a hang). BCC files and zarr scans with such
metadata are in the bad-input corpus (tests/support/corpus.py)."""
import json
import os
import random

import numpy as np
import pytest

import bcl.cli
from bcl.files.jsonfile import MAX_DEPTH, nesting, read_json
from support.cli import one_line, run_bcl
from support.corpus import DEEP, good_file, replace_file

BAD = {   # kind -> (make(path), words the error holds)
    "deep": (lambda p: p.write_text(DEEP), "nests 100000 levels deep"),
    "binary": (lambda p: p.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256))),
               "is not JSON text (not UTF-8"),
    "fifo": (lambda p: os.mkfifo(p), "is a pipe (FIFO), not a regular file"),
}


def _tf(bad, tmp_path):
    return ["render", "--mode", "dvr", "--tf", str(bad), "--size", "8x8", "--out",
            str(tmp_path / "f.png")]


def _camera(bad, tmp_path):
    return ["render", "--camera", str(bad), "--out", str(tmp_path / "f.png")]


def _force(bad, tmp_path):
    np.save(tmp_path / "in.npy", np.zeros((4, 4, 4), np.float32))
    return ["convert", str(tmp_path / "in.npy"), str(bad.parent), "--force"]


ROLES = {"--tf": (_tf, "t.json", "transfer function"),
         "--camera": (_camera, "c.json", "camera file"),
         "convert --force": (_force, "out.bcc.zarr/zarr.json", "its metadata")}


@pytest.mark.parametrize("kind", BAD)
@pytest.mark.parametrize("role", ROLES)
def test_a_bad_json_file_is_one_line_naming_it(role, kind, tmp_path, capsys):
    argv_for, name, what = ROLES[role]
    make, words = BAD[kind]
    bad = tmp_path / name
    bad.parent.mkdir(exist_ok=True)
    make(bad)
    argv = argv_for(bad, tmp_path)
    if kind == "fifo":   # a fresh process with a timeout: a reader that blocks fails, not hangs
        done = run_bcl(*argv)
        code, err = done.returncode, done.stderr
    else:
        code, err = bcl.cli.main(argv), capsys.readouterr().err
    assert code == 2
    one_line(err, words)
    assert f"{what} {bad}" in err, err
    assert not (tmp_path / "f.png").exists()


@pytest.mark.parametrize("command", ["upgrade", "info --check"])
def test_a_fifo_inside_a_volume_is_refused_not_waited_on(command, tmp_path):
    """`bcl upgrade` and `bcl info --check` of a file whose b/0/zarr.json is a FIFO (zarr
    would block opening it): one line naming it, exit 2 (a fresh process with a timeout)."""
    path = good_file(tmp_path / "v.bcc.zarr")
    replace_file(path / "b" / "0" / "zarr.json", "fifo")
    done = run_bcl(*command.split()[:1], str(path), *command.split()[1:])
    assert done.returncode == 2
    one_line(done.stderr, "b/0/zarr.json is a pipe (FIFO), not a regular file")


def _random_json(rng: random.Random, depth: int):
    """A random JSON value nesting exactly `depth` deep, with brackets inside its strings."""
    if depth == 0:
        return rng.choice([1, "a[b", "]]}", '\\"[', None, 2.5])
    inner = [_random_json(rng, depth - 1)] + [_random_json(rng, rng.randrange(depth))
                                               for _ in range(rng.randrange(3))]
    if rng.random() < 0.5:
        return inner
    return {f"k{i}[{{": v for i, v in enumerate(inner)}


def test_nesting_counts_as_the_parse_does():
    rng = random.Random(5)
    for depth in range(12):
        value = _random_json(rng, depth)
        assert nesting(json.dumps(value).encode()) == depth, value


def test_the_size_and_depth_bounds(tmp_path):
    p = tmp_path / "x.json"
    p.write_text(json.dumps({"a": [1] * 100}))
    with pytest.raises(ValueError, match="x.json is larger than"):
        read_json(p, "thing", max_bytes=100)
    assert read_json(p, "thing") == {"a": [1] * 100}
    p.write_text("[" * MAX_DEPTH + "]" * MAX_DEPTH)
    assert nesting(p.read_bytes()) == MAX_DEPTH and read_json(p, "thing")
    p.write_text("[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1))
    with pytest.raises(ValueError, match=f"thing {p} nests {MAX_DEPTH + 1} levels deep"):
        read_json(p, "thing")
    with pytest.raises(ValueError, match="folder, not a regular file"):
        read_json(tmp_path, "thing")


HUGE = 10**400   # an integer beyond float's range: JSON allows any (it was an OverflowError)


@pytest.mark.parametrize("spec", [
    {"colormap": "gray", "opacity": [[0, 0], [1, 1]], "value_range": [0, HUGE]},
    {"colormap": "gray", "opacity": [[0, 0], [HUGE, 1]]},
    {"colormap": "gray", "opacity": [[0, 0], [1, 1]], "reference_step": HUGE},
    {"table": [[0, 0, 0, 0], [1, 1, 1, HUGE]], "value_range": [0, 1]}],
    ids=["value_range", "opacity", "reference_step", "table"])
def test_a_transfer_function_with_an_integer_beyond_float_s_range_is_one_line(spec, tmp_path,
                                                                           capsys):
    bad = tmp_path / "t.json"
    bad.write_text(json.dumps(spec))
    assert bcl.cli.main(_tf(bad, tmp_path)) == 2
    err = capsys.readouterr().err
    one_line(err, f"transfer function {bad}")
    assert not (tmp_path / "f.png").exists()

"""No lost data: what --force may replace, Ctrl-C and SIGKILL at any moment, full disks,
report frames kept inside --out (issue 13, items 1-4 and 16)."""
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import bcl
import bcl.cli
from bcl.files.atomic import atomic_directory
from bcl.files.lattice_file.output import check_replaceable
from support.cli import interruptible_bcl

DATA = np.random.default_rng(3).random((6, 7, 8)).astype(np.float32)


def snapshot(folder: Path) -> dict:
    """Every path under `folder` (hidden ones included) with its bytes, or its kind."""
    out = {}
    for p in sorted(folder.rglob("*")):
        key = str(p.relative_to(folder))
        if p.is_symlink():
            out[key] = ("link", os.readlink(p))
        elif p.is_file():
            out[key] = p.read_bytes()
        else:
            out[key] = "dir" if p.is_dir() else "special"
    return out


def convert(*args) -> int:
    return bcl.cli.main(["convert", *map(str, args), "--no-progress"])


def one_error_line(capsys, words: str) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("bcl: error:") and words in err, err
    return err


# -- 1. what --force may replace -------------------------------------------------------------

def test_force_never_replaces_the_folder_that_holds_the_input(tmp_path, capsys):
    precious = tmp_path / "precious"
    precious.mkdir()
    np.save(precious / "scan.npy", DATA)
    (precious / "notes.txt").write_text("years of work")
    before = snapshot(tmp_path)
    assert convert(precious / "scan.npy", precious, "--force") == 2
    one_error_line(capsys, "holds the input")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("kind", ["folder of other files", "file", "bcl volume plus a file",
                                  "fifo"])
def test_force_replaces_only_a_bcc_file(kind, tmp_path, capsys):
    np.save(tmp_path / "v.npy", DATA)
    out = tmp_path / "out"
    if kind == "folder of other files":
        out.mkdir()
        (out / "thesis.tex").write_text("keep me")
    elif kind == "file":
        out.write_text("keep me")
    elif kind == "bcl volume plus a file":
        bcl.save(bcl.datasets.marschner_lobb(4), out)
        (out / "thesis.tex").write_text("keep me")
    else:
        os.mkfifo(out)
    before = snapshot(tmp_path)
    assert convert(tmp_path / "v.npy", out, "--force") == 2
    one_error_line(capsys, "--force replaces only a lattice file")
    assert snapshot(tmp_path) == before
    with pytest.raises(ValueError, match="replaces only a lattice file"):
        bcl.save(bcl.datasets.marschner_lobb(4), out, force=True)
    assert snapshot(tmp_path) == before


def test_force_replaces_a_bcc_file_and_leaves_nothing_else(tmp_path):
    np.save(tmp_path / "v.npy", DATA)
    bcl.save(bcl.datasets.marschner_lobb(4), tmp_path / "out.bcc.zarr")
    assert convert(tmp_path / "v.npy", tmp_path / "out.bcc.zarr", "--force") == 0
    assert bcl.load(tmp_path / "out.bcc.zarr").shape == DATA.shape
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.bcc.zarr", "v.npy"]


@pytest.mark.parametrize("force", [False, True])
def test_a_symlink_output_is_refused(force, tmp_path, capsys):
    np.save(tmp_path / "v.npy", DATA)
    target = tmp_path / "elsewhere"
    bcl.save(bcl.datasets.marschner_lobb(4), target)
    (tmp_path / "link.bcc.zarr").symlink_to(target)
    before = snapshot(tmp_path)
    assert convert(tmp_path / "v.npy", tmp_path / "link.bcc.zarr", *(["--force"] * force)) == 2
    one_error_line(capsys, "symbolic link")
    assert snapshot(tmp_path) == before


def test_what_appears_at_the_output_while_writing_is_checked_again(tmp_path):
    out = tmp_path / "o.bcc.zarr"
    with pytest.raises(ValueError, match="holds other things"):
        with atomic_directory(out, check_replaceable) as tmp:
            tmp.mkdir()
            (tmp / "zarr.json").write_text("{}")
            out.mkdir()
            (out / "thesis.tex").write_text("appeared meanwhile")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.bcc.zarr"]
    assert (out / "thesis.tex").read_text() == "appeared meanwhile"


def test_a_killed_writer_leaves_nothing_the_next_run_does_not_clean(tmp_path):
    """SIGKILL cannot be caught: a hidden partial folder may stay. The next write of the same
    output removes it (its process is gone); an old copy set aside is put back if the
    output is missing (killed between the two renames)."""
    np.save(tmp_path / "v.npy", DATA)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (tmp_path / f".o.bcc.zarr.partial-{dead.pid}-0123abcd").mkdir()
    bcl.save(bcl.datasets.marschner_lobb(4), tmp_path / f".p.bcc.zarr.old-{dead.pid}-0123abcd")
    assert convert(tmp_path / "v.npy", tmp_path / "o.bcc.zarr") == 0
    assert convert(tmp_path / "v.npy", tmp_path / "p.bcc.zarr") == 2      # put back: it exists
    assert bcl.load(tmp_path / "p.bcc.zarr").shape == (4, 4, 4)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.bcc.zarr", "p.bcc.zarr", "v.npy"]


def test_a_file_writer_sweeps_only_files_a_folder_writer_only_folders(tmp_path):
    """A dead writer's leftovers are swept only in the kind that writer makes: an image's
    writer removes a stale partial *file*, never a user's folder that carries such a name
    (with their files in it), nor a link; a folder's writer likewise leaves files alone."""
    from bcl.files.atomic import sweep_stale

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".f.png.partial-{dead.pid}-0123abcd.png"
    stale.write_bytes(b"half an image")
    folder = tmp_path / f".f.png.old-{dead.pid}-89abcdef.png"
    folder.mkdir()
    (folder / "keep").write_text("a user's file")
    link = tmp_path / f".f.png.partial-{dead.pid}-01234567.png"
    link.symlink_to(tmp_path / "elsewhere")
    assert sweep_stale(tmp_path / "f.png") == [stale]
    assert (folder / "keep").read_text() == "a user's file" and link.is_symlink()
    lone = tmp_path / f".o.bcc.zarr.partial-{dead.pid}-0123abcd"
    lone.write_text("not a folder")
    assert sweep_stale(tmp_path / "o.bcc.zarr", folders=True) == [] and lone.exists()


# -- 2. Ctrl-C and SIGKILL at any moment -----------------------------------------------------

def _run_and_signal(args, cwd: Path, delay: float, sig: int):
    proc = subprocess.Popen(interruptible_bcl(*args), cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    return proc.returncode, err


@pytest.fixture(scope="module")
def big_scan(tmp_path_factory):
    folder = tmp_path_factory.mktemp("big")
    np.save(folder / "scan.npy", np.random.default_rng(0).random((128, 128, 128), np.float32))
    return folder / "scan.npy"


@pytest.mark.parametrize("mode", ["--in-memory", "--out-of-core"])
def test_ctrl_c_at_any_moment_leaves_nothing_and_says_one_line(mode, big_scan, tmp_path):
    args = ["convert", str(big_scan), "o.bcc.zarr", mode, "--chunk", "32", "--no-progress"]
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "bcl.cli", *args], cwd=tmp_path, check=True,
                   capture_output=True)
    whole = time.perf_counter() - t0
    shutil.rmtree(tmp_path / "o.bcc.zarr")
    interrupted = 0
    for fraction in (0.3, 0.5, 0.7, 0.85):
        rc, err = _run_and_signal(args, tmp_path, fraction * whole, signal.SIGINT)
        left = sorted(p.name for p in tmp_path.iterdir())
        said = err.strip() == "bcl: interrupted; no output was left behind"
        whole_said = err.strip() == "bcl: interrupted; written whole before it: o.bcc.zarr"
        # 130, or killed by the SIGINT Python re-raises when an interrupt lands as it ends:
        # a shell shows both as 130.
        if (rc == 130 and not whole_said) or (rc == -signal.SIGINT and said):
            interrupted += 1
            assert said, err[-2000:]
            assert left == []
        else:   # the signal came after the work (or during its last rename: said so)
            assert rc in (0, 130, -signal.SIGINT) and left == ["o.bcc.zarr"], (rc, err[-2000:])
            assert bcl.load(tmp_path / "o.bcc.zarr").shape == (128, 128, 128)
            shutil.rmtree(tmp_path / "o.bcc.zarr")
    assert interrupted >= 2, "the interrupts all came too late to test anything"


# -- 3. full disks ---------------------------------------------------------------------------

@pytest.fixture
def small_disk(tmp_path):
    """A 400 KiB tmpfs (needs root and mount rights; otherwise the test is skipped, saying
    so)."""
    disk = tmp_path / "disk"
    disk.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("a full-disk test needs root to mount a small tmpfs")
    got = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=400k", "tmpfs", str(disk)],
                         capture_output=True, text=True)
    if got.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {got.stderr.strip()}")
    try:
        yield disk
    finally:
        subprocess.run(["umount", str(disk)], check=False)


def fill(disk: Path, leave_kib: int) -> None:
    free = shutil.disk_usage(disk).free
    with open(disk / "filler", "wb") as fh:
        fh.write(b"\0" * max(free - leave_kib * 1024, 0))


@pytest.mark.parametrize("name", ["frame.png", "frame.jpg", "frame.exr", "frame.tif"])
def test_render_on_a_full_disk_fails_cleanly_and_keeps_the_old_file(name, small_disk, capsys):
    bcl.cli.main(["render", "--size", "48x48", "--out", str(small_disk / name)])
    capsys.readouterr()
    fill(small_disk, 24)
    before = snapshot(small_disk)
    assert bcl.cli.main(["render", "--size", "400x400", "--out", str(small_disk / name)]) == 2
    one_error_line(capsys, f"cannot write {small_disk / name}")
    assert snapshot(small_disk) == before        # the old frame intact, no hidden leftover


@pytest.mark.parametrize("extra", [[], ["--levels", "3"]], ids=["plain", "pyramid"])
def test_convert_on_a_full_disk_fails_cleanly(extra, small_disk, tmp_path, capsys):
    np.save(tmp_path / "v.npy", np.random.default_rng(1).random((48, 48, 48), np.float32))
    fill(small_disk, 64)
    before = snapshot(small_disk)
    assert convert(tmp_path / "v.npy", small_disk / "o.bcc.zarr", *extra) == 2
    capsys.readouterr()
    assert snapshot(small_disk) == before


# -- 4. report frames stay inside --out ------------------------------------------------------

def test_report_frames_of_a_file_dataset_stay_inside_out(tmp_path, monkeypatch, capsys):
    data = tmp_path / "data" / "sub"
    data.mkdir(parents=True)
    bcl.save(bcl.datasets.marschner_lobb(10), data / "x.bcc.zarr")
    before = snapshot(tmp_path / "data")
    monkeypatch.chdir(tmp_path)
    args = ["report", "--filters", "box-linear", "--size", "16x16", "--frames", "1",
            "--points", "500", "--no-progress"]
    for spec, out in ((f"{data / 'x.bcc.zarr'}:0.5", "abs"), ("data/sub/x.bcc.zarr", "rel")):
        assert bcl.cli.main([*args, "--datasets", spec, "--out", out]) == 0, capsys.readouterr()
        assert (tmp_path / out / "frames" / "x.bcc.zarr_box-linear.png").is_file()
    assert snapshot(tmp_path / "data") == before


def test_an_interrupt_deferred_past_a_rename_names_what_was_written(tmp_path, monkeypatch,
                                                                     capsys):
    """Ctrl-C during a rename waits for it (deferred_interrupt): the command then stops with
    its output whole, and the line says so instead of 'no output was left behind'."""
    from bcl.cli import info
    from bcl.cli.main import main
    from bcl.files import atomic

    out = tmp_path / "o.txt"

    def interrupted_after_writing(args):
        atomic.write_text(out, "whole")
        raise KeyboardInterrupt

    monkeypatch.setattr(info, "run", interrupted_after_writing)
    assert main(["info"]) == 130
    assert capsys.readouterr().err.strip() == \
        f"bcl: interrupted; written whole before it: {out}"
    assert out.read_text() == "whole"
    monkeypatch.setattr(info, "run", lambda args: (_ for _ in ()).throw(KeyboardInterrupt))
    assert main(["info"]) == 130   # a new command starts with nothing written
    assert capsys.readouterr().err.strip() == "bcl: interrupted; no output was left behind"


def test_the_record_of_written_outputs_stays_small(tmp_path, monkeypatch, capsys):
    """A long-lived process (a viewer writing snapshots all day) keeps only the last few
    names it put in place, with their count: the interrupt line names the last three and
    how many there were in all, and memory does not grow with every write."""
    from bcl.cli import info
    from bcl.cli.main import main
    from bcl.files import atomic

    outs = [tmp_path / f"o{i}.txt" for i in range(50)]

    def interrupted_after_writing(args):
        for out in outs:
            atomic.write_text(out, out.name)
        raise KeyboardInterrupt

    monkeypatch.setattr(info, "run", interrupted_after_writing)
    assert main(["info"]) == 130
    last = ", ".join(str(p) for p in outs[-3:])
    assert capsys.readouterr().err.strip() == \
        f"bcl: interrupted; written whole before it: {last} ({len(outs)} in all)"
    assert len(atomic.placed.last) == 3 and atomic.placed.count == len(outs)

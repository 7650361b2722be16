"""The `bcl` console script."""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bcl
import bcl.cli
from bcl.filters.registry import filters_for
from support.cli import bcl_argv, one_line


def test_info_lists_devices_and_limits(capsys):
    assert bcl.cli.main(["info"]) == 0
    out = capsys.readouterr().out
    assert "image3d max" in out and "max alloc" in out


def test_demo_prints_every_filter_with_finite_errors(capsys):
    assert bcl.cli.main(["demo", "--n", "12", "--points", "2000"]) == 0
    out = capsys.readouterr().out
    lines = {
        ln.split()[0]: ln.split() for ln in out.splitlines() if ln and ln.split()[0] in bcl.FILTERS
    }
    assert set(lines) == set(bcl.FILTERS)
    for cols in lines.values():
        rmse, max_err = float(cols[2]), float(cols[3])
        assert 0 < rmse <= max_err < 1


def test_demo_bad_argument_is_one_line_error(capsys):
    assert bcl.cli.main(["demo", "--n", "1"]) == 2
    assert "error" in capsys.readouterr().err


def test_console_script_installed():
    script = Path(sys.executable).parent / "bcl"  # installed beside the venv's python
    out = subprocess.run([str(script), "--help"], capture_output=True, text=True, check=True).stdout
    assert "demo" in out and "info" in out


def _same_file_outputs(folder: Path, how: str) -> tuple[Path, Path]:
    """--out and --depth that name one file in `folder`, spelt `how`."""
    out = folder / "same.exr"
    if how == "same name":
        return out, out
    if how == "dotted path":
        (folder / "sub").mkdir()
        return out, folder / "sub" / ".." / "." / "same.exr"
    if how == "link to a file not yet written":
        (folder / "link.exr").symlink_to("same.exr")
        return out, folder / "link.exr"
    out.write_bytes(b"an existing frame")            # "hard link": needs the file to exist
    (folder / "hard.exr").hardlink_to(out)
    return out, folder / "hard.exr"


@pytest.mark.parametrize("how", ["same name", "dotted path", "link to a file not yet written",
                                 "hard link"])
def test_render_refuses_out_and_depth_that_name_one_file(tmp_path, capsys, how):
    from support.cli import one_line

    out, depth = _same_file_outputs(tmp_path, how)
    before = {p: (p.is_symlink(), p.read_bytes() if p.is_file() else None)
              for p in tmp_path.rglob("*")}
    assert bcl.cli.main(["render", "--size", "40x30", "--out", str(out), "--depth",
                         str(depth)]) == 2
    captured = capsys.readouterr()
    one_line(captured.err, "name the same file")
    assert "--out" in captured.err and "--depth" in captured.err and "wrote" not in captured.out
    assert {p: (p.is_symlink(), p.read_bytes() if p.is_file() else None)
            for p in tmp_path.rglob("*")} == before


def test_render_writes_png_and_exr_depth(tmp_path, capsys):
    from bcl.files.images import read_image

    png, exr = tmp_path / "f.png", tmp_path / "d.exr"
    assert bcl.cli.main(["render", "--size", "40x30", "--out", str(png), "--depth", str(exr)]) == 0
    img, depth = read_image(png), read_image(exr)[..., 0]
    assert img.shape == (30, 40, 4) and depth.shape == (30, 40)
    api_img, api_depth = bcl.render(
        bcl.datasets.marschner_lobb(64),
        "box-linear",
        camera=bcl.Camera.framing(((-1, 1),) * 3),
        size=(40, 30),
        return_depth=True,
    )
    np.testing.assert_array_equal(np.isinf(depth), np.isinf(api_depth))
    np.testing.assert_allclose(
        depth[np.isfinite(depth)], api_depth[np.isfinite(api_depth)], rtol=1e-6
    )
    np.testing.assert_allclose(
        img, np.round(np.clip(api_img, 0, 1) * 255) / 255, atol=1 / 255 + 1e-6
    )


def test_render_all_filters_sheet(tmp_path, capsys, monkeypatch):
    """An about-square grid of labelled tiles, each bcl.render's frame at --size, in the
    order analytic then the lattice's filters, with one progress line per filter. The
    lattice's filters are cut to three here: the sheet's arithmetic is the same for any
    count, and each filter's render program takes seconds to build on two cores (every
    filter's renders are checked in tests/rendering)."""
    import bcl.filters.registry as registry
    from bcl.files.images import read_image

    listed = filters_for("bcc")
    monkeypatch.setattr(registry, "filters_for", lambda lattice: listed[:3])
    out, (w, h), label = tmp_path / "sheet.png", (32, 24), 28
    assert bcl.cli.main(["render", "--all-filters", "--size", f"{w}x{h}", "--out", str(out)]) == 0
    names = ["analytic", *listed[:3]]
    columns = math.ceil(math.sqrt(len(names)))
    rows = math.ceil(len(names) / columns)
    assert rows in (columns - 1, columns)   # about square
    sheet = read_image(out)
    assert sheet.shape[:2] == (rows * (label + h), columns * w)
    ml = bcl.datasets.marschner_lobb(64)
    camera = bcl.Camera.framing(ml.bounds, 30, 20)
    for i in range(len(names)):
        name = names[i]
        img = bcl.render(ml, name, iso=0.5, camera=camera, size=(w, h))
        want = np.clip(img[..., :3] + (1 - img[..., 3:]) * 0.08, 0, 1)
        top, left = (i // columns) * (label + h) + label, (i % columns) * w
        tile = sheet[top:top + h, left:left + w, :3]
        assert np.abs(tile - want).max() <= 1 / 255 + 1e-6, name
    err = capsys.readouterr().err.splitlines()
    assert [line.split(" (")[0] for line in err] == [f"bcl render: {n}" for n in names]


def test_render_unwritable_outputs_fail_before_work(tmp_path, capsys):
    assert bcl.cli.main(["render", "--out", str(tmp_path / "f.xyz")]) == 2
    assert "cannot write" in capsys.readouterr().err
    assert bcl.cli.main(["render", "--out", str(tmp_path / "no" / "f.png")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_render_bad_size_is_a_usage_error(capsys):
    with pytest.raises(SystemExit):
        bcl.cli.main(["render", "--size", "big"])
    assert "WIDTHxHEIGHT" in capsys.readouterr().err


def test_render_modes_write_what_the_api_renders(tmp_path):
    """dvr through a colormap or a JSON file, mip through a window: the files hold the API's
    frames (8-bit PNG, un-premultiplied on write and premultiplied again on read)."""
    from bcl.files.images import read_image

    ml = bcl.datasets.marschner_lobb(64)
    camera = bcl.Camera.framing(ml.bounds)
    tf = bcl.TransferFunction.from_colormap("bone", [(0.4, 0), (0.8, 0.6)])
    spec = tmp_path / "tf.json"
    tf.save(spec)
    runs = [(["--mode", "dvr", "--tf", "bone", "--opacity", "0.4:0,0.8:0.6"], dict(tf=tf)),
            (["--mode", "dvr", "--tf", str(spec)], dict(tf=tf)),
            (["--mode", "dvr", "--tf", str(spec), "--preintegrated"],
             dict(tf=tf, preintegrated=True)),
            (["--mode", "mip", "--window", "0.6,0.5"], dict(window=(0.6, 0.5)))]
    for i, (flags, settings) in enumerate(runs):
        out = tmp_path / f"f{i}.png"
        assert bcl.cli.main(["render", "--size", "40x30", "--out", str(out), *flags]) == 0
        mode = flags[1]
        want = bcl.render(ml, "box-linear", mode=mode, camera=camera, size=(40, 30), **settings)
        np.testing.assert_allclose(read_image(out), want, atol=2 / 255)
        assert want[..., 3].any()


@pytest.mark.parametrize("flags, words", [
    (["--mode", "dvr", "--iso", "0.3"], "--iso does not apply to --mode dvr"),
    (["--mode", "iso", "--tf", "bone"], "--tf does not apply"),
    (["--mode", "mip", "--shade"], "--shade does not apply"),
    (["--mode", "iso", "--preintegrated"], "--preintegrated does not apply"),
    (["--mode", "mip", "--opacity", "0:0,1:1"], "colormap --tf"),
    (["--mode", "mip", "--window", "0.5,0"], "positive width"),
    (["--mode", "dvr", "--tf", "no-such-map"], "unknown transfer function"),
    (["--mode", "dvr", "--tf", "missing.json"], "cannot read"),
])
def test_render_mode_mistakes_are_one_line_errors(flags, words, tmp_path, capsys):
    assert bcl.cli.main(["render", "--size", "8x8", "--out", str(tmp_path / "f.png"),
                         *flags]) == 2
    assert words in capsys.readouterr().err
    assert not (tmp_path / "f.png").exists()


@pytest.mark.parametrize("flags", [["--mode", "volume"], ["--mode", "mip", "--window", "1"],
                                   ["--mode", "dvr", "--opacity", "1:2:3"]])
def test_render_mode_usage_errors(flags, capsys):
    with pytest.raises(SystemExit):
        bcl.cli.main(["render", *flags])
    assert "error" in capsys.readouterr().err


@pytest.fixture(scope="module")
def ml_viewer():
    pytest.importorskip("bcl.viewer.core")
    from bcl.viewer.core import Viewer

    return Viewer(bcl.datasets.marschner_lobb(64), label="Marschner-Lobb 64^3 x 2")


def _snapshot(viewer, tmp_path, *messages):
    """A snapshot through the viewer's core after `messages` (set, orbit, zoom, ...)."""
    import json

    from bcl.viewer.messages import parse
    from bcl.viewer.snapshot import write_snapshot

    session = viewer.session()
    for msg in ({"type": "set", "size": [48, 40]}, *messages):
        session.handle(parse(json.dumps(msg)))
    return write_snapshot(viewer, session.state, tmp_path / "view.png")


@pytest.mark.parametrize("messages", [
    [{"type": "set", "filter": "dc-linear", "iso": 0.35}, {"type": "orbit", "dx": 25, "dy": -9}],
    [{"type": "set", "mode": "mip", "window": [0.6, 0.4]}, {"type": "zoom", "delta": -150}],
], ids=["iso", "mip"])
def test_render_camera_reproduces_a_snapshot(ml_viewer, tmp_path, messages):
    from support.png import decode_png

    image, meta = _snapshot(ml_viewer, tmp_path, *messages)
    out = tmp_path / "again.png"
    assert bcl.cli.main(["render", "--camera", str(meta), "--out", str(out)]) == 0
    want = decode_png(image.read_bytes())
    assert (want[..., 3] > 0).mean() > 0.1
    np.testing.assert_array_equal(decode_png(out.read_bytes()), want)


def test_render_camera_in_a_subprocess_reproduces_a_dvr_snapshot(ml_viewer, tmp_path, device):
    from support.png import decode_png

    image, meta = _snapshot(ml_viewer, tmp_path, {"type": "set", "mode": "dvr",
                                                  "tf": "viridis band", "filter": "cwb-cubic",
                                                  "params": {"lam": 0.25}},
                            {"type": "orbit", "dx": -40, "dy": 20}, {"type": "pan", "dx": 5,
                                                                      "dy": 3})
    out = tmp_path / "again.png"
    subprocess.run(bcl_argv("render", "--camera", str(meta), "--out", str(out), "--device",
                            device.name), check=True, capture_output=True)
    want = decode_png(image.read_bytes())
    assert 0 < want[..., 3].max() < 255
    np.testing.assert_array_equal(decode_png(out.read_bytes()), want)


CAMERA = '{"camera": {"eye": [3, 0, 0], "target": [0, 0, 0]}'
TF = '{"colormap": "gray", "opacity": [[0, 0], [1, 1]], "value_range": [0, 1]}'


@pytest.mark.parametrize("text, words", [
    ("{not json", "is not JSON"),
    ("[1]", "one JSON object"),
    ('{"mode": "iso"}', '"camera" must be'),
    ('{"camera": {"eye": [3, 0, 0]}}', '"camera" must be'),
    ('{"camera": {"eye": [3, 0], "target": [0, 0, 0]}}', "camera.eye must be [x, y, z]"),
    ('{"camera": {"eye": [NaN, 0, 0], "target": [0, 0, 0]}}', "NaN"),
    ('{"camera": {"eye": [0, 0, 3], "target": [0, 0, 0]}}', "up"),       # up parallel
    (CAMERA + ', "colour": 1}', "unknown keys colour"),
    (CAMERA + ', "mode": "dvr"}', 'mode dvr needs "tf"'),
    (CAMERA + ', "mode": "dvr", "iso": 0.5}', "does not take iso"),
    (CAMERA + ', "mode": "mip", "window": [0.5, 0]}', "width must be positive"),
    (CAMERA + ', "mode": "x"}', "unknown mode"),
    (CAMERA + ', "size": [5, 5]}', "size width"),
    (CAMERA + ', "mode": "dvr", "tf": {"colormap": "nope", "opacity": [[0, 0], [1, 1]]}}',
     "unknown colormap"),
    # the other declared settings a snapshot may hold, each checked by its declaration
    (CAMERA + ', "refine_steps": 1e9}', "refine_steps must be a whole number in [0, 64]"),
    (CAMERA + ', "refine": "no"}', "refine must be True or False"),
    (CAMERA + ', "termination_opacity": 0.5}', "does not take termination_opacity"),
    (CAMERA + ', "gradient_delta": -1}', "gradient_delta must be a positive length"),
    (CAMERA + ', "mode": "dvr", "tf": ' + TF + ', "shading": 1}', "shading must be true"),
])
def test_render_bad_camera_files_are_one_line_errors(tmp_path, capsys, text, words):
    path = tmp_path / "cam.json"
    path.write_text(text)
    assert bcl.cli.main(["render", "--camera", str(path), "--out", str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("bcl: error: camera file") and words in err
    assert not (tmp_path / "f.png").exists()


def test_render_camera_refuses_options_it_would_override(tmp_path, capsys):
    path = tmp_path / "cam.json"
    path.write_text(CAMERA + "}")
    for flags in (["--azimuth", "10"], ["--mode", "iso"], ["--size", "8x8"]):
        assert bcl.cli.main(["render", "--camera", str(path), *flags]) == 2
        assert f"drop {flags[0]}" in capsys.readouterr().err
    assert bcl.cli.main(["render", "--camera", str(tmp_path / "none.json")]) == 2
    assert "cannot read camera file" in capsys.readouterr().err


def test_a_warning_is_one_bcl_line(tmp_path):
    """An iso-value outside the data range renders an empty frame with one `bcl: warning:`
    line, not Python's file-and-source warning (a fresh process, as a user runs it)."""
    got = subprocess.run(bcl_argv("render", "--iso", "5", "--size", "16x16", "--out",
                                  str(tmp_path / "f.png")), capture_output=True, text=True)
    assert got.returncode == 0, got.stderr
    ours = [ln for ln in got.stderr.splitlines() if "empty" in ln]
    assert len(ours) == 1 and ours[0].startswith("bcl: warning:"), got.stderr
    assert "warnings.warn" not in got.stderr and "UserWarning" not in got.stderr


def test_the_cli_leaves_pythons_warning_format_as_it_was(capsys):
    import warnings

    before = warnings.formatwarning
    bcl.cli.main(["info"])
    capsys.readouterr()
    assert warnings.formatwarning is before


def test_a_scan_given_as_a_volume_file_says_to_convert_it(tmp_path, capsys):
    scan = tmp_path / "scan.npy"
    np.save(scan, np.zeros((4, 4, 4), np.float32))
    assert bcl.cli.main(["render", str(scan), "--size", "8x8", "--out",
                         str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err
    assert "bcl convert" in err and "No group found" not in err


def test_info_describes_and_checks_a_file(tmp_path, capsys):
    path = bcl.save(bcl.datasets.marschner_lobb(16), tmp_path / "m.bcc.zarr", levels=3)
    assert bcl.cli.main(["info", str(path), "--check"]) == 0
    out = capsys.readouterr().out
    assert "16 x 16 x 16" in out and "level 2             4 x 4 x 4" in out
    assert "6 arrays read" in out and "6 CRC-32s recorded, all match" in out
    chunk = next((path / "a" / "1").rglob("c/*/*/*"))
    chunk.write_bytes(chunk.read_bytes()[:-3] + b"xyz")   # a damaged chunk of level 1
    assert bcl.cli.main(["info", str(path)]) == 0        # metadata alone: fine
    capsys.readouterr()
    assert bcl.cli.main(["info", str(path), "--check"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("bcl: error:") and "a/1" in err and len(err.splitlines()) == 1
    assert bcl.cli.main(["info", "--check"]) == 2


def test_output_into_a_closed_pipe_ends_quietly_with_sigpipes_code():
    """stdout a pipe whose reader has gone (deterministic: the read end is closed before the
    child starts), with Python's usual block buffering (PYTHONUNBUFFERED removed): exit 141
    as a shell shows SIGPIPE, and nothing on stderr."""
    import os

    r, w = os.pipe()
    os.close(r)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    try:
        got = subprocess.run([sys.executable, "-m", "bcl.cli", "info"], stdout=w,
                             stderr=subprocess.PIPE, text=True, env=env)
    finally:
        os.close(w)
    assert got.returncode == 141 and got.stderr == "", got.stderr


@pytest.mark.parametrize("args, words", [
    (["render", "--view", "front"], "argument --view: invalid choice: 'front'"),
    (["render", "--size", "big"], "size must be WIDTHxHEIGHT"),
    (["render", "--colour", "red"], "unrecognized arguments: --colour"),
    (["convert"], "the following arguments are required"),
    (["rendr"], "invalid choice: 'rendr'"),
])
def test_usage_errors_are_one_line(args, words, capsys):
    # argparse's own errors follow bcl's convention: one `bcl: error:` line, exit 2, and
    # the way to the options (not the usage block above a `bcl render: error:` line)
    with pytest.raises(SystemExit) as done:
        bcl.cli.main(args)
    err = capsys.readouterr().err
    assert done.value.code == 2
    one_line(err, words)
    assert "--help lists the options" in err


@pytest.mark.parametrize("argv, runs", [(["info"], 1), (["info", "{file}"], 2),
                                        (["info", "{file}", "--check"], 1),
                                        (["demo", "--points", "3"], 1)])
def test_a_reader_that_stops_after_one_line_ends_quietly(argv, runs, tmp_path):
    """`bcl ... | head -1`, a real pipeline (head leaves after the first line, while bcl may
    still be writing): every command that prints more than a line exits 141 or 0 with
    nothing on stderr (it said `bcl: error: [Errno 32] Broken pipe`). Unbuffered
    (PYTHONUNBUFFERED=1, as the probe ran), so each line is its own write and a later one
    meets the closed pipe; `info FILE` raced (head may still be there): it is run twice."""
    import os
    import shlex

    path = tmp_path / "v.bcc.zarr"
    bcl.save(bcl.BCCVolume(np.ones((4, 4, 4)), np.ones((4, 4, 4))), path)
    line = " ".join(shlex.quote(a.replace("{file}", str(path))) for a in argv)
    err = tmp_path / "err"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    for _ in range(runs):
        got = subprocess.run(f"{shlex.quote(sys.executable)} -m bcl.cli {line} 2>{err} "
                             f"| head -1; exit ${{PIPESTATUS[0]}}", shell=True,
                             executable="/bin/bash", capture_output=True, text=True, env=env,
                             timeout=120)
        assert got.returncode in (0, 141) and err.read_text() == "", err.read_text()
        assert len(got.stdout.splitlines()) == 1

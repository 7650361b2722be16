"""Frames of an orbit on a dask.distributed cluster (bcl/rendering/many.py, `bcl render
--orbit N --out FOLDER --scheduler ADDRESS`): the same frames as a loop of Renderer.frame,
written whole as they arrive, and the bad input (a scheduler that does not answer, a folder
bcl did not fill, Ctrl-C) as one-line errors. Marschner-Lobb 16^3 x 2, box-linear iso in
buffer storage (test_bricks.py's program; the workers build the same one): no new program."""
import signal
import subprocess
import time

import numpy as np
import pytest

import bcl
from bcl.files.images import read_image, write_image
from bcl.rendering import many
from support.cli import interruptible_bcl, one_line

SIZE = (24, 20)
KW = dict(filter="box-linear", mode="iso", renderer_options=dict(storage="buffer"))


@pytest.fixture(scope="module")
def path(tmp_path_factory):
    p = tmp_path_factory.mktemp("many") / "ml.bcc.zarr"
    bcl.save(bcl.datasets.marschner_lobb(16), p)
    return p


@pytest.fixture(scope="module")
def volume(path):
    return bcl.load(path)


@pytest.fixture(scope="module")
def cameras(volume):
    return many.orbit_cameras(volume.bounds, 4, aspect=SIZE[0] / SIZE[1])


@pytest.fixture(scope="module")
def loop(volume, cameras):
    """The frames of a plain loop over Renderer.frame."""
    r = bcl.Renderer(volume, "box-linear", mode="iso", storage="buffer")
    return [r.frame(c, SIZE) for c in cameras]


@pytest.fixture(scope="module")
def client():
    import distributed

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as c:
        yield c


def test_a_local_cluster_renders_the_loops_frames_one_renderer_per_worker(
        client, path, volume, cameras, loop):
    """From the path (each worker reads the file once) and from a Volume (sent once)."""
    for source in (path, volume):
        frames = bcl.render_many(source, cameras, client=client, size=SIZE, **KW)
        assert len(frames) == len(loop)
        for got, want in zip(frames, loop):
            np.testing.assert_array_equal(got, want)
    assert loop[0][..., 3].any()
    counts = client.run(lambda: len(many._RENDERERS))
    assert len(counts) == 2 and all(n <= 2 for n in counts.values())   # one per source


def test_frames_are_written_into_the_folder_as_the_loop_writes_them(
        client, path, cameras, loop, tmp_path):
    out = tmp_path / "frames"
    written = bcl.render_many(path, cameras, client=client, out=out, size=SIZE, **KW)
    assert [p.name for p in written] == [f"frame_{k:04d}.png" for k in range(len(loop))]
    for k, (p, want) in enumerate(zip(written, loop)):
        np.testing.assert_array_equal(read_image(p), read_image(write_image(
            want, tmp_path / f"want{k}.png")))
    assert sorted(q.name for q in out.iterdir()) == sorted(
        [many.MARKER, *(p.name for p in written)])


def bcl_error(capsys, args: list[str], words: str) -> None:
    """`bcl ARGS` (in this process) exits 2 with one error line holding `words`."""
    import bcl.cli

    capsys.readouterr()
    assert bcl.cli.main(args) == 2
    one_line(capsys.readouterr().err, words)


def test_bcl_render_orbit_writes_the_frames_and_force_replaces_only_its_own(
        path, volume, tmp_path, capsys):
    import bcl.cli

    out = tmp_path / "orbit"
    args = ["render", str(path), "--orbit", "3", "--out", str(out), "--size", "24x20",
            "--storage", "buffer", "--iso", "0.4"]
    assert bcl.cli.main(args) == 0
    cameras = many.orbit_cameras(volume.bounds, 3, aspect=24 / 20)
    r = bcl.Renderer(volume, "box-linear", mode="iso", storage="buffer")
    for k, camera in enumerate(cameras):
        want = read_image(write_image(r.frame(camera, SIZE, iso=0.4), tmp_path / "w.png"))
        np.testing.assert_array_equal(read_image(out / f"frame_{k:04d}.png"), want)
    assert bcl.cli.main(args + ["--force"]) == 0
    bcl_error(capsys, args, "exists and is not empty; pass --force")
    (out / "notes.txt").write_text("mine")
    bcl_error(capsys, [*args, "--force"], "holds other things (notes.txt)")
    assert (out / "notes.txt").read_text() == "mine"
    (out / "notes.txt").unlink()
    (out / "frame_0000.png").unlink()
    (out / "frame_0000.png").mkdir()
    bcl_error(capsys, [*args, "--force"], "holds other things (frame_0000.png)")


def test_a_scheduler_that_does_not_answer_is_one_line_within_seconds(path, tmp_path, capsys):
    t0 = time.monotonic()
    bcl_error(capsys, ["render", str(path), "--orbit", "2", "--out", str(tmp_path / "f"),
                       "--scheduler", "tcp://127.0.0.1:9"],
              "--scheduler tcp://127.0.0.1:9: no dask scheduler answered within")
    assert time.monotonic() - t0 < many.SCHEDULER_TIMEOUT + 5
    assert not (tmp_path / "f").exists()


def test_ctrl_c_mid_orbit_leaves_only_whole_frames(path, tmp_path):
    out = tmp_path / "frames"
    child = subprocess.Popen(interruptible_bcl(
        "render", str(path), "--orbit", "400", "--out", str(out), "--size", "32x32",
        "--storage", "buffer"), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(list(out.glob("frame_*.png"))) < 2:
        time.sleep(0.05)
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=60)
    assert child.returncode == 130, err
    frames = sorted(out.glob("frame_*.png"))
    assert 2 <= len(frames) < 400
    for f in frames:
        assert read_image(f).shape[:2] == (32, 32)
    leftovers = [p.name for p in out.iterdir()
                 if p.name != many.MARKER and not many.FRAME_NAME.fullmatch(p.name)]
    assert leftovers == []


def test_bcl_render_cameras_from_json_writes_their_frames(path, volume, tmp_path, capsys):
    import json

    import bcl.cli

    cameras = [dict(eye=[3, 0.5, 1], target=[0, 0, 0]),
               dict(eye=[0.2, -3, 0.4], target=[0, 0.1, 0], up=[0, 0, 1], fov=40)]
    spec = tmp_path / "cameras.json"
    spec.write_text(json.dumps(cameras))
    out = tmp_path / "frames"
    assert bcl.cli.main(["render", str(path), "--cameras", str(spec), "--out", str(out),
                         "--size", "24x20", "--storage", "buffer", "--iso", "0.4"]) == 0
    r = bcl.Renderer(volume, "box-linear", mode="iso", storage="buffer")
    for k, cam in enumerate(cameras):
        want = write_image(r.frame(bcl.Camera(**cam), SIZE, iso=0.4), tmp_path / "w.png")
        np.testing.assert_array_equal(read_image(out / f"frame_{k:04d}.png"), read_image(want))


@pytest.mark.parametrize("text, words", [
    ("[]", "give a non-empty JSON list of cameras"),
    ('{"eye": [1, 0, 0]}', "give a non-empty JSON list of cameras, got dict"),
    ('[{"eye": [1, 0, 0]}]', "camera 0 must be"),
    ('[{"eye": [1, 0, 0], "target": [1, 0, 0]}]', "camera 0: eye and target coincide"),
    ('[{"eye": [NaN, 0, 0], "target": [0, 0, 0]}]', "NaN is not a number a camera may hold"),
    ("not json", "cameras file"),
])
def test_a_bad_cameras_file_is_one_line_naming_it(path, tmp_path, capsys, text, words):
    spec = tmp_path / "cameras.json"
    spec.write_text(text)
    bcl_error(capsys, ["render", str(path), "--cameras", str(spec), "--out",
                       str(tmp_path / "f")], words)
    assert not (tmp_path / "f").exists()


def test_a_worker_killed_mid_run_loses_no_frame(client, path, volume, tmp_path):
    """The first worker to start its second frame kills itself there (SIGKILL, mid-task):
    dask re-runs that frame and the ones it held on the other worker (or the one its nanny
    restarts), and every frame is written once, each the loop's."""
    import os

    cameras = many.orbit_cameras(volume.bounds, 8, aspect=SIZE[0] / SIZE[1])
    r = bcl.Renderer(volume, "box-linear", mode="iso", storage="buffer")
    marker = str(tmp_path / "killed")

    def kill_on_second_frame():
        """On a worker: its second frame, if no worker was killed yet, kills it."""
        from bcl.rendering.renderer import Renderer

        original, calls = Renderer.frame, []

        def frame(self, *args, **kwargs):
            calls.append(1)
            if len(calls) == 2:
                try:
                    fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
                except FileExistsError:
                    pass
                else:
                    os.write(fd, str(os.getpid()).encode())
                    os.close(fd)
                    os.kill(os.getpid(), signal.SIGKILL)
            return original(self, *args, **kwargs)

        Renderer.frame = frame

    client.run(kill_on_second_frame)
    arrivals = []
    out = tmp_path / "frames"
    written = bcl.render_many(path, cameras, client=client, out=out, size=SIZE,
                              progress=lambda done, total: arrivals.append(done), **KW)
    killed = int((tmp_path / "killed").read_text())
    assert killed not in client.run(os.getpid).values()          # that worker is gone
    assert arrivals == list(range(1, len(cameras) + 1))          # each frame once
    assert [p.name for p in written] == [f"frame_{k:04d}.png" for k in range(len(cameras))]
    for k, (p, camera) in enumerate(zip(written, cameras)):
        want = write_image(r.frame(camera, SIZE), tmp_path / f"want{k}.png")
        np.testing.assert_array_equal(read_image(p), read_image(want))

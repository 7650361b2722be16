"""Big frames in tiles: the same pixels as one launch, tiles sized from the measured speed,
a frame abandoned between tiles, and Ctrl-C of a big `bcl render` seen within a tile."""
import signal
import subprocess
import time

import numpy as np
import pytest

import bcl
from bcl.rendering import tiles
from bcl.rendering.renderer import Renderer
from support.cli import interruptible_bcl

W, H = 61, 23   # odd sides: the last tile ends inside a work-item's packet
CAMERA = bcl.Camera.orbit((0.1, 0, 0), azimuth=35, elevation=25, distance=4.0, fov=35)
TF = bcl.TransferFunction.from_colormap("viridis", [(0.3, 0.0), (0.5, 0.05), (0.7, 0.3)])
SETTINGS = {"iso": {}, "dvr": {"tf": TF}, "mip": {"window": (0.5, 1.0)}}


class OneGroup(tiles.Speed):
    """A speed whose every tile is one work-group (the smallest), whatever was measured."""

    def tile_samples(self) -> float:
        return 1.0


@pytest.fixture(scope="module")
def ml():
    return bcl.datasets.marschner_lobb(16)


def steps_of(renderer, **kw):
    """(the frame, how many steps it took) of renderer.frame_steps(**kw)."""
    steps, n = renderer.frame_steps(**kw), 0
    while True:
        try:
            next(steps)
        except StopIteration as stop:
            return stop.value, n + 1
        n += 1


@pytest.mark.parametrize("mode", ["iso", "dvr", "mip"])
@pytest.mark.parametrize("host_memory", [True, False], ids=["mapped", "read-back"])
def test_a_frame_in_tiles_is_the_one_launch_frame_bit_for_bit(ml, device, storage, mode,
                                                              host_memory, monkeypatch):
    """Every pixel and depth equal, in every mode and storage, with the image written in
    place (host memory) and read back tile by tile (as on a GPU)."""
    kw = dict(camera=CAMERA, size=(W, H), return_depth=True, **SETTINGS[mode])
    whole = Renderer(ml, mode=mode, device=device, storage=storage)
    monkeypatch.setattr(device, "host_memory", host_memory)
    (want, want_depth), launches = steps_of(whole, **kw)
    tiled = Renderer(ml, mode=mode, device=device, storage=storage)
    tiled.speed = OneGroup()
    (got, got_depth), steps = steps_of(tiled, **kw)
    group = (device.local_size or 64) * tiled.rays
    assert launches == 1 and steps == -(-W * H // group) > 2
    assert (want[..., 3] > 0).mean() > 0.2   # something to compare
    assert np.array_equal(got, want) and np.array_equal(got_depth, want_depth)


def test_tiles_cover_the_frame_in_groups_sized_from_the_measured_speed():
    speed = tiles.Speed(seconds_per_sample=1e-9)
    plan = tiles.TilePlan(items=2_000_000, group=64, samples_per_item=1000, speed=speed)
    assert not plan.whole
    # tile 0 runs at the speed given, tile 1 ten times as fast (rays that miss), tile 2 a
    # million times as slow, tile 3 (one group, 64000 samples) and the rest at the speed given
    seconds = {1: 0.02, 2: 1e6, 3: 64e-6}
    ranges, learnt = [], []
    for k, (start, stop) in enumerate(plan):
        ranges.append((start, stop))
        plan.took(seconds.get(k, 0.2))
        learnt.append(speed.seconds_per_sample)
    starts, stops = zip(*ranges)
    assert starts[0] == 0 and stops[-1] == -(-2_000_000 // 64) * 64 and starts[1:] == stops[:-1]
    assert all(s % 64 == 0 for s in starts)
    sizes = [b - a for a, b in ranges]
    assert sizes[0] == pytest.approx(tiles.TILE_SECONDS / 1e-9 / 1000, abs=64)   # 0.2 s
    assert learnt[0] == pytest.approx(0.2 / (sizes[0] * 1000))
    assert sizes[1] == pytest.approx(sizes[0], abs=64)
    assert sizes[2] == tiles.GROWTH * sizes[1]   # ten times as fast, grown by GROWTH only
    assert sizes[3] == 64                        # a million times as slow: one group
    assert sizes[4] == tiles.GROWTH * 64         # back to speed: grows again


def test_a_frame_predicted_within_two_tiles_is_one_launch():
    speed = tiles.Speed(seconds_per_sample=1e-9)   # a tile: 2e8 samples
    assert tiles.TilePlan(200, 64, 1e6, speed).whole
    assert not tiles.TilePlan(401, 64, 1e6, speed).whole
    assert list(tiles.TilePlan(200, 64, 1e6, speed)) == [(0, 256)]
    assert tiles.TilePlan(10, 8, 1e6, tiles.Speed()).whole   # unmeasured: FIRST_TILE_SAMPLES


def test_a_cancelled_frame_stops_after_the_tile_it_is_in(ml, device):
    renderer = Renderer(ml, mode="mip", device=device)
    renderer.speed = OneGroup()
    asked = []
    with pytest.raises(tiles.FrameCancelled):
        renderer.frame(CAMERA, (W, H), cancel=lambda: asked.append(1) or len(asked) == 2)
    assert len(asked) == 2
    full = renderer.frame(CAMERA, (W, H), cancel=lambda: False)   # not cancelled: whole
    assert np.array_equal(full, Renderer(ml, mode="mip", device=device).frame(CAMERA, (W, H)))


def test_ctrl_c_of_a_big_render_acts_within_seconds_and_leaves_no_file(tmp_path):
    """A frame of minutes (4000 x 4000 rays of ~3500 samples each): Ctrl-C once it renders
    ends it within a few tiles' time, with the one interrupted line, no image written."""
    args = ["render", "--size", "4000x4000", "--mode", "mip", "--step", "0.001",
            "--out", "big.png"]
    proc = subprocess.Popen(interruptible_bcl(*args), cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(5)   # started (import, build: ~2.5 s), rendering
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signal.SIGINT)
        t0 = time.perf_counter()
        _, err = proc.communicate(timeout=60)
        took = time.perf_counter() - t0
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 130 and err.strip() == \
        "bcl: interrupted; no output was left behind", err[-2000:]
    assert took < 3.0, f"Ctrl-C took {took:.1f} s to act"
    assert list(tmp_path.iterdir()) == []

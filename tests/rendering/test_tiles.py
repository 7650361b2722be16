"""Big frames in tiles: the same pixels as one launch, tiles sized from the measured speed,
a frame abandoned between tiles, and Ctrl-C of a big `bcl render` seen within a tile."""
import math
import signal
import subprocess
import time

import numpy as np
import pytest

import bcl
from bcl.rendering import tiles
from bcl.rendering.modes import check_settings
from bcl.rendering.renderer import Renderer
from support.cli import interruptible_bcl
from support.render_reference import clip, pixel_directions

W, H = 61, 23   # odd sides: the last tile ends inside a work-item's packet
CAMERA = bcl.Camera.orbit((0.1, 0, 0), azimuth=35, elevation=25, distance=4.0, fov=35)
TF = bcl.TransferFunction.from_colormap("viridis", [(0.3, 0.0), (0.5, 0.05), (0.7, 0.3)])
SETTINGS = {"iso": {}, "dvr": {"tf": TF}, "mip": {"window": (0.5, 1.0)}}


class Smallest(tiles.Speed):
    """A speed whose every tile is the smallest (a work-group per compute unit), whatever
    was measured."""

    def tile_samples(self) -> float:
        return 1.0


@pytest.fixture(scope="module")
def ml():
    return bcl.datasets.marschner_lobb(16)


def smallest_tile(renderer):
    """The pixels of the smallest tile: a work-group per compute unit."""
    dev = renderer.device
    return (dev.local_size or 64) * renderer.rays * dev.cl_device.max_compute_units


def smallest_tiles(renderer, width, height):
    """How many smallest tiles a frame takes: each a work-group per compute unit, rounded
    up to whole bands of packet rows (a band: one work-item per packet across the image)."""
    cols, rows = renderer.packet
    dev = renderer.device
    items = (dev.local_size or 64) * dev.cl_device.max_compute_units
    bands, bands_per_tile = math.ceil(height / rows), math.ceil(items / math.ceil(width / cols))
    return math.ceil(bands / bands_per_tile)


def sized(renderer):
    """(W, height): a frame of at least 3.5 smallest tiles."""
    return W, max(H, -(-7 * smallest_tile(renderer) // (2 * W)))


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
    whole = Renderer(ml, mode=mode, device=device, storage=storage)
    size = sized(whole)
    kw = dict(camera=CAMERA, size=size, return_depth=True, **SETTINGS[mode])
    monkeypatch.setattr(device, "host_memory", host_memory)
    (want, want_depth), launches = steps_of(whole, **kw)
    tiled = Renderer(ml, mode=mode, device=device, storage=storage)
    tiled.speed = Smallest()
    (got, got_depth), steps = steps_of(tiled, **kw)
    assert launches == 1 and steps == smallest_tiles(whole, *size) > 3
    assert (want[..., 3] > 0).mean() > 0.2   # something to compare
    assert np.array_equal(got, want) and np.array_equal(got_depth, want_depth)


@pytest.mark.parametrize("packet", [(1, 1), (4, 2)])
def test_tiles_cover_the_frame_in_bands_sized_from_the_measured_speed(packet):
    """Tiles of whole bands of packet rows (their pixels whole image rows), launched in
    whole groups, sized from the speed measured on the tiles before."""
    speed = tiles.Speed(seconds_per_sample=1e-9)
    rows = np.full(2000, 1000 * 1000.0)   # 2000 rows of 1000 rays of 1000 samples each
    cols, packet_rows = packet
    band = 1000 // cols   # the work-items of a band of packet rows
    plan = tiles.TilePlan(rows, width=1000, packet=packet, group=64, speed=speed,
                          min_groups=2)
    assert not plan.whole
    # tile 0 runs at the speed given, tile 1 ten times as fast (rays that miss), tile 2 a
    # million times as slow, the rest at the speed given
    seconds = {1: 0.02, 2: 1e6}
    ranges, learnt = [], []
    for k, (start, stop) in enumerate(plan):
        ranges.append((start, stop))
        plan.took(seconds.get(k, (stop - start) * cols * packet_rows * 1000 * 1e-9))
        learnt.append(speed.seconds_per_sample)
    starts, stops = zip(*ranges)
    assert starts[0] == 0 and stops[-1] == 2_000_000 // (cols * packet_rows)
    assert starts[1:] == stops[:-1] and all(s % band == 0 for s in starts)
    assert [plan.pixels(a, b) for a, b in ranges[:2]] == [
        (0, stops[0] // band * packet_rows * 1000),
        (stops[0] // band * packet_rows * 1000, stops[1] // band * packet_rows * 1000)]
    assert all(plan.launch_size(a, b) % 64 == 0 and 0 <= plan.launch_size(a, b) - (b - a) < 64
               for a, b in ranges)
    sizes = [(b - a) * cols * packet_rows for a, b in ranges]   # in pixels
    row = 1000 * packet_rows   # the pixels of a band
    assert sizes[0] == pytest.approx(tiles.TILE_SECONDS / 1e-9 / 1000, abs=row)   # 0.2 s
    assert learnt[0] == pytest.approx(1e-9)
    assert sizes[1] == pytest.approx(sizes[0], abs=row)
    # ten times as fast lowers the estimate by EASING only; a million times as slow raises
    # it at once, to the smallest tile (two groups, rounded up to a band); back at speed,
    # it eases down again
    assert learnt[1] == pytest.approx(tiles.EASING * learnt[0])
    assert sizes[2] == pytest.approx(sizes[1] / tiles.EASING, abs=row)
    assert sizes[3] == sizes[4] == -(-2 * 64 // band) * row
    assert learnt[4] == pytest.approx(tiles.EASING ** 2 * learnt[2])


@pytest.mark.parametrize("shape", [(17, 5), (1, 1), (5, 17), "tiled"])
def test_packets_cast_the_pixels_of_one_ray_per_work_item(ml, device, shape, monkeypatch):
    """The packets' pixel mapping (a packet over several rows, lanes past the right and
    bottom edges discarded, tiles of whole bands) against one ray per work-item: every
    pixel and depth equal, at odd sizes and in tiles."""
    packets = Renderer(ml, mode="iso", device=device, storage="buffer")
    if packets.rays == 1:
        pytest.skip("this device casts one ray per work-item: there are no packets")
    monkeypatch.setattr(device, "simd_width", None)
    one = Renderer(ml, mode="iso", device=device, storage="buffer")
    assert one.rays == 1 and one.packet == (1, 1) and packets.packet[1] > 1
    size = sized(packets) if shape == "tiled" else shape
    if shape == "tiled":
        packets.speed = one.speed = Smallest()
    kw = dict(camera=CAMERA, size=size, return_depth=True)
    (want, want_depth), (got, got_depth) = one.frame(**kw), packets.frame(**kw)
    assert (want[..., 3] > 0).any()
    assert np.array_equal(got, want) and np.array_equal(got_depth, want_depth)


@pytest.mark.parametrize("camera", [CAMERA, bcl.Camera.orbit((0, 0, 0), 0, 0, 1.5, fov=60)],
                         ids=["outside", "eye-near-the-box"])
def test_the_rows_work_is_each_rays_chord_over_the_step(ml, camera):
    """row_samples against every pixel's ray clipped by numpy (the documented pixel
    convention): the total within 3%; each row within 8% of the largest (rows between the
    4th rows it casts are interpolated: the silhouette's first rows are off by ~5%)."""
    w, h, step = 90, 70, 0.01
    renderer = Renderer(ml, mode="mip")
    o = np.asarray(ml.origin)
    view = renderer._view(camera, w, h, check_settings(
        "mip", {"step": step, "gradient_delta": step, "window": (0.5, 1.0)}, ml))
    got = tiles.row_samples(view)
    dirs = pixel_directions(camera.eye, camera.target, camera.up, camera.fov, w, h)
    t0, t1 = clip(np.asarray(camera.eye) - o, dirs.reshape(-1, 3),
                  [(lo - c, hi - c) for (lo, hi), c in zip(ml.bounds, o)])
    want = (np.maximum(t1 - t0, 0) / step + 1).reshape(h, w).sum(axis=1)
    assert want.max() > 10 * w   # rays through the volume
    assert got.sum() == pytest.approx(want.sum(), rel=0.03)
    assert np.abs(got - want).max() <= 0.08 * want.max()


def test_a_frame_predicted_within_two_tiles_is_one_launch():
    speed = tiles.Speed(seconds_per_sample=1e-9)   # a tile: 2e8 samples
    rows = np.full(10, 4e7)                        # 10 rows of 10 pixels, 4e8 samples
    assert tiles.TilePlan(rows, 10, (1, 1), 64, speed).whole
    assert list(tiles.TilePlan(rows, 10, (1, 1), 64, speed)) == [(0, 100)]
    assert list(tiles.TilePlan(rows, 10, (4, 2), 64, speed)) == [(0, 15)]   # 3 x 5 packets
    assert not tiles.TilePlan(np.r_[rows, 1e6], 10, (1, 1), 64, speed).whole
    assert tiles.TilePlan(rows / 10, 10, (1, 1), 64, tiles.Speed()).whole   # FIRST_TILE_SAMPLES


def test_tiles_launch_at_no_global_offset(ml, device, monkeypatch):
    """PoCL compiles a second copy of a kernel for launches at a non-zero global offset
    (seconds to minutes for a cubic filter, at a renderer's first frame in tiles): each
    tile passes its first work-item as the kernel's last argument instead."""
    r = Renderer(ml, device=device)
    r.speed = Smallest()
    calls, real = [], r._kernel

    class Recording:
        """The kernel, its launches recorded."""

        def __init__(self, kernel):
            self.kernel = kernel

        def __getattr__(self, name):
            return getattr(self.kernel, name)

        def __call__(self, queue, size, local, *args, **options):
            calls.append((options.get("global_offset"), int(args[-1]), size[0]))
            return self.kernel(queue, size, local, *args, **options)
    monkeypatch.setattr(r, "_kernel", lambda *variant: Recording(real(*variant)))
    r.frame(CAMERA, sized(r), iso=0.5)
    assert len(calls) == smallest_tiles(r, *sized(r)) > 3
    assert all(offset is None for offset, _, _ in calls)
    firsts = [first for _, first, _ in calls]
    assert firsts[0] == 0 and firsts == sorted(set(firsts))


def test_a_programs_first_launch_teaches_the_tiles_nothing(ml, device):
    """PoCL compiles a kernel at its first launch (seconds to minutes): timed as rendering,
    it made the next frames' tiles tiny. A program's later launches are learnt."""
    r = Renderer(ml, device=device)
    r.frame(CAMERA, (W, H), iso=0.5)
    assert r.speed.seconds_per_sample is None
    r.frame(CAMERA, (W, H), iso=0.5)
    learnt = r.speed.seconds_per_sample
    assert learnt is not None and 0 < learnt < math.inf
    r.frame(CAMERA, (W, H), iso=0.5, gradient="analytic")   # another program: its first
    assert r.speed.seconds_per_sample == learnt


def test_a_cancelled_frame_stops_after_the_tile_it_is_in(ml, device):
    renderer = Renderer(ml, mode="mip", device=device)
    renderer.speed = Smallest()
    asked = []
    with pytest.raises(tiles.FrameCancelled):
        renderer.frame(CAMERA, sized(renderer),
                       cancel=lambda: asked.append(1) or len(asked) == 2)
    assert len(asked) == 2
    full = renderer.frame(CAMERA, sized(renderer), cancel=lambda: False)   # not cancelled
    want = Renderer(ml, mode="mip", device=device).frame(CAMERA, sized(renderer))
    assert np.array_equal(full, want)


def test_ctrl_c_of_a_big_render_acts_within_seconds_and_leaves_no_file(tmp_path):
    """A frame of minutes (4000 x 4000 rays of ~3500 samples each): Ctrl-C once it renders
    ends it within a few tiles' time, with the one interrupted line, no image written."""
    args = ["render", "--size", "4000x4000", "--mode", "mip", "--step", "0.001",
            "--out", "big.png"]
    proc = subprocess.Popen(interruptible_bcl(*args, users_build=True), cwd=tmp_path,
                            stdout=subprocess.PIPE,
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

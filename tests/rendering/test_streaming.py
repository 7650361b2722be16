"""Streaming from the file (bcl/files/lattice_file/stream.py, bcl/rendering/bricks.py): a
volume file rendered brick by brick as its frames need them, the bricks kept on the device
between frames within the budget. Marschner-Lobb 16^3 x 2 saved by bcl.save, box-linear in
buffer storage, iso and mip's default builds (test_bricks.py's programs): no new program."""
import numpy as np
import pytest

import bcl
from bcl.files.lattice_file.stream import stream
from bcl.rendering.bricks import STREAM_SHARE, device_bytes

SIZE = (24, 20)
ORBIT = [bcl.Camera.framing(((-1, 1),) * 3, azimuth, 20) for azimuth in (0, 40, 80, 120)]


@pytest.fixture(scope="module")
def ml():
    return bcl.datasets.marschner_lobb(16)


@pytest.fixture(scope="module")
def path(ml, tmp_path_factory):
    p = tmp_path_factory.mktemp("stream") / "ml.bcc.zarr"
    bcl.save(ml, p)
    return p


def whole(ml, mode="iso") -> int:
    """The device bytes of the whole volume, samples and skipping grid."""
    return device_bytes(bcl.Renderer(ml, "box-linear", mode=mode, storage="buffer"), ml.shape)


def brick_bytes(renderer) -> list[int]:
    """The device bytes of each brick of the renderer's last plan."""
    return [device_bytes(renderer, tuple(hi - lo for lo, hi in b.data[::-1]))
            for b in renderer.bricks.last.bricks]


def test_a_streamed_volume_is_the_loaded_one_without_its_samples(ml, path):
    v = stream(path)
    assert type(v) is type(ml) and v.shape == ml.shape
    assert (v.spacing, v.origin, v.bounds) == (ml.spacing, ml.origin, ml.bounds)
    assert v.value_range == ml.value_range
    assert v.statistics.iso == pytest.approx(ml.statistics.iso)
    box = (slice(3, 9), slice(0, 5), slice(7, 16))
    for plane, want in zip(v.planes, ml.planes):
        np.testing.assert_array_equal(plane[box], want[box])


@pytest.mark.parametrize("mode", ["iso", "mip"])
def test_streamed_frames_equal_the_in_memory_bricked_ones(ml, path, mode):
    """The same bricks (a budget STREAM_SHARE times the in-memory one's) give the same frame,
    bit for bit, with depth."""
    budget = int(2.5 * whole(ml, mode))
    streamed = bcl.Renderer(stream(path), "box-linear", mode=mode, storage="buffer",
                            device_memory=budget)
    loaded = bcl.Renderer(ml, "box-linear", mode=mode, storage="buffer",
                          device_memory=budget // STREAM_SHARE)
    for camera in ORBIT[:2]:
        img, depth = streamed.frame(camera, SIZE, return_depth=True)
        want, want_depth = loaded.frame(camera, SIZE, return_depth=True)
        assert streamed.bricks.count == loaded.bricks.count >= 2
        assert want[..., 3].any()
        np.testing.assert_array_equal(img, want)
        np.testing.assert_array_equal(depth, want_depth)


def test_an_orbit_reads_each_brick_once_where_the_budget_holds_them(ml, path):
    v = stream(path)
    r = bcl.Renderer(v, "box-linear", mode="iso", storage="buffer",
                     device_memory=int(2.5 * whole(ml)))
    before = v.reads.boxes
    r.frame(ORBIT[0], SIZE)
    assert sum(brick_bytes(r)) <= r.bricks.cache       # all of them fit together
    first = v.reads.boxes - before
    assert first == len(v.planes) * r.bricks.count     # each brick's planes read once
    for camera in ORBIT[1:]:
        r.frame(camera, SIZE)
    assert v.reads.boxes - before == first             # the orbit read nothing more


def test_a_budget_below_the_bricks_rereads_within_it_and_a_read_is_one_brick(ml, path):
    """Bricks beyond the budget are let go least recently used first and read again when
    needed: the device holds at most the budget, and no read takes more than one brick's
    samples (host memory), never a whole plane."""
    v = stream(path)
    budget = int(2 * whole(ml))
    r = bcl.Renderer(v, "box-linear", mode="iso", storage="buffer", device_memory=budget)
    before, v.reads.largest = v.reads.boxes, 0   # from here: the frames' reads
    for camera in ORBIT[:2]:
        r.frame(camera, SIZE)
    assert sum(brick_bytes(r)) > budget
    assert v.reads.boxes - before > len(v.planes) * r.bricks.count   # some read again
    assert r.bricks.peak_bytes <= budget
    largest = max(np.prod([hi - lo for lo, hi in b.data]) for b in r.bricks.last.bricks)
    assert v.reads.largest == largest < v.planes[0].size


def test_a_chunk_that_does_not_decode_names_the_brick(ml, path, tmp_path):
    import shutil

    bad = tmp_path / "bad.bcc.zarr"
    shutil.copytree(path, bad)
    chunk = next(p for p in (bad / "a").rglob("*") if p.is_file() and p.name != "zarr.json")
    chunk.write_bytes(b"not a chunk")
    with pytest.raises(ValueError, match=r"bad.bcc.zarr is damaged: a chunk of array 'a.*' in "
                                         r"the box \[z, y, x\] = \[0\.\.\d+, 0\.\.\d+, 0\.\.\d+\]"):
        stream(bad)   # its range is read when opened, then a brick's chunks in a frame


def test_bcl_render_with_a_budget_streams_the_file(ml, path, tmp_path, monkeypatch):
    """`bcl render FILE --device-memory SIZE` never loads the volume whole, and draws the
    in-memory bricked frame."""
    import bcl.cli
    from bcl.files.images import read_image, write_image
    from bcl.files.lattice_file import read

    def no_load(*args, **kwargs):
        raise AssertionError("loaded whole")

    budget = int(2.5 * whole(ml, "mip"))
    monkeypatch.setattr(read, "load", no_load)
    out = tmp_path / "streamed.png"
    assert bcl.cli.main(["render", str(path), "--size", "24x20", "--mode", "mip",
                         "--storage", "buffer", "--out", str(out),
                         "--device-memory", str(budget)]) == 0
    monkeypatch.undo()
    camera = bcl.Camera.fit(ml.bounds, bcl.rendering.camera.orbit_direction(30, 20),
                            (0, 0, 1), 30, aspect=24 / 20)
    want = bcl.Renderer(ml, "box-linear", mode="mip", storage="buffer",
                        device_memory=budget // STREAM_SHARE).frame(camera, SIZE)
    np.testing.assert_array_equal(read_image(out), read_image(write_image(
        want, tmp_path / "want.png")))


def test_two_devices_share_the_streamed_bricks(ml, path, device):
    """Two sub-devices of the CPU (test_bricks.py's) draw a streamed volume's bricks, each
    keeping its own: the frame of one device, bit for bit (box-linear iso)."""
    from rendering.test_bricks import two_sub_devices

    budget = int(2.5 * whole(ml))
    one = bcl.Renderer(stream(path), "box-linear", mode="iso", storage="buffer",
                       device_memory=budget)
    two = bcl.Renderer(stream(path), "box-linear", mode="iso", storage="buffer",
                       device_memory=budget, devices=two_sub_devices(device))
    for camera in ORBIT[:2]:
        np.testing.assert_array_equal(two.frame(camera, SIZE), one.frame(camera, SIZE))
    assert len(two.bricks.drawn) == 2 and min(two.bricks.drawn) >= 1


def projected_pixels(camera, height, point, length) -> float:
    """Brute force: the image rows between `point` and `point` moved `length` along the
    camera's true up, through the pixel convention (row = (1 - y) * height / 2)."""
    f, _, u = camera.basis()
    eye = np.asarray(camera.eye, dtype=np.float64)
    tan = np.tan(np.radians(camera.fov) / 2)

    def row(p):
        d = np.asarray(p) - eye
        return (1 - (d @ u) / (d @ f) / tan) * height / 2

    return abs(row(point + length * u) - row(point))


@pytest.mark.parametrize("distance", [3.0, 12.0, 40.0, 200.0])
def test_the_level_chosen_is_the_coarsest_whose_voxel_covers_a_pixel(distance):
    """Against the projection of a voxel at the box's nearest point, on the view axis."""
    from bcl.rendering.levels import level_for

    bounds, spacing, height = ((-1, 1),) * 3, (0.02,) * 3, 32
    camera = bcl.Camera(eye=(distance, 0, 0), target=(0, 0, 0))
    k = level_for(camera, (32, height), bounds, spacing, 6)
    near = np.array([1.0, 0, 0])
    pixels = [projected_pixels(camera, height, near, 0.02 * 2 ** j) for j in range(7)]
    assert k == 0 or pixels[k] <= 1 + 1e-9
    assert k == 5 or pixels[k + 1] > 1 - 1e-9
    assert bcl.rendering.levels.level_for(bcl.Camera(eye=(0.5, 0, 0), target=(0, 0, 1)),
                                          (32, height), bounds, spacing, 6) == 0   # inside


def test_render_many_at_level_auto_reads_the_level_each_frame_needs(ml, tmp_path):
    """A far camera and a near one over a 2-level file: the far frame is level 1's (8^3
    x 2) frame, the near one level 0's."""
    p = tmp_path / "levels.bcc.zarr"
    bcl.save(ml, p, levels=2)
    from bcl.rendering.levels import level_for

    far = bcl.Camera(eye=(60.0, 0.5, 0.3), target=(0, 0, 0))
    near = bcl.Camera(eye=(2.5, 0.5, 0.3), target=(0, 0, 0))
    assert [level_for(c, SIZE, ml.bounds, ml.spacing, 2) for c in (far, near)] == [1, 0]
    frames = bcl.render_many(p, [far, near], size=SIZE, level="auto", filter="box-linear",
                             mode="mip", renderer_options=dict(storage="buffer"))
    for frame, camera, level in zip(frames, (far, near), (1, 0)):
        want = bcl.Renderer(bcl.load(p, level=level), "box-linear", mode="mip",
                            storage="buffer").frame(camera, SIZE)
        np.testing.assert_array_equal(frame, want)
    assert frames[0][..., 3].any()

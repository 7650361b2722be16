"""Bricked rendering (bcl/rendering/bricks.py): the frame of a volume drawn in bricks within a
device memory budget equals the whole volume's, the budget holds, and a bad budget is one
clear error. Marschner-Lobb 16^3 x 2 (rings through every brick face, its axis along the
edge where four bricks meet), buffer storage and each mode's default build (the programs
test_modes.py builds for every filter): no new program."""
import numpy as np
import pyopencl as cl
import pytest

import bcl
from bcl.rendering import bricks
from bcl.rendering.blocks import block_grid, distance_field
from support.cli import one_line, run_bcl
from support.coverage import tiered
from support.tolerances import BRICK_ROUNDING

SIZE = (24, 20)
CAMERAS = (None, bcl.Camera.framing(((-1, 1),) * 3, 110, -25),
           bcl.Camera(eye=(0.1, 0.05, 0.2), target=(1.0, 0.3, 0.2)))   # inside the volume
SETTINGS = {"iso": {}, "dvr": dict(termination_opacity=1.0), "mip": {}}


@pytest.fixture(scope="module")
def ml():
    return bcl.datasets.marschner_lobb(16)


def whole_bytes(volume) -> int:
    """The float32 buffer of both sub-lattices (the skipping grid comes on top)."""
    return sum(p.size for p in volume.planes) * 4


def both(volume, name, mode, camera, budget, **settings):
    """(whole, bricked) frames with depth, and the bricked renderer."""
    kw = dict(mode=mode, storage="buffer")
    whole = bcl.Renderer(volume, name, **kw).frame(camera, SIZE, return_depth=True, **settings)
    r = bcl.Renderer(volume, name, device_memory=budget, **kw)
    return whole, r.frame(camera, SIZE, return_depth=True, **settings), r


@pytest.mark.parametrize("name,mode", tiered(
    [(n, m) for n in ("box-linear", "bspline-cubic") for m in ("iso", "dvr", "mip")],
    lambda c: c[0] == "box-linear" or c[1] == "iso"))   # reach 2's ghost layers: iso first
def test_bricked_frames_equal_the_whole_volume(ml, name, mode):
    """Box-linear fetches at whole-number positions only: bit for bit in iso and mip; dvr
    and the cubic B-spline within float32 rounding (support/tolerances.py, BRICK_ROUNDING),
    iso's depth within its last bisection bracket. Three cameras: in front, oblique, and in
    the volume."""
    step = 0.5 * min(ml.spacing)
    for camera in CAMERAS:
        (img, depth), (bimg, bdepth), r = both(ml, name, mode, camera,
                                               int(0.6 * whole_bytes(ml)), **SETTINGS[mode])
        assert 2 <= r.bricks.count <= 8
        assert img[..., 3].any()
        np.testing.assert_array_equal(np.isinf(bdepth), np.isinf(depth))
        hit = np.isfinite(depth)
        if name == "box-linear" and mode != "dvr":
            np.testing.assert_array_equal(bimg, img)
            np.testing.assert_array_equal(bdepth, depth)
        else:
            np.testing.assert_allclose(bimg, img, rtol=0, atol=BRICK_ROUNDING)
            bracket = step / 2 ** 8 if mode == "iso" else 0.0
            np.testing.assert_allclose(bdepth[hit], depth[hit], rtol=0,
                                       atol=bracket + BRICK_ROUNDING)


def test_dvr_early_termination_adds_at_most_the_transmittance_left(ml):
    """A ray stops on its own brick's opacity: a brick behind adds at most what was left,
    1 - termination_opacity (support/tolerances.py); rays that stop do occur here."""
    (img, _), (bimg, _), _ = both(ml, "box-linear", "dvr", None, int(0.6 * whole_bytes(ml)),
                                  termination_opacity=0.9)
    assert img[..., 3].max() >= 0.9
    np.testing.assert_allclose(bimg, img, rtol=0, atol=0.1 + BRICK_ROUNDING)


class Counted(cl.Buffer):
    """A buffer that counts the bytes of the buffers alive (made through pyopencl.Buffer)."""
    live = peak = 0

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.bytes = self.size
        Counted.live += self.bytes
        Counted.peak = max(Counted.peak, Counted.live)

    def __del__(self):
        Counted.live -= self.bytes


def test_the_budget_holds_one_brick_at_a_time(ml, monkeypatch):
    """The device buffers alive during a bricked frame (counted as pyopencl makes and frees
    them) stay within the budget plus the frame's own: the image and depth buffers and the
    view. The whole volume is over the budget, and the renderer's own account agrees."""
    budget = int(0.6 * whole_bytes(ml))
    r = bcl.Renderer(ml, "box-linear", mode="iso", storage="buffer", device_memory=budget)
    w, h = SIZE
    frame = w * h * (16 + 4) + 1024                    # rgba, depth, view (under 1 KiB)
    monkeypatch.setattr(cl, "Buffer", Counted)
    Counted.live = Counted.peak = 0
    r.frame(None, SIZE)
    assert whole_bytes(ml) > budget
    assert Counted.peak <= budget + frame
    assert Counted.peak > max(whole_bytes(ml) // 8, frame)   # the bricks were counted
    assert r.bricks.peak_bytes <= budget


def test_a_volume_within_the_budget_is_not_bricked(ml):
    assert bcl.Renderer(ml, "box-linear", device_memory="1GiB").bricks is None
    assert bcl.Renderer(ml, "box-linear", device_memory=2 * whole_bytes(ml)).bricks is None


def test_a_budget_below_one_brick_names_the_smallest_that_works(ml):
    """The message's smallest budget works, one byte less does not (and says so again)."""
    with pytest.raises(ValueError, match="smaller than one brick") as info:
        bcl.Renderer(ml, "bspline-cubic", storage="buffer", device_memory=1000)
    least = int(str(info.value).rsplit("give at least ", 1)[1].split()[0])
    assert 1000 < least < whole_bytes(ml)
    bcl.Renderer(ml, "bspline-cubic", storage="buffer", device_memory=least)
    with pytest.raises(ValueError, match=f"give at least {least} bytes"):
        bcl.Renderer(ml, "bspline-cubic", storage="buffer", device_memory=least - 1)


@pytest.mark.parametrize("bad", ["lots", "12QB", "-3MiB", "0", 0, 2.5, True, "nanGiB"])
def test_an_unparsable_budget_is_a_value_error_naming_the_form(ml, bad):
    with pytest.raises(ValueError, match="device_memory .* e.g. 512MiB"):
        bcl.Renderer(ml, "box-linear", device_memory=bad)


def test_the_budget_reads_its_units():
    assert [bricks.budget_of(v) for v in ("512MiB", "1.5GB", "2k", "64", 7)] == [
        512 * 2**20, 1_500_000_000, 2000, 64, 7]


def test_the_environment_gives_the_budget(ml, monkeypatch):
    monkeypatch.setenv(bricks.ENV, str(int(0.6 * whole_bytes(ml))))
    assert bcl.Renderer(ml, "box-linear", storage="buffer").bricks is not None
    monkeypatch.setenv(bricks.ENV, "much")
    with pytest.raises(ValueError, match=bricks.ENV):
        bcl.Renderer(ml, "box-linear")


def test_bricks_are_ordered_front_to_back_along_every_ray():
    """Along rays from eyes in front, beside and inside a 4 x 3 x 2 grid of bricks, the
    bricks a ray crosses (found by sampling it finely) come in the plan's order."""
    plan = bricks.BrickPlan((17, 13, 9), (4, 3, 2), ghost=0)
    rng = np.random.default_rng(4)
    for eye in ((-5.0, 6.0, 4.0), (8.0, -3.0, 20.0), (7.5, 6.2, 3.9)):
        rank = {b.core: k for k, b in enumerate(plan.order(eye))}
        for _ in range(50):
            d = rng.normal(size=3)
            pts = np.asarray(eye) + np.linspace(0, 60, 6000)[:, None] * d / np.linalg.norm(d)
            inside = np.all((pts > 0) & (pts < np.array(plan.samples) - 1), axis=1)
            slabs = [np.searchsorted(c, pts[inside, i]) - 1 for i, c in enumerate(plan.cuts)]
            seen = [rank[tuple((c[s], c[s + 1]) for c, s in zip(plan.cuts, slab))]
                    for slab in zip(*slabs)]
            assert seen == sorted(seen)


def test_bad_budgets_on_the_command_line_are_one_line_errors(tmp_path):
    out = str(tmp_path / "f.png")
    for bad, words in (("lots", "--device-memory 'lots' is not a size"),
                       ("10", "smaller than one brick")):
        res = run_bcl("render", "--size", "8x8", "--device-memory", bad, "--out", out)
        assert res.returncode == 2
        one_line(res.stderr, words)
    assert not (tmp_path / "f.png").exists()


def two_sub_devices(device) -> list:
    """Two devices made by device fission of `device` (PoCL's CPU: a compute unit each)."""
    props = device.cl_device.partition_properties or []
    if cl.device_partition_property.EQUALLY not in props or device.cl_device.max_compute_units < 2:
        pytest.skip(f"{device.name} cannot be split into two sub-devices (device fission)")
    half = device.cl_device.max_compute_units // 2
    subs = device.cl_device.create_sub_devices([cl.device_partition_property.EQUALLY, half])
    return [bcl.Device(s) for s in subs[:2]]


@pytest.mark.parametrize("mode", ["iso", "dvr", "mip"])
def test_two_devices_draw_the_bricks_of_one_frame(ml, mode, device):
    """Two sub-devices of the CPU (device fission) share the bricks, each drawing its own at
    once, and the frame equals the whole volume's as on one device (box-linear: iso and mip
    bit for bit, dvr within BRICK_ROUNDING)."""
    devices = two_sub_devices(device)
    (img, depth) = bcl.Renderer(ml, "box-linear", mode=mode, storage="buffer").frame(
        None, SIZE, return_depth=True, **SETTINGS[mode])
    r = bcl.Renderer(ml, "box-linear", mode=mode, storage="buffer", devices=devices)
    bimg, bdepth = r.frame(None, SIZE, return_depth=True, **SETTINGS[mode])
    assert len(r.bricks.drawn) == 2 and min(r.bricks.drawn) >= 1
    assert r.bricks.helpers[0].device is devices[1]
    if mode == "dvr":
        np.testing.assert_allclose(bimg, img, rtol=0, atol=BRICK_ROUNDING)
    else:
        np.testing.assert_array_equal(bimg, img)
    np.testing.assert_array_equal(bdepth, depth)


def test_devices_are_a_list_of_distinct_devices(ml, device):
    for bad in ([], [device, device], ["cpu"]):
        with pytest.raises(ValueError, match="devices"):
            bcl.Renderer(ml, "box-linear", devices=bad)
    with pytest.raises(ValueError, match="device or devices, not both"):
        bcl.Renderer(ml, "box-linear", device=device, devices=[device])


def test_a_device_that_fails_fails_the_frame_naming_it(ml, device, monkeypatch):
    """A helper's failure mid-frame is a DeviceError naming its device; the renderer then
    draws the next frame."""
    devices = two_sub_devices(device)
    r = bcl.Renderer(ml, "box-linear", mode="mip", storage="buffer", devices=devices)
    want = r.frame(None, SIZE)
    helper = r.bricks.helpers[0]

    def broken(settings):
        raise cl.LogicError("clEnqueueNDRangeKernel failed: OUT_OF_RESOURCES")

    monkeypatch.setattr(helper, "_frame_program", broken)
    with pytest.raises(bcl.DeviceError, match=f"on {devices[1].name}.*OUT_OF_RESOURCES"):
        r.frame(None, SIZE)
    monkeypatch.undo()
    np.testing.assert_array_equal(r.frame(None, SIZE), want)


def test_bcl_render_draws_a_file_in_bricks(ml, tmp_path):
    """`bcl render FILE --device-memory SIZE`: the whole frame's depth (mip, float EXR)."""
    import bcl.cli
    from bcl.files.images import read_image

    path = tmp_path / "ml.bcc.zarr"
    bcl.save(ml, path)
    depths = []
    for name, extra in (("whole", []), ("bricks", ["--device-memory", "20KiB"])):
        out, depth = tmp_path / f"{name}.png", tmp_path / f"{name}.exr"
        assert bcl.cli.main(["render", str(path), "--size", "24x20", "--mode", "mip",
                             "--storage", "buffer", "--out", str(out), "--depth", str(depth),
                             *extra]) == 0
        depths.append(read_image(depth))
    np.testing.assert_array_equal(depths[1], depths[0])
    assert np.isfinite(depths[0]).any()


def test_what_bricks_cannot_draw_is_refused_before_the_first_step(ml):
    """mip through a transfer function (its maximum's colour is not the maximum of the
    bricks' colours) and unorm16 samples (quantized by each upload's range): ValueErrors
    naming the fix, mip's when frame_steps is called."""
    budget = int(0.6 * whole_bytes(ml))
    r = bcl.Renderer(ml, "box-linear", mode="mip", storage="buffer", device_memory=budget)
    tf = bcl.TransferFunction.from_colormap("viridis", [(0.2, 0.0), (0.8, 1.0)])
    with pytest.raises(ValueError, match="give a window"):
        r.frame_steps(None, SIZE, tf=tf)
    with pytest.raises(ValueError, match="unorm16"):
        bcl.Renderer(ml, "box-linear", storage="buffer", precision="unorm16",
                     device_memory=budget // 3)   # 16-bit samples: half the bytes


def test_thick_slices_in_bricks_equal_the_whole_volume_and_size_their_grid(ml):
    """Slices 4x as far apart as the pixels: skipping blocks of fewer cells along z
    (blocks.block_cells_for); the bricked iso frame equals the whole one bit for bit, and
    the memory a brick is sized by counts the grid those blocks make."""
    h = ml.spacing[0]
    thick = bcl.BCCVolume(ml.a, ml.b, spacing=(h, h, 4 * h), origin=ml.origin)
    camera = bcl.Camera.framing(thick.bounds, 30, 20)
    (img, depth), (bimg, bdepth), r = both(thick, "box-linear", "iso", camera,
                                           int(0.6 * whole_bytes(thick)))
    assert r.bricks.count >= 2 and img[..., 3].any()
    np.testing.assert_array_equal(bimg, img)
    np.testing.assert_array_equal(bdepth, depth)
    whole = bcl.Renderer(thick, "box-linear", storage="buffer")
    grid = block_grid(thick, whole.filter.reach, whole._cells)
    samples = whole_bytes(thick)
    distances = distance_field(np.ones(grid.shape[:3], bool))   # one int32 per block
    assert bricks.device_bytes(whole, thick.shape) == samples + grid.nbytes + distances.nbytes


def test_bricks_that_fit_stay_on_their_devices_between_frames(ml, device, monkeypatch):
    """Two devices sharing a volume that fits them: after the first frame no brick is
    uploaded again, whichever way the camera looks (each device keeps and draws its own
    bricks), and a frame equals the first at its camera; under a budget below the volume,
    every frame uploads every brick again (one at a time)."""
    uploads = []
    real = bricks.upload
    monkeypatch.setattr(bricks, "upload", lambda *a, **k: uploads.append(1) or real(*a, **k))
    r = bcl.Renderer(ml, "box-linear", mode="iso", storage="buffer",
                     devices=two_sub_devices(device))
    first = r.frame(None, SIZE)
    assert len(uploads) == r.bricks.count >= 2
    for camera in CAMERAS[1:]:
        r.frame(camera, SIZE)
    np.testing.assert_array_equal(r.frame(None, SIZE), first)
    assert len(uploads) == r.bricks.count
    tight = bcl.Renderer(ml, "box-linear", mode="iso", storage="buffer",
                         device_memory=int(0.6 * whole_bytes(ml)))
    uploads.clear()
    tight.frame(None, SIZE)
    tight.frame(None, SIZE)
    assert len(uploads) == 2 * tight.bricks.count

"""FCC volumes in every mode, against the independent numpy ray caster run on the float64
reference filters (support/references.py): same sample distances, so float32 agreement.

Program builds: dvr on buffers with skipping for both FCC filters (the ones
test_skipping.py's block-border cases build), iso with fcc-trilinear on buffers (also what
`bcl render` of an FCC file builds, below), mip with fcc-tricubic on images (the image
storage's one FCC path: both filters read the RGBA layout with linear fetches)."""
import numpy as np
import pytest

import bcl
from support.coverage import FULL
from support.references import reference, world_to_index
from support.render_reference import composite, first_hit, maximum, pixel_directions

W, H = 32, 24
CAMERA = bcl.Camera.orbit((0, 0, 0), azimuth=35, elevation=25, distance=6.0, fov=30)
DIRS = pixel_directions(CAMERA.eye, CAMERA.target, CAMERA.up, CAMERA.fov, W, H)
TF = bcl.TransferFunction.from_colormap("viridis", [(0.3, 0), (0.5, 0.05), (0.7, 0.3)],
                                        samples=64)
# As tests/rendering/test_modes.py: float32 against float64 on the same samples moves each
# sample's opacity by ~1e-5, below 2e-4 over a ray.
SAME_SAMPLES = 2e-4


@pytest.fixture(scope="module")
def fcc():
    return bcl.datasets.marschner_lobb(lattice="fcc", n=12)


def reference_of(volume, name):
    """The float64 reference filter as a function of world (x, y, z)."""
    def value(x, y, z):
        points = np.stack([np.ravel(x), np.ravel(y), np.ravel(z)], axis=1)
        return reference(name, volume, world_to_index(points, volume.origin, volume.spacing))
    return value


# fcc-tricubic in the second tier (its dvr program is built by test_skipping too)
@pytest.mark.parametrize("name", ["fcc-trilinear", pytest.param("fcc-tricubic", marks=FULL)])
def test_dvr_of_an_fcc_volume_matches_numpy_compositing(fcc, name, device):
    """With skipping (bit for bit the same as without: test_skipping.py); a termination
    opacity of 1 leaves at most float32's last bit of light untaken. Measured 5.7e-6."""
    step = 0.5 * min(fcc.spacing)
    ref = composite(reference_of(fcc, name), CAMERA.eye, DIRS, fcc.bounds, step, TF.table,
                    TF.value_range, step)
    img = bcl.render(fcc, name, mode="dvr", tf=TF, camera=CAMERA, size=(W, H),
                     termination_opacity=1.0, skipping=True, device=device, storage="buffer")
    assert ref[..., 3].mean() > 0.1      # a real image, not an empty one
    np.testing.assert_allclose(img, ref, rtol=0, atol=SAME_SAMPLES)


def test_iso_of_an_fcc_volume_matches_the_numpy_depth(fcc, device):
    """Hit masks agree and depths (8 bisection steps after the march, against 40 after a
    march 10 times finer) agree within 5% of a step on nearly every pixel (measured: every
    one); grazing rays, where a finer march finds a crossing a coarser one steps over, may
    differ."""
    renderer = bcl.Renderer(fcc, mode="iso", device=device, storage="buffer")
    assert renderer.filter.name == "fcc-trilinear"   # the FCC default
    _, depth = renderer.frame(CAMERA, (W, H), iso=0.5, return_depth=True)
    step = 0.5 * min(fcc.spacing)
    ref = first_hit(reference_of(fcc, "fcc-trilinear"), CAMERA.eye, DIRS, fcc.bounds, 0.5,
                    step / 10)
    both = np.isfinite(depth) & np.isfinite(ref)
    assert both.mean() > 0.2
    assert (np.isfinite(depth) == np.isfinite(ref)).mean() > 0.98
    assert (np.abs(depth[both] - ref[both]) < 0.05 * step).mean() > 0.95


@pytest.mark.parametrize("name", ["fcc-trilinear", pytest.param("fcc-tricubic", marks=FULL)])
def test_mip_of_an_fcc_volume_on_images_matches_the_numpy_maximum(fcc, name, device):
    """The same samples' maximum, float32 against float64 (measured 3e-7 on PoCL)."""
    if not device.limits.image_support:
        pytest.skip(f"{device.name} has no images")
    step = 0.5 * min(fcc.spacing)
    img = bcl.render(fcc, name, mode="mip", window=(0.5, 1.0), camera=CAMERA,
                     size=(W, H), device=device, storage="image")
    top, _ = maximum(reference_of(fcc, name), CAMERA.eye, DIRS, fcc.bounds, step)
    hit = np.isfinite(top)
    assert hit.mean() > 0.3
    grey = np.where(hit, np.clip(top, 0, 1), 0)   # window (0.5, 1): grey = value on [0, 1]
    tol = 2e-2 if device.is_gpu else 1e-5   # GPU texture units: 8-bit fractional weights
    np.testing.assert_allclose(img[..., 0], grey, rtol=0, atol=tol)
    np.testing.assert_array_equal(img[..., 3], hit.astype(np.float32))


def test_bcl_render_draws_an_fcc_file(fcc, tmp_path, capsys, device):
    """`bcl render FILE` of an FCC file: the loaded volume's iso-surface with the FCC default
    filter, as bcl.render draws it (to the PNG's 8 bits)."""
    import bcl.cli
    from bcl.files.images import read_image

    f = bcl.save(fcc, tmp_path / "v.fcc.zarr")
    png = tmp_path / "f.png"
    assert bcl.cli.main(["render", str(f), "--size", f"{W}x{H}", "--storage", "buffer",
                         "--out", str(png)]) == 0
    want = bcl.render(bcl.load(f), camera=bcl.Camera.framing(fcc.bounds), size=(W, H),
                      device=device, storage="buffer")
    assert want[..., 3].mean() > 0.2
    np.testing.assert_allclose(read_image(png), np.round(np.clip(want, 0, 1) * 255) / 255,
                               rtol=0, atol=1 / 255 + 1e-6)

"""Volumes, datasets, signals and the sampling API's plumbing (chunking, any N)."""
import numpy as np
import pytest

import bcl
import bcl.filters.sampling


def test_attributes_and_read_only_copy():
    a = np.arange(24, dtype=np.int16).reshape(2, 3, 4)
    v = bcl.BCCVolume(a, a * 2, spacing=(1, 2, 3), origin=(4, 5, 6))
    assert v.a.dtype == np.float32 and v.shape == (2, 3, 4)
    assert v.spacing == (1.0, 2.0, 3.0) and v.origin == (4.0, 5.0, 6.0)
    assert v.bounds == ((4, 7), (5, 9), (6, 9))
    a[0, 0, 0] = 99
    assert v.a[0, 0, 0] == 0
    with pytest.raises(ValueError):
        v.a[0, 0, 0] = 1
    assert bcl.BCCVolume(a, a, spacing=0.5).spacing == (0.5, 0.5, 0.5)


def test_coefficients_for_is_kept_by_copies():
    """A coefficient volume stays one through copy, deepcopy and pickle; samples are None."""
    import copy
    import pickle

    a = np.ones((2, 3, 4))
    assert bcl.BCCVolume(a, a).coefficients_for is None
    for v in (bcl.BCCVolume(a, a, coefficients_for="cwb-cubic:lam=0.25"),
              bcl.CCVolume(a, coefficients_for="cc-trilinear")):
        for twin in (copy.copy(v), copy.deepcopy(v), pickle.loads(pickle.dumps(v))):
            assert twin.coefficients_for == v.coefficients_for
        assert f"coefficients_for={v.coefficients_for!r}" in repr(v)
    for bad in (3, "", bcl.FILTERS["cwb-cubic"]):
        with pytest.raises(TypeError, match="coefficients_for must be a filter spec"):
            bcl.BCCVolume(a, a, coefficients_for=bad)


def test_marschner_lobb_signal_by_hand():
    # at the origin r = 0: (1 - 0 + 0.25 (1 + cos(12 pi))) / 2.5 = 0.6
    assert bcl.signals.marschner_lobb(0.0, 0.0, 0.0) == pytest.approx(0.6)
    # at z = 1, r = 1: cos(pi/2) = 0, cos(0) = 1: (1 - 1 + 0.5) / 2.5 = 0.2
    assert bcl.signals.marschner_lobb(1.0, 0.0, 1.0) == pytest.approx(0.2)


def test_marschner_lobb_dataset_placement():
    v = bcl.datasets.marschner_lobb(n=9)
    assert v.shape == (9, 9, 9) and v.samples == 2 * 729
    assert v.bounds == ((-1, 1),) * 3
    h = 2 / 8
    ml = bcl.signals.marschner_lobb
    # a[k, j, i] at origin + h (i, j, k); b half a cell further on every axis
    assert v.a[1, 2, 3] == pytest.approx(ml(-1 + 3 * h, -1 + 2 * h, -1 + 1 * h), abs=1e-6)
    assert v.b[1, 2, 3] == pytest.approx(ml(-1 + 3.5 * h, -1 + 2.5 * h, -1 + 1.5 * h), abs=1e-6)
    assert v.signal is not None and v.signal.fm == 6 and v.signal.alpha == 0.25
    x = np.array([0.1, -0.3])
    np.testing.assert_allclose(v.signal(x, x, x), ml(x, x, x))


def test_from_function_anisotropic_bounds():
    v = bcl.BCCVolume.from_function(lambda x, y, z: x + 10 * y + 100 * z, (3, 4, 5),
                                    ((0, 4), (0, 3), (0, 1)))
    assert v.spacing == (1.0, 1.0, 0.5)
    assert v.a[2, 3, 4] == pytest.approx(4 + 30 + 100)
    assert v.b[0, 0, 0] == pytest.approx(0.5 + 5 + 25)


def test_cc_volume():
    v = bcl.CCVolume(np.ones((2, 3, 4)), spacing=2)
    assert v.shape == (2, 3, 4) and v.data is v.a and v.samples == 24


def test_chunking_gives_the_same_values(volume, device, monkeypatch):
    pts = np.random.default_rng(9).uniform(0, 8, size=(2500, 3))
    whole = bcl.sample(volume, pts, device=device)
    monkeypatch.setattr(bcl.filters.sampling, "CHUNK", 1000)
    np.testing.assert_array_equal(bcl.sample(volume, pts, device=device), whole)


def test_zero_and_one_points(volume, device):
    assert bcl.sample(volume, np.zeros((0, 3)), device=device).shape == (0,)
    assert bcl.sample(volume, [[1.0, 2.0, 3.0]], device=device).shape == (1,)


def test_kernels_ship_inside_the_installed_package():
    """After 'pip install .', the .cl sources load from the package, not the checkout."""
    from pathlib import Path

    from bcl.kernels.programs import kernel_dir
    assert kernel_dir() == Path(bcl.__file__).resolve().parent / "cl"
    for name in ("common.h", "storage/image.h", "storage/buffer.h", "sample.cl",
                 "rendering/raycast.cl", "signals/marschner_lobb.cl"):
        assert (kernel_dir() / name).is_file()
    for f in bcl.FILTERS.values():
        assert (kernel_dir() / f.source).is_file()


def test_stent_ships_inside_the_installed_package():
    """The real scan of data/ is installed with the package and loads from there."""
    from pathlib import Path

    from bcl.paths import shipped
    assert (
        shipped("data", "stent.bcc.zarr/zarr.json") == Path(bcl.__file__).resolve().parent / "data"
    )
    vol = bcl.datasets.stent()
    assert vol.shape == (184, 80, 72) and vol.source["package"].startswith("visvis")

"""`bcl.write_image(frame, path, background=None)`: what lands in the file, read back by
imageio (libpng through pillow, not OpenImageIO) for PNG and by OpenImageIO for EXR."""
import re

import imageio.v3 as iio
import numpy as np
import pytest

import bcl


def premultiplied_frame(height: int = 6, width: int = 5) -> np.ndarray:
    """A premultiplied RGBA frame with every alpha from 0 to 1 and colour <= alpha."""
    rng = np.random.default_rng(7)
    alpha = np.linspace(0.0, 1.0, height * width, dtype=np.float32).reshape(height, width, 1)
    straight = rng.uniform(0, 1, (height, width, 3)).astype(np.float32)
    return np.concatenate([straight * alpha, alpha], axis=2)


def test_png_stores_straight_alpha(tmp_path):
    frame = premultiplied_frame()
    out = bcl.write_image(frame, tmp_path / "f.png")
    got = iio.imread(out).astype(np.float64) / 255
    alpha = frame[..., 3:4].astype(np.float64)
    assert got.shape == frame.shape
    np.testing.assert_allclose(got[..., 3:], alpha, atol=0.5 / 255 + 1e-9)
    seen = alpha[..., 0] > 0.2   # straight colour is only defined (and 8-bit-exact) there
    straight = frame[..., :3] / np.where(alpha > 0, alpha, 1)
    # 8-bit rounding of the premultiplied colour, magnified by 1/alpha, plus the store's own
    np.testing.assert_allclose(got[seen][:, :3], straight[seen], atol=1.5 / 255 / 0.2)


def test_exr_stores_premultiplied_float(tmp_path):
    from bcl.files.images import read_image

    frame = premultiplied_frame()
    out = bcl.write_image(frame, tmp_path / "f.exr")
    np.testing.assert_array_equal(read_image(out), frame)


def test_background_composites_and_drops_alpha(tmp_path):
    frame = premultiplied_frame()
    background = (0.2, 0.5, 1.0)
    out = bcl.write_image(frame, tmp_path / "f.png", background=background)
    got = iio.imread(out).astype(np.float64) / 255
    alpha = frame[..., 3:4].astype(np.float64)
    want = frame[..., :3] + (1 - alpha) * np.array(background)   # "over", premultiplied
    assert got.shape == (*frame.shape[:2], 3)
    np.testing.assert_allclose(got, want, atol=0.5 / 255 + 1e-6)


@pytest.mark.parametrize("call, words", [
    (lambda p: bcl.write_image(premultiplied_frame(), p, background=(0, 2, 0)), "in [0, 1]"),
    (lambda p: bcl.write_image(premultiplied_frame()[..., :3], p, background=(0, 0, 0)),
     "RGBA"),
    (lambda p: bcl.write_image(np.zeros((2, 2, 2)), p), "(H, W, 4)"),
])
def test_bad_arguments_are_refused_and_write_nothing(tmp_path, call, words):
    path = tmp_path / "f.png"
    with pytest.raises(ValueError, match=re.escape(words)):
        call(path)
    assert not path.exists()


def test_path_first_is_a_type_error(tmp_path):
    with pytest.raises(TypeError, match=r"write_image\(frame, path\)"):
        bcl.write_image(str(tmp_path / "f.png"), premultiplied_frame())

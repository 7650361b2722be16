"""How close a filter comes to a volume's analytic signal: values, gradients and images.

Errors are measured at uniformly random points in the box of sub-lattice a, one cell away
from its faces (so the clamp-to-edge border does not enter), in float64 against the signal.
"""
from __future__ import annotations

import numpy as np

from ..device import Device
from ..filters.sampling import sample
from ..lattice.volume import Volume

# Points whose true gradient is shorter than this fraction of the largest are left out of
# the angular error: there the direction of a gradient means nothing.
GRADIENT_FLOOR = 0.05


def interior_points(volume: Volume, n: int, seed: int = 0) -> np.ndarray:
    """n uniform random points in the box of sub-lattice a, one cell away from its faces."""
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in volume.bounds]) + np.array(volume.spacing)
    hi = np.array([b[1] for b in volume.bounds]) - np.array(volume.spacing)
    return rng.uniform(lo, hi, size=(n, 3))


def value_errors(values: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    """RMS and maximum absolute error of reconstructed values against the truth."""
    err = np.asarray(values, dtype=np.float64) - truth
    return {"rmse": float(np.sqrt(np.mean(err**2))), "max_error": float(np.abs(err).max())}


def central_gradient(
    volume: Volume,
    points: np.ndarray,
    filter: str,
    delta: float,
    device: Device | None = None,
    storage: str | None = None,
) -> np.ndarray:
    """(N, 3) gradient by central differences through the filter, offset `delta` (world
    units), as the ray caster shades: one sample() call for all 6N offset points."""
    offsets = np.concatenate([np.eye(3), -np.eye(3)]) * delta
    probes = (points[None, :, :] + offsets[:, None, :]).reshape(-1, 3)
    v = sample(volume, probes, filter, device=device, storage=storage).astype(np.float64)
    v = v.reshape(6, len(points))
    return np.stack([(v[i] - v[i + 3]) / (2.0 * delta) for i in range(3)], axis=-1)


def angular_errors(gradient: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    """Angles in degrees between reconstructed and true gradients where the true gradient is
    at least GRADIENT_FLOOR of its largest: mean, RMS, 95th percentile, and how many points."""
    norm_t = np.linalg.norm(truth, axis=1)
    keep = norm_t >= GRADIENT_FLOOR * norm_t.max()
    g, t = gradient[keep], truth[keep]
    cos = np.sum(g * t, axis=1) / np.maximum(np.linalg.norm(g, axis=1) * norm_t[keep], 1e-300)
    angle = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return {
        "mean_deg": float(angle.mean()),
        "rms_deg": float(np.sqrt(np.mean(angle**2))),
        "p95_deg": float(np.percentile(angle, 95)),
        "points": int(keep.sum()),
    }


def over_black(rgba: np.ndarray) -> np.ndarray:
    """A rendering's colour over black: the renderer's colour is premultiplied, so that is
    the colour itself (clamped to [0, 1], float64). Multiplying by alpha again would darken
    translucent (dvr) pixels twice; iso frames (alpha 0 or 1) are the same either way."""
    return np.clip(rgba[..., :3], 0.0, 1.0).astype(np.float64)


def psnr_db(image: np.ndarray, reference: np.ndarray) -> float:
    """PSNR (dB, scikit-image, data range 1) of a rendering's colour over black against a
    reference rendering's; inf where they are equal."""
    from skimage.metrics import peak_signal_noise_ratio

    img, ref = over_black(image), over_black(reference)
    return float(peak_signal_noise_ratio(ref, img, data_range=1.0)) if np.any(img != ref) \
        else float("inf")


def image_errors(image: np.ndarray, reference: np.ndarray) -> dict[str, float]:
    """PSNR (dB) and SSIM (scikit-image) of an RGBA rendering's colour against a reference
    rendering, both over black, data range 1."""
    from skimage.metrics import structural_similarity

    ssim = structural_similarity(over_black(reference), over_black(image), data_range=1.0,
                                 channel_axis=2)
    return {"psnr_db": psnr_db(image, reference), "ssim": float(ssim)}


def error_image(image: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """(H, W) per-pixel error: the largest colour-channel difference, composited over black."""
    return np.abs(over_black(image) - over_black(reference)).max(axis=2)

"""Volumes the tests share."""
import numpy as np

import bcl


def random_bcc(shape=(7, 9, 11), spacing=(0.5, 0.7, 1.3), origin=(-1.2, 0.3, 2.0), seed=1):
    """Random data on an odd, non-cubic lattice with anisotropic spacing: catches axis swaps."""
    rng = np.random.default_rng(seed)
    return bcl.BCCVolume(rng.random(shape), rng.random(shape), spacing=spacing, origin=origin)


def random_fcc(shape=(6, 7, 8), spacing=(0.6, 0.8, 1.1), origin=(0.4, -1.0, 1.5), seed=3):
    """Random data on the four FCC cosets of an odd, non-cubic shape, anisotropic spacing."""
    rng = np.random.default_rng(seed)
    return bcl.FCCVolume(*(rng.random(shape) for _ in range(4)), spacing=spacing, origin=origin)

"""Volumes the tests share."""
import numpy as np

import bcl


def random_bcc(shape=(7, 9, 11), spacing=(0.5, 0.7, 1.3), origin=(-1.2, 0.3, 2.0), seed=1):
    """Random data on an odd, non-cubic lattice with anisotropic spacing: catches axis swaps."""
    rng = np.random.default_rng(seed)
    return bcl.BCCVolume(rng.random(shape), rng.random(shape), spacing=spacing, origin=origin)

"""The half-sample symmetric extension of sampled data, which the FFT-based methods
(conversion, pyramid, prefilters) use so that a line's two ends do not meet in a jump."""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def mirror(x: np.ndarray, axes: Sequence[int]) -> np.ndarray:
    """x extended half-sample symmetrically along `axes` (x0 .. x[n-1], x[n-1] .. x0: period
    2n), so a DFT of the result sees no jump between the two ends of a line. Shared by the
    conversion's half-shift (bcl/conversion/fourier.py) and the prefilters
    (bcl/filters/prefilter.py)."""
    for axis in axes:
        x = np.concatenate([x, np.flip(x, axis)], axis=axis)
    return x

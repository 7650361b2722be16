"""Built-in volumes: generated, so they need no download."""
from __future__ import annotations

from .signals import MarschnerLobb
from .volume import BCCVolume, CCVolume

ML_BOUNDS = ((-1.0, 1.0), (-1.0, 1.0), (-1.0, 1.0))


def marschner_lobb(n: int = 64, fm: float = 6.0, alpha: float = 0.25) -> BCCVolume:
    """Marschner-Lobb on the BCC lattice, n^3 samples per sub-lattice (the paper's "64^3 x 2"):
    `a` spans [-1, 1]^3 with spacing 2/(n-1), `b` sits at the cell centres."""
    if isinstance(n, bool) or int(n) != n or int(n) < 2:
        raise ValueError(f"n must be a whole number of at least 2, got {n}")
    return BCCVolume.from_function(MarschnerLobb(fm, alpha), (n, n, n), ML_BOUNDS)


def cc_edge_matching(n: int) -> int:
    """The edge of the CC grid with about as many samples as n^3 x 2 on BCC (81 for 64): the
    fair CC comparison, same storage."""
    return int(round((2 * n**3) ** (1 / 3)))


def marschner_lobb_cc(n: int = 81, fm: float = 6.0, alpha: float = 0.25) -> CCVolume:
    """Marschner-Lobb on a CC grid of n^3 samples spanning [-1, 1]^3 (81^3 is about the
    sample count of 64^3 x 2 BCC)."""
    if isinstance(n, bool) or int(n) != n or int(n) < 2:
        raise ValueError(f"n must be a whole number of at least 2, got {n}")
    return CCVolume.from_function(MarschnerLobb(fm, alpha), (n, n, n), ML_BOUNDS)


def stent() -> BCCVolume:
    """The real CT scan shipped in data/: the visvis stent CT (BSD-3-Clause), 72 x 80 x 184 on
    CC, upsampled to BCC in the frequency domain (72 x 80 x 184 x 2; iso 10: the wires).
    Its `.source` says how it was made (data/README.md)."""
    from ..files.bccfile import load
    from ..files.paths import shipped

    return load(shipped("data", "stent.bcc.zarr/zarr.json") / "stent.bcc.zarr")

"""Built-in volumes: generated, so they need no download."""
from __future__ import annotations

from .lattices import get_lattice
from .signals import MarschnerLobb
from .volume import VOLUMES, BCCVolume, CCVolume, Volume

ML_BOUNDS = ((-1.0, 1.0), (-1.0, 1.0), (-1.0, 1.0))


def marschner_lobb(n: int = 64, fm: float = 6.0, alpha: float = 0.25,
                   lattice: str = "bcc") -> Volume:
    """Marschner-Lobb on `lattice` ('bcc', 'cc' or 'fcc', bcl.LATTICES), n^3 samples per coset
    (the paper's "64^3 x 2" on BCC): the first coset spans [-1, 1]^3 with spacing 2/(n-1), the
    others sit at their offsets from it (BCC's `b` at the cell centres). At equal sample
    counts: BCC 64, CC 81, FCC 51 (`edge_matching`)."""
    if isinstance(n, bool) or int(n) != n or int(n) < 2:
        raise ValueError(f"n must be a whole number of at least 2, got {n}")
    get_lattice(lattice)
    return VOLUMES[lattice].from_function(MarschnerLobb(fm, alpha), (n, n, n), ML_BOUNDS)


def edge_matching(n: int, lattice: str) -> int:
    """The edge of the `lattice` volume with about as many samples as n^3 x 2 on BCC (CC 81,
    FCC 51 for 64): the fair comparison, same storage."""
    return int(round((2 * n**3 / get_lattice(lattice).cosets) ** (1 / 3)))


def cc_edge_matching(n: int) -> int:
    """The edge of the CC grid with about as many samples as n^3 x 2 on BCC (81 for 64): the
    fair CC comparison, same storage."""
    return edge_matching(n, "cc")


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
    from ..files.lattice_file.read import load
    from ..paths import shipped

    return load(shipped("data", "stent.bcc.zarr/zarr.json") / "stent.bcc.zarr")


def _ellipse(shape, spacing, centre, radii):
    """Where (x, y, z) in world units, cylinder or ellipsoid axes `radii` (inf: unbounded)
    about `centre`, lies inside: a boolean array [z, y, x]."""
    import numpy as np

    axes = np.meshgrid(*(np.arange(n) * h for n, h in zip(shape, spacing[::-1])),
                       indexing="ij")
    return sum(((x - c) / r) ** 2 for x, c, r in zip(axes, centre[::-1], radii[::-1])) <= 1


def ct_phantom(shape: tuple[int, int, int] = (12, 64, 64),
               spacing: tuple[float, float, float] = (0.6, 0.6, 5.0), noise: float = 20.0,
               seed: int = 0) -> CCVolume:
    """A chest-like CT in Hounsfield units, as a scanner gives it (thick slices: 0.6 mm in
    plane, 5 mm apart by default): air -1000 around an elliptic body of soft tissue (40)
    holding two lungs (-850), a spine (1200) and a sternum (700), partial-volume edges and
    Gaussian noise of `noise` HU; clipped to the int16 CT range -1024..3071. Its
    `modality` is "ct". For tests and first tries of the CT presets."""
    import numpy as np
    from scipy.ndimage import gaussian_filter

    nz, ny, nx = shape
    ext = [n * h for n, h in zip(shape[::-1], spacing)]   # (x, y, z) extent
    cx, cy, cz = (e / 2 for e in ext)
    inf = float("inf")
    hu = np.full(shape, -1000.0)
    body = _ellipse(shape, spacing, (cx, cy, cz), (0.45 * ext[0], 0.35 * ext[1], 0.4 * ext[2]))
    hu[body] = 40.0
    for side in (-1, 1):
        lung = _ellipse(shape, spacing, (cx + side * 0.2 * ext[0], cy, cz),
                        (0.14 * ext[0], 0.2 * ext[1], 0.3 * ext[2]))
        hu[lung & body] = -850.0
    hu[_ellipse(shape, spacing, (cx, cy + 0.22 * ext[1], cz),
                (0.06 * ext[0], 0.06 * ext[1], inf)) & body] = 1200.0   # spine, posterior
    hu[_ellipse(shape, spacing, (cx, cy - 0.28 * ext[1], cz),
                (0.05 * ext[0], 0.03 * ext[1], inf)) & body] = 700.0    # sternum, anterior
    hu = gaussian_filter(hu, (0.3, 0.8, 0.8))                           # partial volumes
    hu += np.random.default_rng(seed).normal(0.0, noise, shape)
    vol = CCVolume(np.clip(hu, -1024, 3071), spacing=spacing)
    vol.modality = "ct"
    return vol


def mri_phantom(shape: tuple[int, int, int] = (40, 48, 40),
                spacing: tuple[float, float, float] = (1.0, 1.0, 1.2), noise: float = 20.0,
                seed: int = 0) -> CCVolume:
    """A T1-like head MRI in arbitrary units: Rician background noise (magnitude of complex
    Gaussian noise of `noise` per channel, mean about 25) around a scalp (600), a skull
    (100), grey (350) and white matter (450). Its `modality` is "mr"."""
    import numpy as np
    from scipy.ndimage import gaussian_filter

    ext = [n * h for n, h in zip(shape[::-1], spacing)]
    centre = tuple(e / 2 for e in ext)
    signal = np.zeros(shape)
    for scale, value in ((0.45, 600.0), (0.41, 100.0), (0.37, 350.0), (0.25, 450.0)):
        signal[_ellipse(shape, spacing, centre, tuple(scale * e for e in ext))] = value
    signal = gaussian_filter(signal, 0.7)
    rng = np.random.default_rng(seed)
    real, imag = (rng.normal(0.0, noise, shape) for _ in range(2))
    vol = CCVolume(np.hypot(signal + real, imag), spacing=spacing)
    vol.modality = "mr"
    return vol

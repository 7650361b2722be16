"""Views a radiologist names (anterior, left, superior, ...), from a scan's recorded space.

A converted scan lies in its scanner's world coordinates (bcl/files/orientation.py): in LPS
(DICOM, most NRRD) +x points to the patient's left, +y posterior, +z superior; in RAS (NIfTI)
+x right, +y anterior, +z superior. A named view puts the eye on that side of the patient
looking at the centre: the anterior view faces the patient (their left on the image's right,
as in a coronal image), the left view looks from the patient's left. Views along the body
keep superior up; the superior and inferior views have anterior up.
"""
from __future__ import annotations

import numpy as np

VIEWS = ("anterior", "posterior", "left", "right", "superior", "inferior")
# the world direction of each patient side in each space
SIDES = {
    "LPS": {"left": (1, 0, 0), "posterior": (0, 1, 0), "superior": (0, 0, 1)},
    "RAS": {"right": (1, 0, 0), "anterior": (0, 1, 0), "superior": (0, 0, 1)},
}
OPPOSITE = {"anterior": "posterior", "left": "right", "superior": "inferior"}
OPPOSITE.update({v: k for k, v in OPPOSITE.items()})


def side(name: str, space: str) -> np.ndarray:
    """The unit world vector pointing to the patient's side `name` in `space`."""
    given = SIDES[space]
    if name in given:
        return np.array(given[name], dtype=np.float64)
    return -np.array(given[OPPOSITE[name]], dtype=np.float64)


def view_direction(view: str, space: str | None, what: str = "the volume"
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(towards, up) of a named view: the unit vector from the centre to the eye and the
    image's up, in world coordinates; a ValueError naming what is missing when `space`
    (the file's recorded scanner space) does not say where the patient's sides are."""
    if view not in VIEWS:
        raise ValueError(f"unknown view {view!r}; expected one of {', '.join(VIEWS)}")
    if space not in SIDES:
        recorded = "no orientation" if space is None else f"scanner space {space!r}"
        raise ValueError(f"--view {view}: {what} records {recorded}, so its anatomical sides "
                         f"are unknown (an LPS or RAS space comes from NRRD, NIfTI or DICOM "
                         f"input); use --azimuth and --elevation instead")
    up = "anterior" if view in ("superior", "inferior") else "superior"
    return side(view, space), side(up, space)

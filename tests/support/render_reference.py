"""An independent numpy ray caster for the tests: the camera convention written out per
pixel, slab clipping, fine equidistant steps on an analytic function, then bisection."""
from __future__ import annotations

import numpy as np


def pixel_directions(eye, target, up, fov, width, height) -> np.ndarray:
    """(H, W, 3) unit directions, per the documented convention."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    f = (target - eye) / np.linalg.norm(target - eye)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    t = np.tan(np.radians(fov) / 2)
    dirs = np.empty((height, width, 3))
    for row in range(height):
        for col in range(width):
            x = (2 * (col + 0.5) / width - 1) * t * width / height
            y = (1 - 2 * (row + 0.5) / height) * t
            d = f + x * r + y * u
            dirs[row, col] = d / np.linalg.norm(d)
    return dirs


def first_hit(func, eye, dirs, bounds, iso, fine_step, bisections=40) -> np.ndarray:
    """(H, W) distance to where func first reaches iso (>=) inside the box, inf on a miss;
    the box entry point counts."""
    eye = np.asarray(eye, float)
    b = np.asarray(bounds, float)
    d = dirs.reshape(-1, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (b[:, 0] - eye) / d
        tb = (b[:, 1] - eye) / d
    t0 = np.maximum(np.nanmax(np.minimum(ta, tb), axis=1), 0.0)
    t1 = np.nanmin(np.maximum(ta, tb), axis=1)
    depth = np.full(len(d), np.inf)
    for p in np.nonzero(t0 <= t1)[0]:
        ts = np.append(np.arange(t0[p], t1[p], fine_step), t1[p])
        pts = eye + ts[:, None] * d[p]
        v = func(*pts.T)
        above = np.nonzero(v >= iso)[0]
        if len(above) == 0:
            continue
        k = above[0]
        if k == 0:
            depth[p] = ts[0]
            continue
        lo, hi = ts[k - 1], ts[k]
        for _ in range(bisections):
            mid = 0.5 * (lo + hi)
            if func(*(eye + mid * d[p])) >= iso:
                hi = mid
            else:
                lo = mid
        depth[p] = hi
    return depth.reshape(dirs.shape[:2])

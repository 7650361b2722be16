"""An independent numpy ray caster for the tests: the camera convention written out per
pixel, slab clipping, then per mode: fine equidistant steps on a function and bisection
(iso), front-to-back compositing through a transfer function table (dvr), the maximum
(mip). In float64, one ray at a time, sharing nothing with the kernels but the conventions
the docs state (docs/rendering.md)."""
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


def clip(eye, d, bounds) -> tuple[np.ndarray, np.ndarray]:
    """(t0, t1) of rays eye + t d, d (N, 3), inside the box bounds ((x0, x1), ...); an eye
    inside starts at 0; t0 > t1 on a miss."""
    b = np.asarray(bounds, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (b[:, 0] - eye) / d
        tb = (b[:, 1] - eye) / d
    return (np.maximum(np.nanmax(np.minimum(ta, tb), axis=1), 0.0),
            np.nanmin(np.maximum(ta, tb), axis=1))


def surface_hits(camera, depth, bounds) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pixels of an iso frame's `depth` that hit (mask), their unit directions (N, 3)
    and hit points (N, 3) in world units; every hit is off the box's faces (no caps)."""
    height, width = depth.shape
    dirs = pixel_directions(camera.eye, camera.target, camera.up, camera.fov, width, height)
    hit = np.isfinite(depth)
    d = dirs[hit]
    t0, _ = clip(camera.eye, d, bounds)
    assert np.all(depth[hit] > t0 + 1e-3)   # no hit on the box's faces
    return hit, d, np.asarray(camera.eye) + depth[hit][:, None] * d


def samples(t0: float, t1: float, step: float) -> np.ndarray:
    """The documented sample distances: t0, t0 + step, ..., the last one on t1."""
    n = int(np.ceil((t1 - t0) / step))
    return np.append(t0 + step * np.arange(n), t1) if n > 0 else np.array([t0])


def table_lookup(table, value_range, values) -> np.ndarray:
    """(N, 4) RGBA of a (K, 4) table spanning value_range at values: linear between the
    entries, the end entries beyond."""
    table = np.asarray(table, float)
    positions = np.linspace(*value_range, len(table))
    return np.stack([np.interp(values, positions, table[:, c]) for c in range(4)], axis=-1)


def composite(func, eye, dirs, bounds, step, table, value_range, reference_step,
              subsamples=0) -> np.ndarray:
    """(H, W, 4) premultiplied RGBA: front-to-back emission-absorption of func through the
    table, each sample standing for the segment from the one before: the table's opacities
    corrected per entry for the step, 1 - (1 - a)^(step / reference_step), then looked up,
    and a segment shorter than the step (the last) corrected again, 1 - (1 - a)^(length /
    step); no early termination. With `subsamples`, each
    segment is instead integrated as a pre-integrated one: its value taken linear between
    its two end samples (each clamped to value_range, as the table knows no values beyond),
    composited from that many midpoint subsamples."""
    eye = np.asarray(eye, float)
    d = dirs.reshape(-1, 3)
    t0, t1 = clip(eye, d, bounds)
    out = np.zeros((len(d), 4))
    for p in np.nonzero(t0 <= t1)[0]:
        ts = samples(t0[p], t1[p], step)
        v = func(*(eye + ts[:, None] * d[p]).T)
        length = np.diff(ts)
        if subsamples:
            v = np.clip(v, *value_range)
            u = (np.arange(subsamples) + 0.5) / subsamples
            v = (v[:-1, None] + (v[1:] - v[:-1])[:, None] * u).ravel()
            length = np.repeat(length / subsamples, subsamples)
            rgba = table_lookup(table, value_range, v)
            alpha = 1 - (1 - rgba[:, 3]) ** (length / reference_step)
        else:
            # the entries' opacities corrected for a full step, then looked up; a shorter
            # segment (the last) corrected again for its share of the step
            per_step = np.array(table, float)
            per_step[:, 3] = 1 - (1 - per_step[:, 3]) ** (step / reference_step)
            rgba = table_lookup(per_step, value_range, v[1:])
            alpha = 1 - (1 - rgba[:, 3]) ** (length / step)
        transmitted = np.concatenate([[1.0], np.cumprod(1 - alpha)[:-1]])
        weight = transmitted * alpha
        out[p] = [*(weight[:, None] * rgba[:, :3]).sum(axis=0), weight.sum()]
    return out.reshape(*dirs.shape[:2], 4)


def maximum(func, eye, dirs, bounds, step) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) maximum of func along each ray, sampled every `step` (and at both ends), and
    (H, W) the distance where it is first reached; -inf and inf on a miss."""
    eye = np.asarray(eye, float)
    d = dirs.reshape(-1, 3)
    t0, t1 = clip(eye, d, bounds)
    top, where = np.full(len(d), -np.inf), np.full(len(d), np.inf)
    for p in np.nonzero(t0 <= t1)[0]:
        ts = samples(t0[p], t1[p], step)
        v = func(*(eye + ts[:, None] * d[p]).T)
        top[p], where[p] = v.max(), ts[np.argmax(v)]
    return top.reshape(dirs.shape[:2]), where.reshape(dirs.shape[:2])


def first_hit(func, eye, dirs, bounds, iso, fine_step, bisections=40) -> np.ndarray:
    """(H, W) distance to where func first reaches iso (>=) inside the box, inf on a miss;
    the box entry point counts."""
    eye = np.asarray(eye, float)
    d = dirs.reshape(-1, 3)
    t0, t1 = clip(eye, d, bounds)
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

#!/usr/bin/env python3
"""Samples per ray a skipping iso ray caster must march on a scan, by block shape: a numpy
model of what the renderer's grid lets it jump, to read where a frame's time goes without a
profiler. For a sparse grid of the frame's pixels (every --every-th, bcl's camera and
step), the samples from the ray's entry into the box to its first hit (bcl's own depth
image) or exit: all of them without skipping, and those in blocks whose (min, max) holds
the iso-value with skipping (the blocks it cannot jump; the margins and the cubes of blocks
aside), with the blocks each ray crosses (what its scalar walk steps through). Per block
side: the blocks of bcl.rendering.blocks (fewer cells along thick slices) and as many
cells on every axis (the blocks of before).
"""
from __future__ import annotations

import argparse
import math
import sys

import numpy as np
from bench_render import scan_dataset, thick_blocks

import bcl
from bcl.rendering.blocks import block_cells_for, block_grid


def rays(camera: bcl.Camera, size: int, every: int) -> tuple[np.ndarray, np.ndarray, tuple]:
    """Unit directions (n, n, 3) of every `every`-th pixel's ray (cl/rendering/ray.h's
    convention) and the pixels' (rows, cols)."""
    f, right, up = camera.basis()
    tan_half = math.tan(math.radians(camera.fov) / 2)
    col, row = np.meshgrid(np.arange(every // 2, size, every), np.arange(every // 2, size, every))
    x = (2 * (col + 0.5) / size - 1) * tan_half
    y = (1 - 2 * (row + 0.5) / size) * tan_half
    d = f + x[..., None] * right + y[..., None] * up
    return d / np.linalg.norm(d, axis=-1, keepdims=True), np.asarray(camera.eye, float), (row, col)


def march(volume, iso: float, camera, size: int, every: int, cells_list) -> list[dict]:
    """Per block side and shape: samples per pixel marched and blocks crossed (means over
    the sampled pixels; a pixel whose ray misses the box marches none)."""
    step = 0.5 * min(volume.spacing)
    _, depth = bcl.Renderer(volume, "box-linear").frame(
        camera, (size, size), iso=iso, refine=False, return_depth=True)
    d, eye, (row, col) = rays(camera, size, every)
    lo, hi = (np.array(b, float) for b in zip(*volume.bounds))
    with np.errstate(divide="ignore", invalid="ignore"):
        ta, tb = (lo - eye) / d, (hi - eye) / d
    t0 = np.maximum(np.minimum(ta, tb).max(-1), 0.0)
    t1 = np.maximum(ta, tb).min(-1)
    hit = depth[row, col]
    t_end = np.where(np.isfinite(hit), hit, t1)
    inside = np.flatnonzero((t1 > t0).ravel())
    paths = [eye + np.arange(t0.flat[i], t_end.flat[i], step)[:, None] * d.reshape(-1, 3)[i]
             for i in inside]
    out = [dict(blocks="none", samples=sum(map(len, paths)) / t0.size, crossed=0.0)]
    inv_h = 1.0 / np.asarray(volume.spacing)
    for cells in cells_list:
        for thick in (True, False):
            with thick_blocks(2.0 if thick else math.inf):
                per_axis = np.array(block_cells_for(volume.spacing, cells))
                grid = block_grid(volume, 1, cells)
            straddle = (grid[..., 0] <= iso) & (grid[..., 1] >= iso)
            last = np.array(straddle.shape[::-1]) - 1
            marched = crossed = 0
            for p in paths:
                b = np.clip(np.floor((p - lo) * inv_h / per_axis).astype(int), 0, last)
                marched += int(straddle[b[:, 2], b[:, 1], b[:, 0]].sum())
                crossed += len(np.unique(b @ [1, 1 << 20, 1 << 40]))
            out.append(dict(blocks=" x ".join(map(str, per_axis)), samples=marched / t0.size,
                            crossed=crossed / t0.size, straddling=float(straddle.mean())))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scan", required=True, metavar="FILE[:ISO]",
                    help="as bench_render's --scan: a BCC file or a scan, iso 300 by default")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--every", type=int, default=8, help="every n-th pixel along each axis")
    ap.add_argument("--cells", default="4,8,16", help="block sides along the finest axis")
    args = ap.parse_args(argv)
    ds = scan_dataset(args.scan)
    camera = bcl.Camera.framing(ds.volume.bounds, ds.azimuth, ds.elevation)
    rows = march(ds.volume, ds.iso, camera, args.size, args.every,
                 [int(c) for c in args.cells.split(",")])
    print(f"{ds.label} {ds.volume.shape} spacing {ds.volume.spacing}, iso {ds.iso:g}, "
          f"{args.size}^2 every {args.every}th pixel\n")
    print("| blocks (a-cells x, y, z) | samples marched per pixel | blocks crossed per pixel "
          "| blocks holding the iso-value |\n|---|---|---|---|")
    for r in rows:
        share = f"{r['straddling']:.3f}" if "straddling" in r else "-"
        print(f"| {r['blocks']} | {r['samples']:.1f} | {r['crossed']:.1f} | {share} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

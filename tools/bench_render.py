#!/usr/bin/env python3
"""Benchmark the ray caster: frames per second at 512 x 512 (steps of half the smallest
spacing, no hit refinement, early termination, central differences, Blinn-Phong) in two
tables, each dataset's configurations timed in one run with interleaved rounds (every
configuration renders one frame per round, so a shared machine's noise falls on all alike;
read ratios within one run):
- the paper's: mode iso, the paper's filters, per storage, empty-space skipping off (the
  paper marches every step), with the ratios to box-nearest beside the paper's Table 2;
- the modes': iso, dvr and mip per filter and storage, skipping off and on, and the ratio;
- with VTK installed (`pip install .[peer]`, and Debian's libegl1 libgl1-mesa-dri for
  offscreen EGL), the peer: VTK's CPU ray caster (tools/peer_vtk.py) on the `a` sub-lattice
  at the iso-value beside bcl's iso mode (box-linear, default storage and skipping), same
  camera, size and step, in the same interleaved rounds; the pixels each covers are
  compared as a check that both show the same surface;
- with --precisions (e.g. float32,unorm16,half): bcl's iso frame (box-linear, default
  storage and skipping) per sample precision in the same rounds as the peer, with each
  precision's accuracy against float32 (sampled values at random points inside the volume,
  and the iso frame's colours and depth);
- with --scan FILE[:ISO]: a real scan as one more dataset (a BCC file, or any scan
  `bcl convert` reads, converted in memory), bone iso at 300 (HU) by default, seen from the
  front (anterior: -y in the LPS space bcl loads scans in); --images DIR saves bcl's and
  VTK's frames of each dataset for a look. On a scan of thick slices (whose skipping
  blocks are fewer cells along the slice axis, bcl.rendering.blocks) the peer table has bcl
  with the same number of cells along every axis beside (the blocks of before);
- --no-paper leaves out the paper's table (on a large scan most of the run's time).

Two figures per configuration, and what each times: frame fps, 1 / the wall time of
Renderer.frame (packing the camera, the kernel, reading the image and depth back: what a
viewer sees; the program is built and the volume uploaded once, in the Renderer), and kernel
fps, 1 / the bcl_render kernel's own time from OpenCL profiling events (a queue with
profiling enabled, used only here; summed over the tiles of a frame in tiles); medians
over --frames rounds after a warm-up frame.
Writes JSON (default docs/results/bench_render.json) and the markdown tables beside it.
"""
from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
from pathlib import Path

import numpy as np
import pyopencl as cl

import bcl
import peer_vtk
from bcl.files.images import write_image
from bcl.filters.registry import PAPER_FILTERS
from bcl.rendering import blocks, tiles
from bcl.rendering.blocks import block_cells_for
from bcl.report.measure import Dataset, load_datasets
from bcl.report.paper import TABLE2_FPS as PAPER_FPS
from benchlib import (
    RESULTS,
    add_device_option,
    bench_devices,
    environment,
    interleaved_rates,
    write_results,
)

MODES = ("iso", "dvr", "mip")
SCAN_ISO = 300.0          # bone in a CT's Hounsfield units
ACCURACY_POINTS = 200_000


def mode_settings(ds, mode: str) -> dict:
    """Each mode's settings for a dataset, from its iso-value: iso at it; dvr through bone,
    opacity 0 at 0.8 iso, 0.3 at 1.2 iso, 0.9 at 3 iso (stent: 8, 12, 30); mip through the
    data range as window."""
    if mode == "iso":
        return dict(iso=ds.iso, refine=False)
    if mode == "dvr":
        points = [(0.8 * ds.iso, 0.0), (1.2 * ds.iso, 0.3), (3.0 * ds.iso, 0.9)]
        return dict(tf=bcl.TransferFunction.from_colormap("bone", points))
    lo, hi = ds.volume.value_range
    return dict(window=((lo + hi) / 2, hi - lo))


def kernel_seconds(event) -> float:
    """A launch's own time from its profiling event."""
    return (event.profile.end - event.profile.start) * 1e-9


def frame_run(volume, name, mode, storage, skipping, device, queue, camera, size,
              block_cells=None, precision="float32", thick=blocks.THICK, **settings):
    """A frame of a Renderer made now (built and uploaded once), as a call to time that
    returns the kernel's own seconds: of every tile, for a frame in tiles (the renderer
    keeps only the last launch's event; its cancel check runs after each of the others).
    `thick` stands in for blocks.THICK while the renderer is made and in each frame (inf:
    blocks of `block_cells` along every axis, as before thick slices got shorter ones)."""
    with thick_blocks(thick):
        r = bcl.Renderer(volume, name, mode=mode, device=device, storage=storage,
                         skipping=skipping, block_cells=block_cells, precision=precision)
    r.queue = queue

    def run() -> float:
        tiles = []

        def after_tile() -> bool:
            tiles.append(kernel_seconds(r.last_event))
            return False

        with thick_blocks(thick):
            r.frame(camera, size, cancel=after_tile, **settings)
        return sum(tiles) + kernel_seconds(r.last_event)

    return run


@contextlib.contextmanager
def thick_blocks(thick: float):
    """blocks.THICK set to `thick` inside (what a benchmark compares the shorter blocks of
    thick slices with), restored after."""
    saved, blocks.THICK = blocks.THICK, thick
    try:
        yield
    finally:
        blocks.THICK = saved


def peer_run(ds, mode: str, camera, size, threads: int, images: Path | None = None):
    """VTK's frame of the dataset in `mode` (iso, or dvr through bcl's transfer function of
    mode_settings) as a call to time (returns None: no kernel time), and the fraction of the
    frame it covers; with `images`, its frame saved there."""
    step = 0.5 * min(ds.volume.spacing)
    window = (peer_vtk.iso_window(ds.volume, ds.iso, camera, size, step, threads)
              if mode == "iso" else
              peer_vtk.dvr_window(ds.volume, mode_settings(ds, mode)["tf"], camera, size, step,
                                  threads))
    window.Render()
    if images is not None:
        write_image(peer_vtk.pixels(window) / 255.0, images / image_name(ds, "vtk", mode))
    return window.Render, peer_vtk.covered(window)


def image_name(ds, who: str, mode: str) -> str:
    """The file a frame is saved as: KEY_WHO.png for iso, KEY_WHO_MODE.png for another."""
    return f"{ds.key}_{who}.png" if mode == "iso" else f"{ds.key}_{who}_{mode}.png"


def renderer_cells(r: bcl.Renderer) -> tuple[int, int, int]:
    """The a-cells per skipping block along x, y, z of a renderer made with the default
    block size (bcl.rendering.blocks: one per packets or single rays)."""
    side = blocks.PACKET_BLOCK_CELLS if r.rays > 1 else blocks.BLOCK_CELLS
    return block_cells_for(r.volume.spacing, side)


def scan_dataset(spec: str) -> Dataset:
    """--scan FILE[:ISO]: a BCC file as it is, any other scan converted in memory (bcl's
    upsample method); bone at 300 by default, the anterior view."""
    from bcl.conversion.pipeline import scan_volume
    from bcl.files.lattice_file.read import load

    path, _, iso = spec.rpartition(":")
    try:
        level = float(iso)
    except ValueError:
        path, level = spec, SCAN_ISO
    name = Path(path).name
    bcc_file = name.endswith((".bcc", ".bcc.zarr", ".zarr", ".zip"))
    volume = load(path) if bcc_file else scan_volume(path)
    if not isinstance(volume, bcl.BCCVolume):
        raise SystemExit(f"bcl: error: {path} holds a CC volume; give a scan or a BCC file")
    made = "BCC file" if bcc_file else "converted in memory (upsample)"
    return Dataset("scan", name, volume, level, made,
                   azimuth=-90.0, elevation=0.0)


def precision_accuracy(ds, precision: str, device, camera, size) -> dict:
    """Max / RMS difference to float32 of box-linear values at random points inside the
    volume and of the iso frame (colours in [0, 1], depth where both hit), beside the
    quantisation step (unorm16: range / 65535) and the largest |value|."""
    rng = np.random.default_rng(0)
    (x0, x1), (y0, y1), (z0, z1) = ds.volume.bounds
    pts = rng.uniform((x0, y0, z0), (x1, y1, z1), (ACCURACY_POINTS, 3))
    ref, got = (bcl.sample(ds.volume, pts, "box-linear", device=device, precision=p)
                .astype(np.float64) for p in ("float32", precision))
    frames = [bcl.Renderer(ds.volume, "box-linear", device=device, precision=p).frame(
        camera, size, refine=False, iso=ds.iso, return_depth=True) for p in ("float32",
                                                                           precision)]
    (img0, d0), (img1, d1) = frames
    rgb = np.abs(img1[..., :3].astype(np.float64) - img0[..., :3])
    hit = np.isfinite(d0) & np.isfinite(d1)
    depth = np.abs(d1[hit].astype(np.float64) - d0[hit])
    lo, hi = ds.volume.value_range
    return dict(sample_max=float(np.abs(got - ref).max()),
                sample_rms=float(np.sqrt(np.mean((got - ref) ** 2))),
                step=(hi - lo) / 65535, max_abs=max(abs(lo), abs(hi)),
                frame_max=float(rgb.max()), frame_rms=float(np.sqrt(np.mean(rgb ** 2))),
                pixels_differing=float(np.mean(rgb.max(axis=-1) > 1 / 255)),
                hit_changed=float(np.mean(np.isfinite(d0) != np.isfinite(d1))),
                depth_max=float(depth.max()) if depth.size else 0.0,
                depth_rms=float(np.sqrt(np.mean(depth ** 2))) if depth.size else 0.0)


def markdown(result: dict) -> str:
    lines = [
        f"Device: {result['device']} (driver {result['driver_version']}); "
        f"{result['size'][0]}x{result['size'][1]}, {result['frames']} interleaved rounds after "
        f"a warm-up, medians; load average {result['load_average_before']:.2f} before, "
        f"{result['load_average_after']:.2f} after; packets of rays over "
        f"{result.get('packet_rows', 1)} image rows where a work-item casts several. Each "
        f"cell: frame fps (wall time of Renderer.frame: kernel and read-back) / kernel fps "
        f"(profiling events).",
    ]
    if result["rows"]:
        lines += [
            "",
            "Mode iso, skipping off (the paper's settings):",
            "",
            "| dataset | storage | "
            + " | ".join(PAPER_FILTERS)
            + " | ratios to box-nearest (frame) | paper's ratios (ML) |",
            "|---|---|" + "---|" * len(PAPER_FILTERS) + "---|---|",
        ]
    paper = PAPER_FPS["ML"]
    paper_ratios = " / ".join(f"{paper[f] / paper['box-nearest']:.2f}" for f in PAPER_FILTERS)
    for row in result["rows"]:
        f, k = row["fps"], row["kernel_fps"]
        ratios = " / ".join(f"{f[n] / f['box-nearest']:.2f}" for n in PAPER_FILTERS)
        lines.append(
            f"| {row['dataset']} | {row['storage']} | "
            + " | ".join(f"{f[n]:.2f} / {k[n]:.2f}" for n in PAPER_FILTERS)
            + f" | {ratios} | {paper_ratios} |"
        )
    cells = result.get("block_cells")
    blocks = f"blocks of {cells} a-cells" if cells else "the renderer's default blocks"
    lines += ["", f"Per mode, empty-space skipping off and on ({blocks}; frame / kernel fps; "
              "the ratio "
              "of frame fps):", "",
              "| dataset | mode | filter | storage | skipping off | on | on / off |",
              "|---|---|---|---|---|---|---|"]
    for row in result["modes"]:
        lines.append(f"| {row['dataset']} | {row['mode']} | {row['filter']} | {row['storage']} "
                     f"| {row['fps_off']:.2f} / {row['kernel_fps_off']:.2f} "
                     f"| {row['fps_on']:.2f} / {row['kernel_fps_on']:.2f} | "
                     f"{row['fps_on'] / row['fps_off']:.2f} |")
    if result.get("peer"):
        lines += ["", f"The peer: VTK's vtkFixedPointVolumeRayCastMapper (CPU, "
                  f"{result['peer_threads']} threads, the `a` sub-lattice; iso: an opacity "
                  "step at the iso-value, shaded; dvr: bcl's transfer function, unshaded) "
                  "and bcl's mode (box-linear, default storage and skipping), same camera, "
                  "size and step, same rounds (frame fps); on thick slices bcl with as many "
                  "cells per block on every axis (the blocks of before) beside:", "",
                  "| dataset | mode | VTK fps | bcl fps | bcl / VTK | skipping blocks "
                  "(a-cells x, y, z) | bcl, as many cells on every axis | x VTK | pixels "
                  "covered, VTK / bcl |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for row in result["peer"]:
            cubic = row.get("bcl_cubic")
            cubic_cells = f"{cubic:.2f} | {cubic / row['vtk']:.2f}" if cubic else "- | -"
            cells = " x ".join(str(c) for c in row["block_cells"])
            lines.append(f"| {row['dataset']} | {row.get('mode', 'iso')} | {row['vtk']:.2f} | "
                         f"{row['bcl']:.2f} | {row['bcl'] / row['vtk']:.2f} | {cells} | "
                         f"{cubic_cells} | {row['vtk_covered']:.3f} / "
                         f"{row['bcl_covered']:.3f} |")
    if result.get("precisions"):
        lines += ["", "Sample precision: bcl's iso frame (box-linear, default storage and "
                  "skipping) per precision, in the same rounds as the others (frame / kernel "
                  "fps; ratios of frame fps), and its difference to float32: box-linear "
                  f"values at {ACCURACY_POINTS} random points (max / RMS, beside the unorm16 "
                  "step range / 65535), the iso frame's RGB (max / RMS, in [0, 1]; share of "
                  "pixels off by more than 1/255) and depth where both hit (max / RMS):", "",
                  "| dataset | precision | fps | x float32 | x VTK | values max / RMS | "
                  "step | frame max / RMS | pixels off | depth max / RMS |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for row in result["precisions"]:
            a = row["accuracy"]
            vs_vtk = f"{row['fps'] / row['vtk']:.2f}" if row.get("vtk") else "-"
            lines.append(
                f"| {row['dataset']} | {row['precision']} | {row['fps']:.2f} / "
                f"{row['kernel_fps']:.2f} | {row['fps'] / row['fps_float32']:.2f} | {vs_vtk} | "
                f"{a['sample_max']:.3g} / {a['sample_rms']:.3g} | {a['step']:.3g} | "
                f"{a['frame_max']:.3g} / {a['frame_rms']:.3g} | {a['pixels_differing']:.4f} | "
                f"{a['depth_max']:.3g} / {a['depth_rms']:.3g} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--datasets", default="ml,stent",
                    help="comma-separated: ml, stent, or PATH[:ISO] of BCC files (as bcl report)")
    ap.add_argument("--size", default="512x512")
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--storages", default="image,buffer")
    ap.add_argument("--filters", default="box-linear",
                    help="comma-separated filters of the modes' table (box-linear)")
    ap.add_argument("--modes", default=",".join(MODES))
    ap.add_argument("--no-paper", dest="paper", action="store_false",
                    help="leave out the paper's table (four filters per storage, skipping off: "
                         "minutes per frame round on a large scan)")
    ap.add_argument("--peer", choices=["auto", "vtk", "none"], default="auto",
                    help="time VTK beside bcl's iso mode: auto (when installed), vtk, none")
    ap.add_argument("--block-cells", type=int, default=None,
                    help="the skipping grid's block side in a-cells for the 'on' runs "
                         "(default: the renderer's, bcl.rendering.blocks)")
    ap.add_argument("--packet-rows", type=int, default=tiles.PACKET_ROWS,
                    help="image rows of a packet of rays where a work-item casts several "
                         "(1: consecutive pixels of one row; default %(default)s, "
                         "bcl.rendering.tiles.packet_shape)")
    ap.add_argument("--scan", default=None, metavar="FILE[:ISO]",
                    help="a real scan as one more dataset: a BCC file, or a scan bcl convert "
                         "reads (converted in memory); iso 300 by default, anterior view")
    ap.add_argument("--precisions", default="",
                    help="comma-separated sample precisions to time bcl's iso frame in "
                         "beside the peer, with their accuracy (e.g. float32,unorm16,half)")
    ap.add_argument("--images", default=None, metavar="DIR",
                    help="save bcl's (box-linear iso) and VTK's frames of each dataset here")
    ap.add_argument("--out", default=str(RESULTS / "bench_render.json"))
    add_device_option(ap)
    args = ap.parse_args(argv)
    tiles.PACKET_ROWS = args.packet_rows   # read by every Renderer made from here on
    for device, out in bench_devices(args.device, args.out):
        run_device(device, args, out)
    return 0


def run_device(device, args, out) -> None:
    """Both tables on one device, written to `out`."""
    size = tuple(int(v) for v in args.size.split("x"))
    d = device.cl_device
    queue = cl.CommandQueue(device.context,
                            properties=cl.command_queue_properties.PROFILING_ENABLE)
    load_before = os.getloadavg()
    print(f"device: {device.name} (driver {d.driver_version}); load average {load_before[0]:.2f}")
    storages, modes = args.storages.split(","), args.modes.split(",")
    peer = args.peer == "vtk" or (args.peer == "auto" and peer_vtk.available())
    peer_modes = [m for m in ("iso", "dvr") if m == "iso" or m in modes] if peer else []
    threads = d.max_compute_units
    precisions = [p for p in args.precisions.split(",") if p]
    if precisions and "float32" not in precisions:
        precisions.insert(0, "float32")   # the ratios' reference
    images = Path(args.images) if args.images else None
    if images is not None:
        images.mkdir(parents=True, exist_ok=True)
    datasets = load_datasets(args.datasets) if args.datasets else []
    if args.scan:
        datasets.append(scan_dataset(args.scan))
    rows, mode_rows, peer_rows, precision_rows = [], [], [], []
    for ds in datasets:
        camera = bcl.Camera.framing(ds.volume.bounds, ds.azimuth, ds.elevation)
        runs = {}
        for storage in storages:
            for name in PAPER_FILTERS if args.paper else ():
                runs[("paper", name, storage)] = frame_run(
                    ds.volume, name, "iso", storage, False, device, queue, camera, size,
                    iso=ds.iso, refine=False)
            for mode in modes:
                for name in args.filters.split(","):
                    for skipping in (False, True):
                        runs[(mode, name, storage, skipping)] = frame_run(
                            ds.volume, name, mode, storage, skipping, device, queue, camera,
                            size, args.block_cells, **mode_settings(ds, mode))
        coverage = {}
        frame = dict(camera=camera, size=size, refine=False, iso=ds.iso)
        for mode in peer_modes:
            runs[("vtk", mode)], coverage[("vtk", mode)] = peer_run(ds, mode, camera, size,
                                                                     threads, images)
            r = bcl.Renderer(ds.volume, "box-linear", mode=mode, device=device)
            settings = dict(camera=camera, size=size, **mode_settings(ds, mode))
            picture = r.frame(**settings)
            coverage[("bcl", mode)] = float(np.mean(picture[..., 3] > 0))
            if images is not None:
                write_image(picture, images / image_name(ds, "bcl", mode))
            runs[("bcl", mode)] = lambda r=r, settings=settings: r.frame(**settings)
            cells = renderer_cells(r)
            if mode == "iso" and len(set(cells)) > 1:   # thick slices: cubic blocks beside
                runs["bcl_cubic"] = frame_run(ds.volume, "box-linear", "iso", None, None,
                                              device, queue, camera, size, iso=ds.iso,
                                              refine=False, thick=math.inf)
        if images is not None and not peer_modes:
            write_image(bcl.Renderer(ds.volume, "box-linear", device=device).frame(**frame),
                        images / image_name(ds, "bcl", "iso"))
        for p in precisions:
            runs[("precision", p)] = frame_run(ds.volume, "box-linear", "iso", None, None,
                                               device, queue, camera, size, precision=p,
                                               iso=ds.iso, refine=False)
        fps = interleaved_rates(runs, args.frames)
        for p in precisions:
            precision_rows.append(dict(
                dataset=ds.label, precision=p, fps=fps[("precision", p)][0],
                kernel_fps=fps[("precision", p)][1], fps_float32=fps[("precision", "float32")][0],
                vtk=fps[("vtk", "iso")][0] if peer else None,
                accuracy=precision_accuracy(ds, p, device, camera, size)))
            print(f"{ds.label:<12}{p:<9}{fps[('precision', p)][0]:8.2f} fps", flush=True)
        for mode in peer_modes:
            cubic = fps["bcl_cubic"][0] if mode == "iso" and "bcl_cubic" in fps else None
            peer_rows.append(dict(dataset=ds.label, mode=mode, vtk=fps[("vtk", mode)][0],
                                  bcl=fps[("bcl", mode)][0], bcl_cubic=cubic,
                                  block_cells=cells, vtk_covered=coverage[("vtk", mode)],
                                  bcl_covered=coverage[("bcl", mode)]))
            print(f"{ds.label:<12}peer {mode}: VTK {fps[('vtk', mode)][0]:.2f} fps, "
                  f"bcl {fps[('bcl', mode)][0]:.2f} fps", flush=True)
        for storage in storages:
            if args.paper:
                row = dict(dataset=ds.label, shape=list(ds.volume.shape), iso=ds.iso,
                           storage=storage,
                           fps={n: fps[("paper", n, storage)][0] for n in PAPER_FILTERS},
                           kernel_fps={n: fps[("paper", n, storage)][1] for n in PAPER_FILTERS})
                row["ratio_to_box_nearest"] = {
                    n: row["fps"][n] / row["fps"]["box-nearest"] for n in PAPER_FILTERS
                }
                rows.append(row)
            for mode in modes:
                for name in args.filters.split(","):
                    (off, k_off), (on, k_on) = (fps[(mode, name, storage, s)]
                                                for s in (False, True))
                    mode_rows.append(dict(dataset=ds.label, mode=mode, filter=name,
                                          storage=storage, fps_off=off, fps_on=on,
                                          kernel_fps_off=k_off, kernel_fps_on=k_on))
                    print(f"{ds.label:<12}{mode:<5}{name:<16}{storage:<8}"
                          f"{off:8.2f}{on:8.2f} fps  x{on / off:.2f}", flush=True)
    result = dict(
        benchmark="bench_render",
        **environment(device),
        size=list(size),
        frames=args.frames,
        block_cells=args.block_cells,   # None: the renderer's default
        packet_rows=args.packet_rows,
        load_average_before=load_before[0],
        load_average_after=os.getloadavg()[0],
        settings="step = half the smallest spacing, no refinement, early termination, central "
        "differences, Blinn-Phong head light; dvr: bone, opacity 0 / 0.3 / 0.9 at 0.8 / 1.2 / 3 "
        "iso, corrected to the step, termination at 0.99; mip: window = data range",
        timing="fps: 1 / median wall time of Renderer.frame (kernel and read-back); "
        "kernel_fps: 1 / median kernel time from OpenCL profiling events",
        paper_fps=PAPER_FPS,
        rows=rows,
        modes=mode_rows,
        peer=peer_rows,
        peer_threads=threads,
        precisions=precision_rows,
    )
    print(markdown(result))
    write_results(out, result, markdown(result))


if __name__ == "__main__":
    sys.exit(main())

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
  compared as a check that both show the same surface.

Two figures per configuration, and what each times: frame fps, 1 / the wall time of
Renderer.frame (packing the camera, the kernel, reading the image and depth back: what a
viewer sees; the program is built and the volume uploaded once, in the Renderer), and kernel
fps, 1 / the bcl_render kernel's own time from OpenCL profiling events (a queue with
profiling enabled, used only here); medians over --frames rounds after a warm-up frame.
Writes JSON (default docs/results/bench_render.json) and the markdown tables beside it.
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np
import pyopencl as cl

import bcl
import peer_vtk
from bcl.filters.registry import PAPER_FILTERS
from bcl.report.measure import load_datasets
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


def mode_settings(ds, mode: str) -> dict:
    """Each mode's settings for a dataset, from its iso-value: iso at it; dvr through bone,
    opacity 0 at 0.8 iso, 0.3 at 1.2 iso, 0.9 at 3 iso (stent: 8, 12, 30); mip through the
    data range as window."""
    if mode == "iso":
        return dict(iso=ds.iso)
    if mode == "dvr":
        points = [(0.8 * ds.iso, 0.0), (1.2 * ds.iso, 0.3), (3.0 * ds.iso, 0.9)]
        return dict(tf=bcl.TransferFunction.from_colormap("bone", points))
    lo, hi = ds.volume.value_range
    return dict(window=((lo + hi) / 2, hi - lo))


def frame_run(volume, name, mode, storage, skipping, device, queue, camera, size,
              block_cells=None, **settings):
    """A frame of a Renderer made now (built and uploaded once), as a call to time that
    returns the kernel's own seconds."""
    r = bcl.Renderer(volume, name, mode=mode, device=device, storage=storage, skipping=skipping,
                     block_cells=block_cells)
    r.queue = queue

    def run() -> float:
        r.frame(camera, size, refine=False, **settings)
        ev = r.last_event
        return (ev.profile.end - ev.profile.start) * 1e-9

    return run


def peer_run(ds, camera, size, threads: int):
    """VTK's frame of the dataset as a call to time (returns None: no kernel time), and the
    fraction of the frame it covers."""
    step = 0.5 * min(ds.volume.spacing)
    window = peer_vtk.iso_window(ds.volume, ds.iso, camera, size, step, threads)
    window.Render()
    return window.Render, peer_vtk.covered(window)


def markdown(result: dict) -> str:
    lines = [
        f"Device: {result['device']} (driver {result['driver_version']}); "
        f"{result['size'][0]}x{result['size'][1]}, {result['frames']} interleaved rounds after "
        f"a warm-up, medians; load average {result['load_average_before']:.2f} before, "
        f"{result['load_average_after']:.2f} after. Each cell: frame fps (wall time of "
        f"Renderer.frame: kernel and read-back) / kernel fps (profiling events).",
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
                  f"{result['peer_threads']} threads, the `a` sub-lattice, an opacity step at "
                  "the iso-value) and bcl's iso mode (box-linear, default storage and "
                  "skipping), same camera, size and step, same rounds (frame fps):", "",
                  "| dataset | VTK fps | bcl fps | bcl / VTK | pixels covered, VTK / bcl |",
                  "|---|---|---|---|---|"]
        for row in result["peer"]:
            lines.append(f"| {row['dataset']} | {row['vtk']:.2f} | {row['bcl']:.2f} | "
                         f"{row['bcl'] / row['vtk']:.2f} | {row['vtk_covered']:.3f} / "
                         f"{row['bcl_covered']:.3f} |")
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
    ap.add_argument("--peer", choices=["auto", "vtk", "none"], default="auto",
                    help="time VTK beside bcl's iso mode: auto (when installed), vtk, none")
    ap.add_argument("--block-cells", type=int, default=None,
                    help="the skipping grid's block side in a-cells for the 'on' runs "
                         "(default: the renderer's, bcl.rendering.blocks)")
    ap.add_argument("--out", default=str(RESULTS / "bench_render.json"))
    add_device_option(ap)
    args = ap.parse_args(argv)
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
    threads = d.max_compute_units
    rows, mode_rows, peer_rows = [], [], []
    for ds in load_datasets(args.datasets):
        camera = bcl.Camera.framing(ds.volume.bounds, ds.azimuth, ds.elevation)
        runs = {}
        for storage in storages:
            for name in PAPER_FILTERS:
                runs[("paper", name, storage)] = frame_run(
                    ds.volume, name, "iso", storage, False, device, queue, camera, size,
                    iso=ds.iso)
            for mode in modes:
                for name in args.filters.split(","):
                    for skipping in (False, True):
                        runs[(mode, name, storage, skipping)] = frame_run(
                            ds.volume, name, mode, storage, skipping, device, queue, camera,
                            size, args.block_cells, **mode_settings(ds, mode))
        coverage = {}
        if peer:
            runs["vtk"], coverage["vtk"] = peer_run(ds, camera, size, threads)
            r = bcl.Renderer(ds.volume, "box-linear", device=device)
            frame = dict(camera=camera, size=size, refine=False, iso=ds.iso)
            coverage["bcl"] = float(np.mean(r.frame(**frame)[..., 3] > 0))
            runs["bcl"] = lambda r=r, frame=frame: r.frame(**frame)
        fps = interleaved_rates(runs, args.frames)
        if peer:
            peer_rows.append(dict(dataset=ds.label, vtk=fps["vtk"][0], bcl=fps["bcl"][0],
                                  vtk_covered=coverage["vtk"], bcl_covered=coverage["bcl"]))
            print(f"{ds.label:<12}peer: VTK {fps['vtk'][0]:.2f} fps, bcl {fps['bcl'][0]:.2f} fps",
                  flush=True)
        for storage in storages:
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
    )
    print(markdown(result))
    write_results(out, result, markdown(result))


if __name__ == "__main__":
    sys.exit(main())

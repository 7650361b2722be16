"""The files of `bcl report` in DIR: report.md, report.json, CSV tables, matplotlib plots and
the rendered frames. Each file is written under a temporary name and renamed, so a file in
DIR is whole or absent; the measurements come from bcl.report."""
from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np

from ..files.atomic import atomic_file, write_text
from ..filters.registry import PAPER_FILTERS
from .accuracy import error_image
from .lattices import best_per_lattice
from .measure import WARMUP_FRAMES, Report
from .paper import TABLE2_FPS
from .tables import (
    ACCURACY,
    IMAGES,
    LATTICE_SWEEP,
    MISSING,
    TABLE1,
    TABLE2,
    TABLES,
    markdown_table,
)


def check_output_dir(path: str | os.PathLike) -> Path:
    """DIR, created if missing, or a ValueError saying why it cannot be written."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValueError(f"cannot write the report to {out}: it is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"cannot create the report folder {out}: {exc.strerror}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write the report to {out}: permission denied")
    return out


def mode_settings_text(fs: dict) -> str:
    """One dataset's frame settings per mode (report.json's frame_settings), in words."""
    parts = [f"iso: iso-value {fs['iso']['iso']:g}, no hit refinement, "
             f"{fs['iso'].get('gradient', 'central')} gradients, the step of Table 2 "
             "(half the smallest spacing of the filter's volume)"]
    if "dvr" in fs:
        tf = fs["dvr"]["tf"]
        points = ", ".join(f"{v:.3g}: {a:g}" for v, a in tf["opacity"])
        lo, hi = tf.get("value_range") or (tf["opacity"][0][0], tf["opacity"][-1][0])
        parts.append(f"dvr: colormap {tf['colormap']} over {lo:.3g} to {hi:.3g}, opacity "
                     f"(value: opacity per {tf['reference_step']:.4g}) {points}, "
                     f"{'unshaded' if fs['dvr']['shading'] is None else 'shaded'}, early "
                     f"termination at {fs['dvr']['termination_opacity']:g}, step "
                     f"{fs['dvr']['step']:.4g}")
    if "mip" in fs:
        level, width = fs["mip"]["window"]
        parts.append(f"mip: window level {level:.3g}, width {width:.3g} (grey), "
                     f"step {fs['mip']['step']:.4g}")
    return "; ".join(parts)


# "What each lattice buys": the measures it answers for, each with whether higher is better
LATTICE_MEASURES = (("rmse", False), ("gradient_mean_deg", False), ("gradient_rms_deg", False),
                    ("gradient_p95_deg", False), ("ssim", True), ("lookups", False),
                    ("fps", True))


def lattice_winners(data: dict, rows: list[dict]) -> list[str]:
    """The section's answer from its own numbers, per dataset and measure: each lattice's
    best filter (prefiltered or not, from the accuracy rows), the lattices in order, the
    winner first. A dataset measured on one lattice only has nothing to compare."""
    out = []
    for label in dict.fromkeys(r["dataset"] for r in rows):
        mine = [r for r in rows if r["dataset"] == label]
        if len({r["lattice"] for r in mine}) < 2:
            continue
        for key, higher in LATTICE_MEASURES:
            column = ACCURACY.column(key)
            best: dict[str, dict] = {}
            for r in (r for r in mine if r[key] is not None):
                held = best.get(r["lattice"])
                if held is None or (r[key] > held[key] if higher else r[key] < held[key]):
                    best[r["lattice"]] = r
            if len(best) < 2:
                continue
            order = sorted(best.values(), key=lambda r: -r[key] if higher else r[key])
            ranked = "; ".join(f"{r['lattice'].upper()} {r['filter']} {column.show(r[key])}"
                               for r in order)
            out.append(f"- **{label}**, {column.heading(data)} "
                       f"({'higher' if higher else 'lower'} is better): "
                       f"**{order[0]['lattice'].upper()}** wins; {ranked}.")
    return out


def markdown(data: dict) -> str:
    dev, s = data["device"], data["settings"]
    w, h = s["size"]
    out = ["# bcl report", ""]
    if not data["complete"]:
        out += [
            "**Incomplete**: the run was interrupted; the tables hold what was finished "
            f"({MISSING} marks what was not measured).",
            "",
        ]
    out += [
        f"Device: **{dev['name']}** ({dev['type']}, {dev['compute_units']} compute units), "
        f"{dev['version']}, driver {dev['driver']}.",
        "Versions: " + ", ".join(f"{k} {v}" for k, v in data["versions"].items()) + ".",
        "",
        "## Datasets",
        "",
    ]
    out += [
        f"- **{ds['label']}** ({' x '.join(map(str, ds['shape_zyx'][::-1]))} x 2 = "
        f"{ds['samples']:,} samples, iso {ds['iso']:g}): {ds['made']}."
        for ds in data["datasets"].values()
    ]
    out += [
        "",
        "## Table 1: cost per evaluation",
        "",
        "Lookups are counted by the kernels themselves (the BCL_COUNT_FETCHES build) at "
        "random points; arithmetic is the number of operators and built-in calls in the "
        "filter's OpenCL source with its helpers expanded (bcl/kernels/opcount.py; a float3 "
        "operation "
        "counts once, fetch addressing not included).",
        "",
    ]
    out += TABLE1.markdown(data, TABLE1.rows(data))
    out += [
        "",
        "## Table 2: frames per second",
        "",
        f"{w} x {h}, {s['paper_settings']} (mode iso; dvr and mip as below); median of "
        f"{s['frames']} frames after {WARMUP_FRAMES} warm-up frames, wall time of Renderer.frame "
        "(kernel and read-back; the program is built and the volume uploaded once, before). "
        "The CC and FCC filters render the dataset's version on their lattice where there is "
        "one (ML: the same number of samples).",
        "",
    ]
    out += fps_markdown(data)
    out += ["", "Each mode's frame settings (the same for every filter; the frames are in "
            "sheets/):", "",
            *(f"- **{ds['label']}**: {mode_settings_text(ds['frame_settings'])}."
              for ds in data["datasets"].values())]
    out += ["", f"The paper ({data['paper']['device']}), frames per second at 512 x 512:", ""]
    out += paper_fps_markdown(data)
    acc = ACCURACY.rows(data)
    if acc:
        out += [
            "",
            "## Accuracy against the analytic signal",
            "",
            f"Values: {s['points']:,} uniform random points in the box of sub-lattice a, one "
            "cell away from its faces (seed "
            f"{s['seed']}). Gradient: central differences through the filter (offset half a "
            "spacing: what the ray caster shades with by default), and exact: the filter's own "
            "gradient (gradient='analytic'), against the analytic gradient, angle in degrees, "
            "where the true "
            "gradient is at least 5% of its largest. Images: PSNR and SSIM (scikit-image) of each "
            "rendering against the analytic rendering with the same settings "
            f"({s['storages'][0]} storage).",
            "",
        ]
        out += ACCURACY.markdown(data, acc, ACCURACY_KEYS)
        out += [
            "",
            "## What each lattice buys",
            "",
            "The same signal, reconstructed from about the same number of samples on the BCC "
            "lattice, on CC and on FCC (each lattice's filters on its own volume), each filter "
            "as it is and, where it has one, after its prefilter (bcl.prefilter: interpolating "
            "where it exists, the quasi-interpolant for the B-splines of BCC and FCC); the "
            "errors, SSIM (iso) and fps (iso, Table 2's frame) as above, lookups as Table 1 "
            "(a prefiltered filter is the same kernel: the same lookups and fps). Each "
            "lattice's best filter per measure, the winner first:",
            "",
            *lattice_winners(data, acc),
            "",
        ]
        out += ACCURACY.markdown(data, acc, LATTICE_BUYS_KEYS)
    out += sweep_markdown(data)
    images = IMAGES.rows(data)
    if images:
        out += [
            "",
            "## Images in every mode",
            "",
            "PSNR (dB) and SSIM (scikit-image, colour over black, data range 1) of each "
            "filter's rendering against the analytic rendering (the exact signal and gradient "
            "in the kernel) with the same camera, size, step and mode settings; higher is "
            "closer, inf and 1 are identical. Settings:",
            "",
            *(f"- **{ds['label']}**: {mode_settings_text(ds['frame_settings'])}."
              for ds in data["datasets"].values() if ds["analytic"]),
            "",
        ]
        out += images_markdown(data, images)
    if data["skipped"]:
        out += ["", "## Skipped", ""]
        out += [
            f"- {k['what']} of {k['filter']} on {k['dataset'] or 'any dataset'}: {k['reason']}"
            for k in data["skipped"]
        ]
    out += [
        "",
        "## Files",
        "",
        "report.json (every number), table1.csv, table2.csv, accuracy.csv, images.csv, "
        "lattices.csv, fps.png, error.png, error_images.png, lattices.png, frames/ (each "
        "rendering: DATASET_FILTER.png in mode iso, DATASET_MODE_FILTER.png in the others), "
        "sheets/ (DATASET_MODE.png: every "
        "filter's frame side by side, the analytic one first where there is one).",
        "",
    ]
    return "\n".join(out)


# report.md's two views of the accuracy table: the errors, and the lattices' comparison
ACCURACY_KEYS = ("dataset", "filter", "rmse", "max_error", "gradient_mean_deg",
                 "gradient_rms_deg", "gradient_p95_deg", "exact_gradient_mean_deg",
                 "exact_gradient_rms_deg", "exact_gradient_p95_deg", "psnr_db", "ssim")
LATTICE_BUYS_KEYS = ("dataset", "filter", "lattice", "lookups", "samples", "rmse",
                     "gradient_mean_deg", "gradient_rms_deg", "gradient_p95_deg", "ssim", "fps")
GROUP_KEYS = ("dataset", "mode", "storage")   # a row of Table 2 in report.md


def sweep_markdown(data: dict) -> list[str]:
    """The lattice sweep's section: how it was measured, its answer, the table."""
    sweep, rows = data.get("lattice_sweep"), LATTICE_SWEEP.rows(data)
    if not rows:
        return []
    lo, hi = sweep["box"]
    return [
        "",
        "## Error against samples on CC, BCC and FCC",
        "",
        "Marschner-Lobb sampled directly on each lattice at matched sample counts (BCC n^3 x "
        "2; CC and FCC the edge with about as many samples: n_cc^3, n_fcc^3 x 4), each "
        "filter on its own lattice's volumes; RMS error against the signal at "
        f"{sweep['points']:,} uniform random points in [{lo:.4g}, {hi:.4g}]^3 (seed "
        f"{sweep['seed']}; the same points for every filter and count), "
        f"{data['settings']['storages'][0]} storage. lattices.png plots it.",
        "",
        *best_per_lattice(sweep),
        "",
        *LATTICE_SWEEP.markdown(data, rows),
    ]


def fps_markdown(data: dict) -> list[str]:
    """Table 2 in report.md: one row per dataset, mode and storage, a column of frame rates
    per filter, then the ratios to box-nearest (table2.csv has a row per filter)."""
    fps, ratios = TABLE2.column("fps"), TABLE2.column("ratio_to_box_nearest")
    groups: dict[tuple, list[dict]] = {}
    for r in TABLE2.rows(data):
        groups.setdefault(tuple(r[k] for k in GROUP_KEYS), []).append(r)
    return markdown_table(
        [*(TABLE2.column(k).heading(data) for k in GROUP_KEYS), *data["filters"],
         ratios.heading(data)],
        [[*(TABLE2.column(k).show(v) for k, v in zip(GROUP_KEYS, group)),
          *(fps.show(r["fps"]) for r in cells),
          " / ".join(ratios.show(r["ratio_to_box_nearest"]) for r in cells)]
         for group, cells in groups.items()])


def paper_fps_markdown(data: dict) -> list[str]:
    """The paper's Table 2, in the columns of ours."""
    fps, ratios = TABLE2.column("fps"), TABLE2.column("ratio_to_box_nearest")
    return markdown_table(
        [TABLE2.column("dataset").heading(data), *PAPER_FILTERS, ratios.heading(data)],
        [[ds, *(fps.show(row[n]) for n in PAPER_FILTERS),
          " / ".join(ratios.show(row[n] / row["box-nearest"]) for n in PAPER_FILTERS)]
         for ds, row in TABLE2_FPS.items()])


def images_markdown(data: dict, rows: list[dict]) -> list[str]:
    """The image table in report.md: one row per dataset and filter, PSNR and SSIM per mode
    (images.csv has a row per mode)."""
    measures = [IMAGES.column(k) for k in ("psnr_db", "ssim")]
    modes = list(dict.fromkeys(r["mode"] for r in rows))
    cells = {(r["dataset"], r["filter"], r["mode"]): r for r in rows}
    return markdown_table(
        [IMAGES.column("dataset").heading(data), IMAGES.column("filter").heading(data),
         *(f"{m} {c.heading(data)}" for m in modes for c in measures)],
        [[label, name, *(c.show(cells[label, name, m][c.key]) for m in modes for c in measures)]
         for label, name in dict.fromkeys((r["dataset"], r["filter"]) for r in rows)])


def _save_figure(fig, path: Path) -> None:
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight")


def plots(report: Report, out: Path) -> list[Path]:
    """fps.png (per filter and dataset), error.png (RMS and max error per filter) and
    error_images.png (each rendering's per-pixel error against the analytic one)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data, written = report.data, []
    names = list(data["filters"])
    storage = data["settings"]["storages"][0]
    keys = list(data["datasets"])
    fig, ax = plt.subplots(figsize=(max(7.0, 0.75 * len(names)), 3.8))
    width = 0.8 / max(len(keys), 1)
    for i, key in enumerate(keys):
        vals = [
            data["filters"][n]["fps_by_storage"].get(storage, {}).get(key) or 0.0 for n in names
        ]
        ax.bar(np.arange(len(names)) + i * width, vals, width, label=data["datasets"][key]["label"])
    ax.set_xticks(np.arange(len(names)) + width * (len(keys) - 1) / 2, names, rotation=35,
                  ha="right")
    ax.set_ylabel("frames per second")
    ax.set_title(f"{data['device']['name'][:60]} ({storage})", fontsize=9)
    ax.legend()
    _save_figure(fig, out / "fps.png")
    plt.close(fig)
    written.append(out / "fps.png")

    acc = [r for r in ACCURACY.rows(data) if r["rmse"] is not None]
    if acc:
        fig, ax = plt.subplots(figsize=(7, 3.5))
        labels = [f"{r['filter']}\n{r['dataset']}" for r in acc]
        x = np.arange(len(acc))
        ax.bar(x - 0.2, [r["rmse"] for r in acc], 0.4, label="RMS error")
        ax.bar(x + 0.2, [r["max_error"] for r in acc], 0.4, label="max error")
        ax.set_xticks(x, labels, fontsize=7)
        ax.set_yscale("log")
        ax.set_ylabel("error against the analytic signal")
        ax.legend()
        _save_figure(fig, out / "error.png")
        plt.close(fig)
        written.append(out / "error.png")

    pairs = [
        (key, name, frames[name], frames["analytic"])
        for key, frames in report.frames.get("iso", {}).items()
        if "analytic" in frames
        for name in names
        if name in frames
    ]
    if pairs:
        fig, axes = plt.subplots(1, len(pairs), figsize=(2.6 * len(pairs), 3), squeeze=False)
        for ax, (key, name, img, ref) in zip(axes[0], pairs):
            im = ax.imshow(error_image(img, ref), cmap="magma", vmin=0.0, vmax=0.5)
            ax.set_title(f"{name} ({key})", fontsize=8)
            ax.axis("off")
        fig.colorbar(im, ax=axes[0].tolist(), shrink=0.8, label="|colour - analytic|")
        _save_figure(fig, out / "error_images.png")
        plt.close(fig)
        written.append(out / "error_images.png")
    sweep = data.get("lattice_sweep", {}).get("filters", {})
    if sweep:
        written.append(sweep_plot(plt, sweep, out / "lattices.png"))
    return written


SWEEP_COLOURS = {"cc": "tab:blue", "bcc": "tab:orange", "fcc": "tab:green"}
SWEEP_MARKERS = "osD^v<>pPX*h"


def sweep_plot(plt, filters: dict, path: Path) -> Path:
    """lattices.png: each filter's RMS error against its sample count, log-log, coloured by
    lattice (one marker per filter of a lattice)."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    seen: dict[str, int] = {}
    for name, f in filters.items():
        k = seen[f["lattice"]] = seen.get(f["lattice"], -1) + 1
        ax.plot(f["samples"], f["rmse"], marker=SWEEP_MARKERS[k % len(SWEEP_MARKERS)],
                color=SWEEP_COLOURS.get(f["lattice"], "black"),
                label=f"{name} ({f['lattice'].upper()})")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("samples")
    ax.set_ylabel("RMS error against Marschner-Lobb")
    ax.legend(fontsize=6, ncol=2)
    _save_figure(fig, path)
    plt.close(fig)
    return path


def frame_stems(keys) -> dict[str, str]:
    """A file-name stem per dataset key, safe inside frames/: a key may be a path
    ('/abs/x.bcc.zarr:12'), whose folders must not become folders (or escape --out); only
    letters, digits, '.', '-' and '_' are kept, and clashes get a number."""
    stems: dict[str, str] = {}
    for key in keys:
        base = Path(key.partition(":")[0]).name if ("/" in key or "\\" in key) else key
        stem = re.sub(r"[^A-Za-z0-9._-]+", "_", base).strip("._") or "dataset"
        unique, n = stem, 2
        while unique in stems.values():
            unique, n = f"{stem}-{n}", n + 1
        stems[key] = unique
    return stems


def write_report(report: Report, out: Path) -> list[Path]:
    """Every file of the report in `out` (already checked by check_output_dir)."""
    from ..files.images import write_image

    data = report.data
    written = [
        write_text(out / "report.json", json.dumps(data, indent=1, allow_nan=True)),
        write_text(out / "report.md", markdown(data)),
        *(write_text(out / table.csv_name, table.csv(data)) for table in TABLES),
    ]
    frames = out / "frames"
    frames.mkdir(exist_ok=True)
    stems = frame_stems(data["datasets"])
    for mode, by_dataset in report.frames.items():
        for key, by_filter in by_dataset.items():
            stem = stems[key] if mode == "iso" else f"{stems[key]}_{mode}"
            for name, img in by_filter.items():
                written.append(write_image(img, frames / f"{stem}_{name}.png"))
    written += sheets(report, out / "sheets", stems)
    written += plots(report, out)
    return written


def sheets(report: Report, folder: Path, stems: dict[str, str]) -> list[Path]:
    """sheets/DATASET_MODE.png: the mode's frames of a dataset side by side and labelled
    (as `bcl render --all-filters`), analytic first, then the filters in the report's order,
    so the filters compare at a glance."""
    from ..files.images import labelled_sheet, write_image

    folder.mkdir(exist_ok=True)
    order = ["analytic", *report.data["filters"]]
    return [
        write_image(labelled_sheet([(n, by_filter[n]) for n in order if n in by_filter]),
                    folder / f"{stems[key]}_{mode}.png")
        for mode, by_dataset in report.frames.items()
        for key, by_filter in by_dataset.items()
    ]

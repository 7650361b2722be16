"""`bcl report`: the paper's Tables 1 and 2 and an accuracy table, measured on one device.

Every number comes from a measurement made here: lookups from the fetch-counting build,
arithmetic from the kernel source (bcl.opcount), frames per second from timed renders,
errors against the analytic signal. `measure` returns a plain dict (what report.json holds);
bcl.report.files turns it into tables, CSV files and plots.
"""
from __future__ import annotations

import platform
import sys
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pyopencl as cl

from ..device import Device
from ..errors import DeviceError
from ..filters.prefilter import best_method, prefilter
from ..filters.registry import FILTERS, get_filter
from ..filters.sampling import count_fetches, sample
from ..kernels.opcount import operation_counts
from ..kernels.storage import STORAGES, resolve_storage
from ..lattice import datasets as builtin
from ..lattice.volume import BCCVolume, Volume
from ..rendering.camera import Camera
from ..rendering.modes import TERMINATION_OPACITY
from ..rendering.renderer import Renderer
from ..rendering.transfer import TransferFunction
from . import lattices
from .accuracy import angular_errors, central_gradient, image_errors, interior_points, value_errors
from .paper import PAPER, PAPER_DEVICE, TABLE1, TABLE2_FPS, paper_ratios
from .timing import median_seconds

# The lattices the report has datasets and renders for: a dataset is a BCC volume, the
# other lattices' filters render its twin on their lattice (ML only: "What each lattice buys").
REPORT_LATTICES = ("bcc", "cc", "fcc")
REPORT_FILTERS = tuple(n for n, f in FILTERS.items()   # "all": every filter of those
                       if f.lattice in REPORT_LATTICES)
LOOKUP_POINTS = 4096
IMAGE_MODES = ("iso", "dvr", "mip")   # Table 2's modes and the images', in this order
DVR_COLORMAP = "magma"
DVR_OPACITY = 0.3   # per step, from the iso-value up
DVR_RAMP = 0.1      # of the data range: the opacity ramps from 0 over this much below iso
DVR_COLOURS = 0.5   # the colormap spans the ramp and this much of the values above iso (the
                    # rest saturate at its bright end): over the whole range, a CT's soft
                    # tissue sits in magma's near-black low end and the frame reads dark

# Untimed frames before Table 2's timed ones. One was not enough on a cold PoCL cache
# (measured: ML at 128^2 timed at 1.1 fps after one warm-up frame from a fresh cache, 150-250
# fps on a warm one), most likely because the renderer sizes its launches from the speed its
# first frame measured and PoCL compiles each new launch shape at its first use
WARMUP_FRAMES = 3


@dataclass
class Dataset:
    """A volume to report on, with how it was made. `twins`: per other lattice, the same
    signal on it with about as many samples, for that lattice's filters (what each lattice
    buys); a lattice without a twin skips its filters' cells."""

    key: str
    label: str
    volume: BCCVolume
    iso: float
    made: str
    azimuth: float = 30.0
    elevation: float = 20.0
    twins: dict[str, Volume] = field(default_factory=dict)

    def volume_for(self, filter_name: str) -> Volume | None:
        lattice = get_filter(filter_name).lattice
        return self.volume if lattice == "bcc" else self.twins.get(lattice)


ML_EDGE = 64   # the paper's ML: 64^3 x 2 on BCC; its twins at as many samples (CC 81, FCC 51)


def sample_shape(volume: Volume) -> str:
    """'64^3 x 2', '81^3', '51^3 x 4': a cube volume's samples per axis and cosets."""
    cosets = volume.descriptor.cosets
    nx = volume.shape[2]
    size = f"{nx}^3" if volume.shape == (nx,) * 3 else " x ".join(map(str, volume.shape[::-1]))
    return size + (f" x {cosets}" if cosets > 1 else "")


def _ml() -> Dataset:
    twins = {lat: builtin.marschner_lobb(builtin.edge_matching(ML_EDGE, lat), lattice=lat)
             for lat in REPORT_LATTICES if lat != "bcc"}
    others = "; ".join(f"the {lat.upper()} filters use the same signal sampled on "
                       f"{lat.upper()}, {sample_shape(vol)} = {vol.samples:,} samples"
                       for lat, vol in twins.items())
    return Dataset("ml", f"ML {ML_EDGE}^3x2", builtin.marschner_lobb(ML_EDGE), 0.5,
                   "Marschner-Lobb (fM = 6, alpha = 0.25) sampled directly on the BCC lattice, "
                   f"{ML_EDGE}^3 samples per sub-lattice on [-1, 1]^3 ({2 * ML_EDGE**3:,} "
                   f"samples); {others}", twins=twins)


def _describe_source(source: dict) -> str:
    parts = [f"{source.get('package', 'a scan')} ({source.get('file', source.get('path', '?'))})"]
    if "method" in source:
        parts.append(f"converted to BCC by frequency-domain {source['method']} "
                     f"({source.get('boundary', '?')} boundary)")
    if "licence" in source:
        parts.append(f"licence {source['licence']}")
    if "note" in source:
        parts.append(source["note"])
    return "; ".join(parts)


def _stent() -> Dataset:
    vol = builtin.stent()
    return Dataset("stent", "stent CT", vol, 10.0, _describe_source(vol.source),
                   azimuth=90.0, elevation=5.0)


def _file(spec: str) -> Dataset:
    from ..files.lattice_file.read import load

    path, _, iso = spec.partition(":")
    vol = load(path)
    if not isinstance(vol, BCCVolume):
        raise ValueError(f"{path} holds a volume on the {vol.lattice.upper()} lattice; the "
                         f"report needs a BCC volume (make one with 'bcl convert')")
    if vol.coefficients_for is not None:
        raise ValueError(f"{path} holds coefficients for filter {vol.coefficients_for!r}, not "
                         f"samples; the report compares every filter on samples: give it the "
                         f"file converted without --prefilter")
    level = float(iso) if iso else vol.statistics.iso   # as bcl render: from the data
    return Dataset(spec, Path(path).name, vol, level, _describe_source(getattr(vol, "source", {})))


BUILTIN_DATASETS = {"ml": _ml, "stent": _stent}


def load_datasets(spec: str | Sequence[str]) -> list[Dataset]:
    """Datasets from 'ml', 'stent' or PATH[:ISO] of a BCC file, comma-separated or a list."""
    names = [s.strip() for s in (spec.split(",") if isinstance(spec, str) else spec) if s.strip()]
    if not names:
        raise ValueError("no datasets given; valid: ml, stent, or PATH[:ISO] of a BCC file")
    out = []
    for name in names:
        if name in BUILTIN_DATASETS:
            out.append(BUILTIN_DATASETS[name]())
        elif Path(name.partition(":")[0]).exists():
            out.append(_file(name))
        else:
            raise ValueError(f"unknown dataset {name!r}; valid: {', '.join(BUILTIN_DATASETS)}, "
                             f"or PATH[:ISO] of an existing BCC file")
    return out


def parse_filters(spec: str | Sequence[str]) -> list[str]:
    """'all' or a comma-separated list of filter names (unknown names list the valid ones)."""
    names = list(REPORT_FILTERS) if spec == "all" else (
        [s.strip() for s in spec.split(",") if s.strip()] if isinstance(spec, str) else list(spec))
    for name in names:
        f = get_filter(name)
        if f.lattice not in REPORT_LATTICES:
            raise ValueError(f"filter {name!r} reconstructs {f.lattice.upper()} volumes, which "
                             f"the report does not measure; valid: all, "
                             f"{', '.join(REPORT_FILTERS)}")
    if not names:
        raise ValueError(f"no filters given; valid: all, {', '.join(FILTERS)}")
    return names


@dataclass
class Settings:
    """What the report measures with. The renders follow the paper: equidistant steps of half
    the smallest spacing, first hit, early termination, Blinn-Phong head light, central
    differences (offset half the smallest spacing), no hit refinement."""

    size: tuple[int, int] = (512, 512)
    frames: int = 5
    points: int = 1_000_000
    storages: tuple[str, ...] = ("auto",)
    seed: int = 0
    quick: bool = False
    paper_settings: str = field(default=(
        "equidistant steps of half the smallest spacing, first hit, early ray termination, "
        "Blinn-Phong head light, gradients by central differences (offset half the smallest "
        "spacing), no hit refinement; empty-space skipping as bcl.Renderer does by default "
        "(for dvr and iso, not mip: it changes no pixel, only the time; the paper marches "
        "every step)"), init=False)

    def __post_init__(self) -> None:
        w, h = self.size
        if min(w, h) < 1 or self.frames < 1 or self.points < 1:
            raise ValueError(f"size, frames and points must be positive, got size {w}x{h}, "
                             f"frames {self.frames}, points {self.points}")
        for st in self.storages:
            if st not in ("auto", *STORAGES):
                raise ValueError(f"unknown storage {st!r}; expected auto or one of {STORAGES}")


QUICK = dict(size=(128, 128), frames=2)


def device_info(device: Device) -> dict:
    d = device.cl_device
    return {"name": device.name, "platform": d.platform.name.strip(), "driver": d.driver_version,
            "version": d.version.strip(), "type": cl.device_type.to_string(d.type),
            "compute_units": d.max_compute_units}


def versions() -> dict:
    import scipy
    import skimage

    from .. import __version__
    return {"bcl": __version__, "pyopencl": cl.VERSION_TEXT, "numpy": np.__version__,
            "scipy": scipy.__version__, "scikit-image": skimage.__version__,
            "python": sys.version.split()[0], "host": platform.platform()}


def frame_settings(ds: Dataset) -> dict[str, dict]:
    """Each mode's frame settings for `ds`, as report.json states them and the frames (and
    Table 2's timed frames) are rendered from (docs/report.md, "Images in every mode"): iso
    the Table 2 frame's; dvr a colormap from just below the iso-value to halfway from it to
    the maximum (DVR_COLOURS), DVR_OPACITY per step from the iso-value up (ML's rings show
    on the top and sides); mip a window over the data range. Only the iso-value and the
    data range go in, so a dataset without an analytic signal (the stent CT, a user's file)
    gets them too. dvr and mip name their step and reference step, so the CC twin (finer
    spacing, so a finer default step) marches the same as the BCC volume and the analytic
    frame."""
    lo, hi = ds.volume.value_range
    span = (hi - lo) or 1.0   # a constant volume: still a valid ramp and window
    step = 0.5 * min(ds.volume.spacing)
    # an iso-value at or above the maximum: the opacity ramp ends there (an empty frame)
    opacity = [[ds.iso - DVR_RAMP * span, 0.0], [ds.iso, DVR_OPACITY]]
    opacity += [[hi, DVR_OPACITY]] if hi > ds.iso else []
    colours = [opacity[0][0], ds.iso + DVR_COLOURS * (hi - ds.iso) if hi > ds.iso else ds.iso]
    return {
        "iso": {"iso": ds.iso, "refine": False, "gradient": "central"},   # the paper's
        "dvr": {"step": step, "tf": {"colormap": DVR_COLORMAP, "opacity": opacity,
                                     "value_range": colours, "reference_step": step},
                "shading": None, "termination_opacity": TERMINATION_OPACITY},
        "mip": {"step": step, "window": [(lo + hi) / 2, span]},
    }


class Task(NamedTuple):
    what: str
    filter: str
    dataset: str | None
    run: Callable[[], None]


class Report:
    """The result being filled in, task by task; `data` is report.json."""

    def __init__(self, device: Device, sets: list[Dataset], filters: list[str], settings: Settings):
        self.device, self.sets, self.filters, self.settings = device, sets, filters, settings
        self.storages = [resolve_storage(s, device) for s in settings.storages]
        self.frames: dict[str, dict[str, dict[str, np.ndarray]]] = {}   # mode, dataset, filter
        self.data = {
            "report": "bcl report",
            "complete": False,
            "interrupted": False,
            "device": device_info(device),
            "versions": versions(),
            "settings": {**asdict(settings), "storages": self.storages},
            "datasets": {
                s.key: {
                    "label": s.label,
                    "shape_zyx": list(s.volume.shape),
                    "samples": s.volume.samples,
                    "iso": s.iso,
                    "made": s.made,
                    "analytic": s.volume.signal is not None,
                    "camera": {"azimuth": s.azimuth, "elevation": s.elevation},
                    "frame_settings": frame_settings(s),
                }
                for s in sets
            },
            "paper": {
                "source": PAPER,
                "device": PAPER_DEVICE,
                "table1": TABLE1,
                "table2_fps": TABLE2_FPS,
                "table2_ratios_ml": paper_ratios("ML"),
            },
            "filters": {
                name: {
                    "summary": get_filter(name).summary,
                    "lattice": get_filter(name).lattice,
                    "paper": TABLE1.get(name),
                    "fps": {},
                    "fps_by_storage": {},
                    "fps_by_mode": {},
                    "samples": {},
                    "images": {},
                }
                for name in filters
            },
            "skipped": [],
        }
        edges = lattices.sweep_edges(settings.quick)
        self.data["lattice_sweep"] = {"edges": edges, "points": lattices.SWEEP_POINTS,
                                      "seed": settings.seed,
                                      "box": list(lattices.sweep_box(edges)), "filters": {}}

    def skip(self, what: str, filter: str, dataset: str | None, reason: str) -> None:
        self.data["skipped"].append(
            {
                "what": what,
                "filter": filter,
                "dataset": dataset,
                "reason": " ".join(str(reason).split()),
            }
        )

    def tasks(self) -> list[Task]:
        """Every measurement, in the order they run."""
        out = [Task("lookups", name, None, lambda n=name: self.table1(n)) for name in self.filters]
        for ds in self.sets:
            analytic = ds.volume.signal is not None
            if analytic:
                out += [Task(f"analytic frame ({m})", "analytic", ds.key,
                             lambda d=ds, m=m: self.analytic_frame(d, m)) for m in IMAGE_MODES]
            for name in self.filters:
                if ds.volume_for(name) is None:   # one skip per cell, not per mode and storage
                    lattice = get_filter(name).lattice.upper()
                    out.append(Task("fps", name, ds.key, lambda n=name, d=ds, lat=lattice:
                                    self.skip("fps", n, d.key, f"{d.label} has no {lat} version "
                                              f"with the same number of samples")))
                    continue
                out += [Task(f"fps ({m}, {st})", name, ds.key,
                             lambda n=name, d=ds, s=st, m=m: self.fps(n, d, s, m))
                        for m in IMAGE_MODES for st in self.storages]
                if analytic:
                    out.append(
                        Task("accuracy", name, ds.key, lambda n=name, d=ds: self.accuracy(n, d))
                    )
                    if best_method(name, self.device) is not None:
                        out.append(Task("accuracy (prefiltered)", name, ds.key,
                                        lambda n=name, d=ds: self.accuracy(n, d, True)))
        out += [Task("lattice sweep", name, None, lambda n=name: self.lattice_sweep(n))
                for name in lattices.sweep_filters(self.filters)]
        return out

    def lattice_sweep(self, name: str) -> None:
        """`name`'s RMS error on Marschner-Lobb at each matched sample count of its lattice
        (bcl.report.lattices), into report.json's lattice_sweep."""
        sweep = self.data["lattice_sweep"]
        points = lattices.sweep_points(sweep["box"], sweep["points"], sweep["seed"])
        sweep["filters"][name] = lattices.lattice_errors(name, sweep["edges"], points,
                                                         self.device, self.storages[0])

    def table1(self, name: str) -> None:
        f = get_filter(name)
        entry = self.data["filters"][name]
        entry["operations"] = operation_counts(f)
        vol = next((v for v in (ds.volume_for(name) for ds in self.sets) if v is not None), None)
        if vol is None:
            self.skip("lookups", name, None, f"no dataset on the {f.lattice.upper()} lattice")
            return
        pts = interior_points(vol, LOOKUP_POINTS, self.settings.seed)
        # Table 1 counts texture lookups: on images wherever the device has them (on
        # buffers a tricubic filter reads its 64 nearest samples per coset instead)
        storage = "image" if self.device.limits.image_support else self.storages[0]
        counts = count_fetches(vol, pts, name, device=self.device, storage=storage)
        entry["lookups_storage"] = storage
        entry["lookups"] = int(np.median(counts))
        entry["lookups_range"] = [int(counts.min()), int(counts.max())]

    def _frame_args(self, ds: Dataset, mode: str = "iso") -> dict:
        """Renderer.frame's arguments, made from the settings report.json states."""
        args = dict(self.data["datasets"][ds.key]["frame_settings"][mode])
        if "tf" in args:
            args["tf"] = TransferFunction.from_dict(args["tf"])
        camera = Camera.framing(ds.volume.bounds, ds.azimuth, ds.elevation)
        return dict(camera=camera, size=self.settings.size, **args)

    def _keep(self, mode: str, ds: Dataset, name: str, frame: np.ndarray) -> None:
        self.frames.setdefault(mode, {}).setdefault(ds.key, {})[name] = frame

    def analytic_frame(self, ds: Dataset, mode: str = "iso") -> None:
        renderer = Renderer(ds.volume, "analytic", mode=mode, device=self.device)
        self._keep(mode, ds, "analytic", renderer.frame(**self._frame_args(ds, mode)))

    def fps(self, name: str, ds: Dataset, storage: str, mode: str = "iso") -> None:
        """Table 2's cell of `name` on `ds` in `mode` with `storage`: 1 / the median wall time
        of `frames` consecutive frames after a warm-up one. The first storage's last frame is
        the one kept (frames/, the sheets) and compared with the analytic frame."""
        vol = ds.volume_for(name)
        renderer = Renderer(vol, name, mode=mode, device=self.device, storage=storage)
        if renderer.bricks is not None:   # Table 2 times whole volumes, not bricked frames
            mib = sum(p.nbytes for p in vol.planes) / 2**20
            raise DeviceError(f"{ds.label} ({mib:.1f} MiB of samples) does not fit "
                              f"{self.device.name} in one piece; the report times whole "
                              f"volumes only (bcl.Renderer draws it in bricks)")
        kw = self._frame_args(ds, mode)
        last = {}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an iso outside the range: an empty frame, counted
            seconds = median_seconds(
                lambda: last.update(frame=renderer.frame(**kw)), self.settings.frames,
                warmup=WARMUP_FRAMES)
        fps, frame = 1.0 / seconds, last["frame"]
        entry = self.data["filters"][name]
        entry["fps_by_mode"].setdefault(mode, {}).setdefault(storage, {})[ds.key] = fps
        if mode == "iso":   # where Table 2's iso numbers always were
            entry["fps_by_storage"].setdefault(storage, {})[ds.key] = fps
        if storage == self.storages[0]:
            if mode == "iso":
                entry["fps"][ds.key] = fps
            entry["samples"][ds.key] = vol.samples
            self._keep(mode, ds, name, frame)
            self._compare(name, ds, mode)

    def accuracy(self, name: str, ds: Dataset, prefiltered: bool = False) -> None:
        """Value and gradient errors of `name` on `ds` (its images are compared in `fps`);
        `prefiltered`: reconstructing bcl.prefilter's coefficients instead, stored
        under the entry's "prefiltered" key with the method used."""
        vol = ds.volume_for(name)
        if vol is None:
            lattice = get_filter(name).lattice.upper()
            self.skip("accuracy", name, ds.key, f"{ds.label} has no {lattice} version")
            return
        entry = self.data["filters"][name]
        if prefiltered:
            method = best_method(name, self.device)
            vol = prefilter(vol, name, method, device=self.device)
            entry = entry.setdefault("prefiltered", {"method": method})
            self._compare_prefiltered(name, ds, vol, entry)
        signal = ds.volume.signal
        pts = interior_points(ds.volume, self.settings.points, self.settings.seed)
        st = self.storages[0]
        values = sample(vol, pts, name, device=self.device, storage=st)
        for key, v in value_errors(values, signal(*pts.T)).items():
            entry.setdefault(key, {})[ds.key] = v
        delta = 0.5 * min(vol.spacing)
        truth = signal.gradient(*pts.T)
        grad = central_gradient(vol, pts, name, delta, device=self.device, storage=st)
        entry.setdefault("gradient", {})[ds.key] = angular_errors(grad, truth)
        if get_filter(name).derivatives >= 1:   # the exact gradient (gradient="analytic")
            exact = sample(vol, pts, name, device=self.device, storage=st, derivatives=1)
            entry.setdefault("exact_gradient", {})[ds.key] = angular_errors(exact[:, 1:], truth)

    def _compare(self, name: str, ds: Dataset, mode: str) -> None:
        """PSNR and SSIM of `name`'s frame against the analytic one, same mode and settings,
        under the entry's images.<mode>; iso's also stand at the entry's top level."""
        frames = self.frames.get(mode, {}).get(ds.key, {})
        if "analytic" not in frames or name not in frames:
            return
        errors = image_errors(frames[name], frames["analytic"])
        entry = self.data["filters"][name]
        entry["images"].setdefault(mode, {})[ds.key] = errors
        if mode == "iso":
            for key, v in errors.items():
                entry.setdefault(key, {})[ds.key] = v

    def _compare_prefiltered(self, name: str, ds: Dataset, coefficients: Volume,
                             entry: dict) -> None:
        """PSNR and SSIM of the iso frame of `name` reconstructing `coefficients` (its
        prefilter's) against the analytic frame, into `entry` (the filter's "prefiltered"):
        the same settings and storage as the filter's own iso frame, and its program (the
        same filter, mode and storage: only the volume differs)."""
        analytic = self.frames.get("iso", {}).get(ds.key, {}).get("analytic")
        if analytic is None:
            return
        renderer = Renderer(coefficients, name, mode="iso", device=self.device,
                            storage=self.storages[0])
        with warnings.catch_warnings(record=True) as said:
            warnings.simplefilter("always")
            frame = renderer.frame(**self._frame_args(ds, "iso"))
        if said:   # an iso-value outside the coefficients' range: an empty frame, not scored
            self.skip("prefiltered image", name, ds.key, str(said[0].message))
            return
        for key, v in image_errors(frame, analytic).items():
            entry.setdefault(key, {})[ds.key] = v

    def ratios(self) -> None:
        """fps over box-nearest's, per dataset, where both were measured."""
        base = self.data["filters"].get("box-nearest", {}).get("fps", {})
        for entry in self.data["filters"].values():
            entry["fps_ratio_to_box_nearest"] = {
                k: v / base[k] for k, v in entry["fps"].items() if k in base and base[k] > 0
            }


def measure(
    device: Device,
    sets: list[Dataset],
    filters: list[str],
    settings: Settings,
    progress: bool | None = None,
) -> Report:
    """Run every measurement; a DeviceError or OpenCL error skips that cell with its reason,
    Ctrl-C stops and marks the report interrupted (what was finished stays)."""
    from tqdm import tqdm

    report = Report(device, sets, filters, settings)
    bar = tqdm(
        report.tasks(),
        desc="bcl report",
        unit="task",
        file=sys.stderr,
        disable=None if progress is None else not progress,
    )
    try:
        for task in bar:
            bar.set_postfix_str(f"{task.what} {task.filter} {task.dataset or ''}")
            try:
                task.run()
            except (DeviceError, cl.Error) as exc:
                report.skip(task.what, task.filter, task.dataset, f"{type(exc).__name__}: {exc}")
        report.data["complete"] = True
    except KeyboardInterrupt:
        report.data["interrupted"] = True
    finally:
        bar.close()
        report.ratios()
    return report

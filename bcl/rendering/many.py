"""Many frames of one volume, on a dask.distributed cluster or in this process
(`bcl.render_many`, `bcl render FILE --orbit N --out FOLDER --scheduler ADDRESS`;
docs/rendering.md, "Frames on a cluster").

Each worker keeps one renderer per volume and settings (the volume read once per worker from
its path, or sent once to every worker), so a frame's task only carries its camera. The
frames come back to the caller, which writes each one atomically (bcl/files/atomic.py) as it
arrives: Ctrl-C leaves only whole frames.
"""
from __future__ import annotations

import os
import re
import threading
import uuid
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..lattice.volume import Volume
from .camera import Camera, orbit_direction

MARKER = ".bcl-frames"    # the file that says a frames folder is bcl's
FRAME = "frame_{:04d}.png"
FRAME_NAME = re.compile(r"frame_\d{4,}\.png")
SCHEDULER_TIMEOUT = 5.0   # seconds a scheduler has to answer

# on each worker: renderers by (volume token, filter, mode, options), the most recent last
KEPT_RENDERERS = 4
_RENDERERS: dict[tuple, Any] = {}
_LOCK = threading.Lock()


def orbit_cameras(bounds, frames: int, elevation: float = 20.0, fov: float = 30.0,
                  aspect: float = 1.0, start: float = 30.0) -> list[Camera]:
    """`frames` cameras around the box `bounds` at `elevation`, evenly in azimuth from
    `start`, each framing the box as `bcl render` frames it."""
    if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
        raise ValueError(f"an orbit takes a whole number of frames >= 1, got {frames!r}")
    return [Camera.fit(bounds, orbit_direction(start + 360.0 * k / frames, elevation),
                       (0.0, 0.0, 1.0), fov, aspect=aspect)
            for k in range(frames)]


def read_cameras(path: str | os.PathLike) -> list[Camera]:
    """The cameras of a JSON file: a non-empty list of {"eye": [x, y, z], "target": [x, y,
    z], "up": [x, y, z], "fov": degrees} (up and fov optional); ValueError naming the file
    and the camera otherwise."""
    from ..files.jsonfile import read_json

    def refuse(name: str):
        raise ValueError(f"cameras file {path}: {name} is not a number a camera may hold")

    spec = read_json(path, "cameras file", parse_constant=refuse)
    if not isinstance(spec, list) or not spec:
        raise ValueError(f"cameras file {path}: give a non-empty JSON list of cameras, got "
                         f"{type(spec).__name__ if spec else 'an empty list'}")
    cameras = []
    for k, cam in enumerate(spec):
        if not isinstance(cam, dict) or not {"eye", "target"} <= set(cam) \
                or set(cam) - {"eye", "target", "up", "fov"}:
            raise ValueError(f'cameras file {path}: camera {k} must be {{"eye": [x, y, z], '
                             f'"target": [x, y, z], "up": [x, y, z], "fov": degrees}} (up '
                             f'and fov optional)')
        try:
            cameras.append(Camera(**cam))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"cameras file {path}: camera {k}: {exc}") from None
    return cameras


def check_frames_folder(out: str | os.PathLike, force: bool = False) -> Path:
    """The folder frames go to: a new or empty one, or with `force` one that bcl filled (its
    marker and frames, nothing else); anything else is refused, so frames never land among
    files bcl did not write."""
    folder = Path(out)
    if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
        raise ValueError(f"--out {folder}: not a folder; frames of an orbit go to a folder "
                         f"(it is made if missing)")
    if folder.is_dir():
        entries = sorted(p.name for p in folder.iterdir())
        if entries and not force:
            raise ValueError(f"--out {folder} exists and is not empty; pass --force "
                             f"(force=True) to replace the frames bcl wrote there")
        other = [e for e in entries if e != MARKER and not (
            FRAME_NAME.fullmatch(e) and (folder / e).is_file() and not (folder / e).is_symlink())]
        if entries and (MARKER not in entries or other):
            shown = ", ".join(other[:3]) or "no " + MARKER
            raise ValueError(f"--force replaces only a frames folder that bcl wrote, and "
                             f"{folder} holds other things ({shown}); choose another --out")
    elif not folder.parent.is_dir():
        raise ValueError(f"--out {folder}: folder {folder.parent} does not exist")
    return folder


def connect(address: str, timeout: float = SCHEDULER_TIMEOUT):
    """A dask.distributed client of the scheduler at `address`, or a ValueError naming it
    when none answers within `timeout` seconds."""
    from distributed import Client

    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise ValueError(f"--scheduler {address}: no dask scheduler answered within "
                         f"{timeout:g} s ({type(exc).__name__}: "
                         f"{' '.join(str(exc).split())[:100]}); start one (dask scheduler) "
                         f"or give its address, e.g. tcp://HOST:8786") from None


def render_many(volume_or_path: Volume | str | os.PathLike, cameras: Sequence[Camera], *,
                client=None, out: str | os.PathLike | None = None, force: bool = False,
                size: Sequence[int] = (512, 512), filter: str | None = None,
                mode: str = "iso", level: int | str = 0,
                renderer_options: Mapping[str, Any] | None = None,
                progress: Callable[[int, int], None] | None = None,
                **settings: Any) -> list[np.ndarray] | list[Path]:
    """The frame of every camera: on `client`'s dask.distributed workers (one renderer per
    worker, the volume read there once from its path, or a Volume sent once), else in this
    process. `renderer_options` are Renderer's keywords (storage, precision, skipping,
    device_memory); the settings are Renderer.frame's. With `out` (a folder,
    check_frames_folder) each frame is written there atomically as it arrives,
    frame_0000.png on, and the paths are returned; else the frames, in camera order.
    `level` is the pyramid level a path is read at, or "auto": per frame the coarsest
    whose voxel covers at most a pixel (bcl/rendering/levels.py). `progress(done, total)`
    is called after each frame."""
    cameras = list(cameras)
    if not cameras or not all(isinstance(c, Camera) for c in cameras):
        raise ValueError("cameras must be a non-empty list of bcl.Camera")
    options = dict(renderer_options or {})
    folder = None if out is None else check_frames_folder(out, force)
    if isinstance(volume_or_path, (str, os.PathLike)):
        levels = _frame_levels(volume_or_path, level, cameras, size)
        sources: list = [(os.fspath(volume_or_path), k) for k in levels]
    elif level not in (0, "auto"):
        raise ValueError(f"level {level!r} is for a volume file's pyramid; a volume in "
                         f"memory has one level")
    else:
        sources = [volume_or_path] * len(cameras)
    rest = (filter, mode, tuple(sorted(options.items())))
    if isinstance(sources[0], tuple):   # a renderer per level of the file
        tokens = [(s, *rest) for s in sources]
    else:                               # one for the volume sent
        tokens = [(uuid.uuid4().hex, *rest)] * len(cameras)
    if folder is not None:
        folder.mkdir(exist_ok=True)
        (folder / MARKER).touch()
    results: list = [None] * len(cameras)

    def arrived(k: int, frame: np.ndarray) -> None:
        if folder is None:
            results[k] = frame
        else:
            from ..files.images import write_image

            results[k] = write_image(frame, folder / FRAME.format(k))
        if progress is not None:
            progress(sum(r is not None for r in results), len(cameras))

    if client is None:
        renderers: dict = {}
        for k, camera in enumerate(cameras):
            if tokens[k] not in renderers:
                renderers[tokens[k]] = _renderer(sources[k], tokens[k])
            arrived(k, renderers[tokens[k]].frame(camera, tuple(size), **settings))
        return results
    from distributed import as_completed

    if not isinstance(sources[0], tuple):
        sources = [client.scatter(sources[0], broadcast=True)] * len(cameras)
    futures = {client.submit(render_frame, sources[k], tokens[k], camera, tuple(size),
                             settings, pure=False): k for k, camera in enumerate(cameras)}
    try:
        for future in as_completed(futures):
            arrived(futures[future], future.result())
    finally:
        client.cancel(list(futures))
    return results


def _frame_levels(path, level: int | str, cameras: list[Camera], size: Sequence[int]
                  ) -> list[int]:
    """The level of the file at `path` each frame reads: `level`, or for "auto" the
    coarsest whose voxel covers at most a pixel (bcl/rendering/levels.py)."""
    if level != "auto":
        return [level] * len(cameras)
    from ..files.lattice_file.metadata import open_file
    from .levels import Pyramid

    pyramid = Pyramid.of_file(open_file(path))
    return [pyramid.level_for(c, size) for c in cameras]


def render_frame(source, token: tuple, camera: Camera, size: tuple[int, int],
                 settings: dict[str, Any]) -> np.ndarray:
    """One frame by this worker's renderer for `token` (made on first use: the volume read
    from `source`'s (path, level), or `source` itself); a worker of several threads draws
    one frame at a time (its renderer, on its one device, is not shared between threads)."""
    with _LOCK:
        renderer = _RENDERERS.pop(token, None)
        if renderer is None:
            renderer = _renderer(source, token)
        _RENDERERS[token] = renderer             # the most recent last
        while len(_RENDERERS) > KEPT_RENDERERS:  # a long-lived worker's older volumes go
            _RENDERERS.pop(next(iter(_RENDERERS)))
        # one frame at a time per worker: a renderer is not shared between threads
        return renderer.frame(camera, size, **settings)


def _renderer(source, token: tuple):
    """The renderer `token` names: its volume from `source`, streamed from the file where
    a device memory budget is given (bcl/rendering/bricks.py), else read whole."""
    from .renderer import Renderer

    _, filter, mode, options = token
    options = dict(options)
    if isinstance(source, tuple):
        path, level = source
        if options.get("device_memory") is not None:
            from ..files.lattice_file.stream import stream
            volume = stream(path, level)
        else:
            from ..files.lattice_file.read import load
            volume = load(path, level)
    else:
        volume = source
    return Renderer(volume, filter, mode=mode, **options)

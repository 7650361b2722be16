"""Snapshots: a session's current view as a full-resolution PNG (through OpenImageIO, as
`bcl render` writes) beside a JSON file with the exact camera and settings that made it, and
the reader `bcl render --camera FILE.json` replays it with."""
from __future__ import annotations

import itertools
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..files.atomic import Reservation, reserve, write_text
from ..files.images import write_image
from ..files.jsonfile import read_json
from ..rendering.camera import Camera
from ..rendering.modes import MODES, check_settings, get_mode
from ..rendering.settings import Transfer
from ..rendering.transfer import TransferFunction
from .controls import declarations, json_value
from .core import Viewer, ViewState
from .messages import BadMessage, _number, _pair, _step, _text, _triple, setting_check

# a camera file's own keys (`camera` is required); besides them it holds its mode's settings
# (but step, one of these), each by its declared name
CAMERA_KEYS = ("camera", "orbit", "volume", "filter", "mode", "step", "size")


def camera_json(state: ViewState, viewer: Viewer | None = None) -> dict:
    """The frame's inputs: the camera as bcl.Camera takes it, the orbit, filter and the
    settings of its mode (a transfer function in data units, as TransferFunction.from_dict
    takes it: the file needs no preset table to be replayed)."""
    cam = state.orbit.camera()
    out: dict[str, Any] = {
        "camera": {"eye": list(map(float, cam.eye)), "target": list(map(float, cam.target)),
                   "up": list(map(float, cam.up)), "fov": float(cam.fov)},
        "orbit": state.orbit.to_json(), "filter": state.spec, "mode": state.mode,
        "step": state.step, "size": list(state.size)}
    if viewer is not None:
        out["volume"] = viewer.label
        for name, value in viewer.settings(state).items():   # the mode's, as it renders them
            out[name] = viewer.tf_json(state) if name == "tf" else json_value(value)
    return out


def write_snapshot(viewer: Viewer, state: ViewState,
                   path: str | os.PathLike) -> tuple[Path, Path]:
    """Render `state` at full size and write PATH (an image; .png) and PATH's .json, each
    atomically (an existing file at either name is replaced: the caller named it). The
    side-by-side panes are not part of it: a snapshot is the single view of `state.filter`."""
    path = Path(path)
    rgba, text = _render(viewer, state)
    return write_image(rgba, path), write_text(path.with_suffix(".json"), text)


def snapshot_into(viewer: Viewer, state: ViewState, folder: str | os.PathLike,
                  rgba: np.ndarray | None = None, stem: str = "bcl-view") -> tuple[Path, Path]:
    """A snapshot (`write_snapshot`) under the first free pair of names FOLDER/STEM-NNNN.png
    and .json, picked by the server, never the client. Both names are reserved before
    anything is written (`reserve_pair`), so an existing file or link of either name, or
    another server writing into the same folder, is never replaced; each file then fills its
    reserved name atomically, and a pair that cannot be completed is removed. `rgba`: the
    frame when the caller rendered it already (the server does, one tile per turn)."""
    rgba, text = _render(viewer, state, rgba)
    image, meta = reserve_pair(Path(folder), stem)
    try:
        write_image(rgba, image.path, place=image.place)
        write_text(meta.path, text, place=meta.place)
    except BaseException:
        image.release()
        meta.release()
        raise
    return image.path, meta.path


def reserve_pair(folder: Path, stem: str = "bcl-view") -> tuple[Reservation, Reservation]:
    """Reservations (`atomic.reserve`) of FOLDER/STEM-NNNN.png and .json for the first NNNN
    where both names are free: a number either of whose names exists in any form (a file,
    a folder, a dangling link) is skipped."""
    for n in itertools.count(1):
        image = reserve(folder / f"{stem}-{n:04d}.png")
        meta = image and reserve(folder / f"{stem}-{n:04d}.json")
        if meta is not None:
            return image, meta
        if image is not None:
            image.release()
    raise AssertionError("itertools.count never ends")


def _render(viewer: Viewer, state: ViewState,
            rgba: np.ndarray | None = None) -> tuple[np.ndarray, str]:
    """The snapshot's pixels at full size (rendered here unless given: the server renders
    them tile by tile) and its camera file's text."""
    if rgba is None:
        viewer.wait_for_builds(state)
        with viewer.lock:
            rgba = viewer.frame(state, state.size)
    return rgba, json.dumps(camera_json(state, viewer), indent=2) + "\n"


def read_camera(path: str | os.PathLike) -> dict[str, Any]:
    """A camera file (a snapshot's JSON) checked: {"camera": bcl.Camera, "filter", "mode",
    "step", "size", and the mode's Renderer.frame settings under "settings"}, each key
    present only where the file has it. ValueError naming the file and the key otherwise."""
    path = Path(path)
    spec = read_json(path, "camera file", parse_constant=_refuse_constant)
    try:
        return _checked(spec)
    except ValueError as exc:
        raise ValueError(f"camera file {path}: {exc}") from None


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number a camera file may hold")


def _checked(spec: Any) -> dict[str, Any]:
    if not isinstance(spec, dict):
        raise BadMessage(f"a camera file holds one JSON object, got {type(spec).__name__}")
    declared = set(declarations())
    unknown = sorted(set(spec) - set(CAMERA_KEYS) - declared)
    if unknown:
        raise BadMessage(f"unknown keys {', '.join(map(str, unknown))[:200]}; known: "
                         f"{', '.join(CAMERA_KEYS)} and the mode's settings")
    cam = spec.get("camera")
    if not isinstance(cam, dict) or not {"eye", "target"} <= set(cam) \
            or set(cam) - {"eye", "target", "up", "fov"}:
        raise BadMessage('"camera" must be {"eye": [x, y, z], "target": [x, y, z], "up": '
                         '[x, y, z], "fov": degrees} (up and fov optional)')
    camera = Camera(_triple("camera.eye", cam["eye"]), _triple("camera.target", cam["target"]),
                    _triple("camera.up", cam.get("up", [0, 0, 1])),
                    _number(1, 179)("camera.fov", cam.get("fov", 30)))
    out: dict[str, Any] = {"camera": camera}
    if "filter" in spec:
        out["filter"] = _text("filter", spec["filter"])
    mode = _text("mode", spec.get("mode", "iso"))
    if mode not in MODES:
        raise BadMessage(f"unknown mode {mode!r}; valid modes: {', '.join(MODES)}")
    out["mode"] = mode
    if "step" in spec:
        out["step"] = _step("step", spec["step"])
    if "size" in spec:
        out["size"] = _pair("size", spec["size"])
    own = {s.name: s for s in get_mode(mode).settings if s.name != "step"}
    wrong = sorted(declared & set(spec) - set(own) - {"step"})
    if wrong:
        raise BadMessage(f"mode {mode} does not take {', '.join(wrong)}")
    settings = {name: TransferFunction.from_dict(spec[name]) if isinstance(s, Transfer)
                else setting_check(s)(name, spec[name])
                for name, s in own.items() if spec.get(name) is not None}
    try:
        settings = check_settings(mode, settings)   # as the renderer checks them
    except ValueError as exc:
        raise BadMessage(str(exc)) from None
    if mode == "dvr" and "tf" not in settings:
        raise BadMessage('mode dvr needs "tf"')
    out["settings"] = settings
    return out

"""Snapshots: a session's current view as a full-resolution PNG (through OpenImageIO, as
`bcl render` writes) beside a JSON file with the exact camera and settings that made it."""
from __future__ import annotations

import json
import os
from pathlib import Path

from ..files.atomic import write_text
from ..files.images import write_image
from .core import Viewer, ViewState


def camera_json(state: ViewState) -> dict:
    """The frame's inputs: the camera as bcl.Camera takes it, the orbit, filter and settings."""
    cam = state.orbit.camera()
    return {"camera": {"eye": list(map(float, cam.eye)), "target": list(map(float, cam.target)),
                       "up": list(map(float, cam.up)), "fov": float(cam.fov)},
            "orbit": state.orbit.to_json(), "filter": state.spec, "iso": state.iso,
            "step": state.step, "size": list(state.size), "mode": state.mode}


def write_snapshot(viewer: Viewer, state: ViewState,
                   path: str | os.PathLike) -> tuple[Path, Path]:
    """Render `state` at full size and write PATH (an image; .png) and PATH's .json."""
    path = Path(path)
    with viewer.lock:
        rgba = viewer.renderer(state.spec).frame(state.orbit.camera(), state.size,
                                                 iso=state.iso, step=state.step)
    image = write_image(path, rgba)
    meta = write_text(path.with_suffix(".json"), json.dumps(camera_json(state), indent=2) + "\n")
    return image, meta


def next_name(folder: str | os.PathLike, stem: str = "bcl-view") -> Path:
    """The first free FOLDER/bcl-view-NNNN.png: names the server picks, never the client."""
    folder = Path(folder)
    n = 1
    while (folder / f"{stem}-{n:04d}.png").exists():
        n += 1
    return folder / f"{stem}-{n:04d}.png"

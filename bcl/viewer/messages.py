"""The WebSocket protocol's client messages: parsed and checked before anything acts on them.

Every message is a JSON object with a `type`, an optional `id` (echoed in the frame that
shows it) and the fields of its type; anything else (unknown keys, NaN, wrong types, huge
numbers or sizes) is a `BadMessage`, whose text goes back to that client only.
docs/viewer.md lists the types.
"""
from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..files.jsonfile import finite_number, parse_json
from ..rendering.settings import Lighting, Setting, Transfer
from ..rendering.transfer import TransferFunction
from .controls import declarations, frame_value

MAX_MESSAGE_BYTES = 4096
MAX_TF_BYTES = 256 * 2**10   # a loaded transfer function file (save's 256-entry table: 20 KiB)
# the most a message of each type may hold; the rest MAX_MESSAGE_BYTES (the WebSocket's bound
# is the largest of these)
LARGE_MESSAGES = {"load_tf": 2 * MAX_TF_BYTES}
MAX_WS_MESSAGE_BYTES = max(MAX_MESSAGE_BYTES, *LARGE_MESSAGES.values())
MIN_SIDE, MAX_SIDE = 16, 2048   # frame sides in pixels; the device may allow less
MAX_PIXELS_MOVED = 1e5          # one drag or wheel event


class BadMessage(ValueError):
    """A client message that was refused; the server tells that client and goes on."""


@dataclass(frozen=True)
class Message:
    type: str
    fields: dict[str, Any]
    id: int | None = None


def _number(lo: float = -math.inf, hi: float = math.inf) -> Callable[[str, Any], float]:
    def check(key: str, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise BadMessage(f"{key} must be a number, got {type(value).__name__}")
        if not (finite_number(value) and lo <= value <= hi):   # JSON allows any integer
            raise BadMessage(f"{key} must be a finite number in [{lo:g}, {hi:g}], "
                             f"got {value!r:.40}")
        return float(value)
    return check


def _integer(lo: int, hi: int) -> Callable[[str, Any], int]:
    def check(key: str, value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise BadMessage(f"{key} must be a whole number in [{lo}, {hi}], got {value!r:.40}")
        return value
    return check


def _text(key: str, value: Any) -> str:
    if not isinstance(value, str) or not 0 < len(value) <= 64:
        raise BadMessage(f"{key} must be a short string, got {value!r:.80}")
    return value


def _pair(key: str, value: Any) -> tuple[int, int]:
    if not isinstance(value, list) or len(value) != 2:
        raise BadMessage(f"{key} must be [width, height], got {value!r:.80}")
    side = _integer(MIN_SIDE, MAX_SIDE)
    return side(f"{key} width", value[0]), side(f"{key} height", value[1])


def _flag(key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise BadMessage(f"{key} must be true or false, got {value!r:.40}")
    return value


def _triple(key: str, value: Any) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise BadMessage(f"{key} must be [x, y, z], got {value!r:.80}")
    n = _number(-1e6, 1e6)
    return n(key, value[0]), n(key, value[1]), n(key, value[2])


def _params(key: str, value: Any) -> dict[str, float]:
    if not isinstance(value, dict) or len(value) > 8:
        raise BadMessage(f"{key} must be an object of at most 8 NAME: NUMBER, got {value!r:.80}")
    return {_text(f"{key} name", k): _number()(f"{key}.{k}", v) for k, v in value.items()}


def setting_check(setting: Setting) -> Callable[[str, Any], Any]:
    """The check of a `set` message's value of `setting`, by its declaration (bcl/rendering/
    modes.py: one definition for the Python API, `bcl render` and these messages); null is
    "not set" (the mode's default). A transfer function is a preset's name (the core knows
    which this volume offers; a file comes by `load_tf`), a lighting true (Blinn-Phong),
    false or a style's name (`controls.lighting_values`)."""
    def check(key: str, value: Any) -> Any:
        if value is None:
            return None
        if isinstance(setting, Transfer):
            return _text(key, value)
        if isinstance(setting, Lighting):
            if not isinstance(value, bool) and value not in setting.styles:
                styles = "".join(f" or {name!r}" for name in setting.styles)
                raise BadMessage(f"{key} must be true (Blinn-Phong), false (the mode's "
                                 f"default){styles}, got {value!r:.40}")
            return frame_value(setting, value)
        try:
            return setting.check(value)
        except ValueError as exc:
            raise BadMessage(str(exc)) from None
    return check


def setting_checks() -> dict[str, Callable[[str, Any], Any]]:
    """Every declared setting's check, as a `set` message's field, by the declaration of
    the first mode that has it (read from the modes on each call)."""
    return {name: setting_check(owners[0][1]) for name, owners in declarations().items()}


_step = setting_checks()["step"]   # a camera file's (every mode's; None: the default)


def _panes(key: str, value: Any) -> tuple[str, ...]:
    """Filter specs side by side, at most 4 (the core checks the count and the names)."""
    if not isinstance(value, list) or len(value) > 4:
        raise BadMessage(f"{key} must be a list of at most 4 filter names, got {value!r:.80}")
    return tuple(_text(f"{key}[{k}]", v) for k, v in enumerate(value))


def _tf_text(key: str, value: Any) -> str:
    """A transfer function file's text as a client sent it, checked as bcl checks the file
    (`jsonfile.parse_json`'s size, UTF-8 and depth bounds, then TransferFunction.from_dict);
    its from_dict form back as JSON text."""
    if not isinstance(value, str):
        raise BadMessage(f"{key} must be the text of a JSON file, got {type(value).__name__}")
    try:
        spec = parse_json(value.encode("utf-8", "surrogatepass"), "transfer function",
                          MAX_TF_BYTES, parse_constant=_no_constant)
    except ValueError as exc:   # names the bound it broke
        raise BadMessage(" ".join(str(exc).split())) from None
    try:
        TransferFunction.from_dict(spec)
    except ValueError as exc:
        raise BadMessage(f"transfer function: {' '.join(str(exc).split())}") from None
    return json.dumps(spec)


_delta = _number(-MAX_PIXELS_MOVED, MAX_PIXELS_MOVED)

# type -> {field: check}; fields marked required in REQUIRED; `set` also takes every
# declared setting (`fields`)
SCHEMAS: dict[str, dict[str, Callable[[str, Any], Any]]] = {
    "set": {"filter": _text, "params": _params, "size": _pair, "mode": _text,
            "panes": _panes, "moving": _flag},
    "orbit": {"dx": _delta, "dy": _delta},
    "pan": {"dx": _delta, "dy": _delta},
    "zoom": {"delta": _delta},
    "camera": {"target": _triple, "azimuth": _number(-360, 360), "elevation": _number(-89, 89),
               "distance": _number(1e-6, 1e6), "fov": _number(1, 179)},
    "view": {"name": _text},
    "load_tf": {"text": _tf_text},
    "save_tf": {},
    "render": {},
    "reset": {},
    "snapshot": {},
}
REQUIRED = {"view": ("name",), "load_tf": ("text",), "orbit": ("dx", "dy"), "pan": ("dx", "dy"),
            "zoom": ("delta",)}


def fields(kind: str) -> dict[str, Callable[[str, Any], Any]]:
    """The fields message type `kind` takes and their checks: `set`'s are its own and
    every setting the modes declare."""
    if kind != "set":
        return SCHEMAS[kind]
    checks = setting_checks()
    clash = set(checks) & {*SCHEMAS["set"], "type", "id"}
    if clash:   # a setting named like one of set's own fields could never be set
        raise AssertionError(f"settings named like a set message's field: {sorted(clash)}")
    return {**SCHEMAS["set"], **checks}


def _no_constant(name: str) -> Any:
    raise BadMessage(f"{name} is not a number this protocol accepts")


def limits() -> dict[str, Any]:
    """The sizes a client must keep to, for the `info` message (the page refuses a longer
    message itself, with the server's words, instead of sending it): a message's characters
    (`message_chars`, and per type `by_type`), a loaded transfer function file's bytes, and
    the WebSocket's bound in bytes, past which the server closes the socket (1009)."""
    return {"message_chars": MAX_MESSAGE_BYTES, "by_type": dict(LARGE_MESSAGES),
            "tf_file_bytes": MAX_TF_BYTES, "socket_bytes": MAX_WS_MESSAGE_BYTES}


def parse(data: Any) -> Message:
    """A checked `Message` from a WebSocket text message, or `BadMessage` saying why not."""
    if not isinstance(data, str):
        raise BadMessage("messages are JSON text, not binary")
    if len(data) > MAX_WS_MESSAGE_BYTES:
        raise BadMessage(f"message of {len(data)} characters (at most {MAX_WS_MESSAGE_BYTES})")
    try:
        msg = json.loads(data, parse_constant=_no_constant)
    except (ValueError, RecursionError) as exc:   # includes BadMessage, huge integers
        raise BadMessage(exc if isinstance(exc, BadMessage) else f"not JSON: {exc}") from None
    if not isinstance(msg, dict):
        raise BadMessage(f"a message is a JSON object, got {type(msg).__name__}")
    kind = msg.get("type")
    if not isinstance(kind, str) or kind not in SCHEMAS:   # a list or object is unhashable
        raise BadMessage(f"unknown message type {kind!r:.40}; known: {', '.join(SCHEMAS)}")
    bound = LARGE_MESSAGES.get(kind, MAX_MESSAGE_BYTES)
    if len(data) > bound:
        raise BadMessage(f"{kind!r} message of {len(data)} characters (at most {bound})")
    schema = fields(kind)
    unknown = sorted(set(msg) - set(schema) - {"type", "id"})
    if unknown:
        raise BadMessage(f"unknown keys for {kind!r}: {', '.join(map(str, unknown))[:200]}; "
                         f"known: {', '.join(schema) or 'none'}")
    missing = [k for k in REQUIRED.get(kind, ()) if k not in msg]
    if missing:
        raise BadMessage(f"{kind!r} needs {', '.join(missing)}")
    ident = _integer(0, 2**53)("id", msg["id"]) if "id" in msg else None
    return Message(kind, {k: schema[k](k, v) for k, v in msg.items() if k in schema}, ident)

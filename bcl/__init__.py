"""bcl: reconstruction of volumes sampled on the body-centred cubic lattice, in OpenCL.

The public API is what this module exports; docs/architecture.md maps the subpackages.
Names are imported on first use (PEP 562), so `import bcl` and the command line start
without loading OpenCL, zarr or scipy: a Ctrl-C while `bcl` starts is then caught by the
command line's own handler like any other.
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

# public name -> (module, attribute); attribute None: the module itself
_EXPORTS = {
    "BCCVolume": ("lattice.volume", "BCCVolume"),
    "CCVolume": ("lattice.volume", "CCVolume"),
    "FCCVolume": ("lattice.volume", "FCCVolume"),
    "LATTICES": ("lattice.lattices", "LATTICES"),
    "Lattice": ("lattice.lattices", "Lattice"),
    "Volume": ("lattice.volume", "Volume"),
    "datasets": ("lattice.datasets", None),
    "signals": ("lattice.signals", None),
    "Camera": ("rendering.camera", "Camera"),
    "Renderer": ("rendering.renderer", "Renderer"),
    "render": ("rendering.renderer", "render"),
    "render_many": ("rendering.many", "render_many"),
    "Shading": ("rendering.shading", "Shading"),
    "TransferFunction": ("rendering.transfer", "TransferFunction"),
    "preset": ("rendering.presets", "preset"),
    "Device": ("device", "Device"),
    "default_device": ("device", "default_device"),
    "list_devices": ("device", "list_devices"),
    "select_device": ("device", "select_device"),
    "DeviceError": ("errors", "DeviceError"),
    "FILTERS": ("filters.registry", "FILTERS"),
    "Filter": ("filters.registry", "Filter"),
    "sample": ("filters.sampling", "sample"),
    "count_fetches": ("filters.sampling", "count_fetches"),
    "principal_curvatures": ("filters.curvature", "principal_curvatures"),
    "prefilter": ("filters.prefilter", "prefilter"),
    "load": ("files.lattice_file.read", "load"),
    "save": ("conversion.pyramid", "save"),
    "write_image": ("files.images", "write_image"),
    "resample_cc_to_bcc": ("conversion.fourier", "resample_cc_to_bcc"),
    "upsample_cc": ("conversion.fourier", "upsample_cc"),
    "upsample_cc_to_bcc": ("conversion.fourier", "upsample_cc_to_bcc"),
    "widget": ("viewer.widget", "widget"),   # needs the bcl[viewer] extra (anywidget)
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'bcl' has no attribute {name!r}")
    module, attr = _EXPORTS[name]
    value = importlib.import_module(f".{module}", __name__)
    if attr is not None:
        value = getattr(value, attr)
    globals()[name] = value   # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS])


if TYPE_CHECKING:  # for type checkers and editors: the same names, eagerly
    from .conversion.fourier import (  # noqa: F401
        resample_cc_to_bcc,
        upsample_cc,
        upsample_cc_to_bcc,
    )
    from .conversion.pyramid import save  # noqa: F401
    from .device import Device, default_device, list_devices, select_device  # noqa: F401
    from .errors import DeviceError  # noqa: F401
    from .files.images import write_image  # noqa: F401
    from .files.lattice_file.read import load  # noqa: F401
    from .filters.curvature import principal_curvatures  # noqa: F401
    from .filters.prefilter import prefilter  # noqa: F401
    from .filters.registry import FILTERS, Filter  # noqa: F401
    from .filters.sampling import count_fetches, sample  # noqa: F401
    from .lattice import datasets, signals  # noqa: F401
    from .lattice.lattices import LATTICES, Lattice  # noqa: F401
    from .lattice.volume import BCCVolume, CCVolume, FCCVolume, Volume  # noqa: F401
    from .rendering.camera import Camera  # noqa: F401
    from .rendering.presets import preset  # noqa: F401
    from .rendering.renderer import Renderer, render  # noqa: F401
    from .rendering.shading import Shading  # noqa: F401
    from .rendering.transfer import TransferFunction  # noqa: F401

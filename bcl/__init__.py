"""bcl: reconstruction of volumes sampled on the body-centred cubic lattice, in OpenCL.

The public API is what this module exports; docs/architecture.md maps the subpackages.
"""
from .conversion.fourier import resample_cc_to_bcc, upsample_cc_to_bcc
from .device import Device, default_device, list_devices, select_device
from .errors import DeviceError
from .files.bccfile import load, save
from .filters.prefilter import prefilter
from .filters.registry import FILTERS, Filter
from .filters.sampling import count_fetches, sample
from .lattice import datasets, signals
from .lattice.volume import BCCVolume, CCVolume, Volume
from .rendering.camera import Camera
from .rendering.renderer import Renderer, render
from .rendering.shading import Shading

__version__ = "0.1.0"

__all__ = [
    "BCCVolume", "CCVolume", "Camera", "Device", "DeviceError", "FILTERS", "Filter", "Renderer",
    "Shading", "Volume", "count_fetches", "datasets", "default_device", "list_devices", "load",
    "prefilter", "render", "resample_cc_to_bcc", "sample", "save", "select_device", "signals",
    "upsample_cc_to_bcc",
]

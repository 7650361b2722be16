"""bcl: reconstruction of volumes sampled on the body-centred cubic lattice, in OpenCL."""
from . import datasets, signals
from .camera import Camera
from .device import Device, default_device, list_devices, select_device
from .conversion import resample_cc_to_bcc, upsample_cc_to_bcc
from .errors import DeviceError
from .filters import FILTERS
from .io import load, save
from .render import Shading, render
from .sampling import count_fetches, sample
from .volume import BCCVolume, CCVolume

__version__ = "0.1.0"

__all__ = [
    "BCCVolume", "CCVolume", "Camera", "Device", "DeviceError", "FILTERS", "count_fetches", "datasets",
    "default_device", "list_devices", "load", "resample_cc_to_bcc", "save", "upsample_cc_to_bcc", "render", "sample", "select_device", "Shading", "signals",
]

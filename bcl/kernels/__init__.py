"""OpenCL programs: assembling and building them, storage (image/buffer) and upload, host/C
structs, and the operation counter of a filter's source.

Exported here, for benchmarks and extensions (docs/architecture.md, "Below the top level"):
`get_kernel`, `upload`, `resolve_storage`, `STORAGES`, `DeviceVolume`, and the device API
for users' own kernels: `device_api`, `include_dir`, `DeviceApi` (docs/kernel-api.md)."""
from .kernel_api import DeviceApi, device_api, include_dir
from .programs import get_kernel
from .storage import STORAGES, DeviceVolume, resolve_storage, upload

__all__ = ["STORAGES", "DeviceApi", "DeviceVolume", "device_api", "get_kernel", "include_dir",
           "resolve_storage", "upload"]

"""OpenCL programs: assembling and building them, storage (image/buffer) and upload, host/C
structs, and the operation counter of a filter's source.

Exported here, for benchmarks and extensions (docs/architecture.md, "Below the top level"):
`get_kernel`, `upload`, `resolve_storage`, `STORAGES`, `DeviceVolume`."""
from .programs import get_kernel
from .storage import STORAGES, DeviceVolume, resolve_storage, upload

__all__ = ["STORAGES", "DeviceVolume", "get_kernel", "resolve_storage", "upload"]

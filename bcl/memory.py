"""The host's free memory, which the readers, the conversion and the renderer check a
request against before they allocate."""
from __future__ import annotations


def available_memory() -> int:
    """Bytes of memory available now (Linux), or 4 GiB where it cannot be told."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 4 << 30

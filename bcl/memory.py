"""The host's free memory, which the readers, the conversion and the renderer check a
request against before they allocate; and memory sizes as a user writes them (a budget)."""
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


UNITS = {"": 1, "b": 1, "k": 10**3, "kb": 10**3, "kib": 2**10, "m": 10**6, "mb": 10**6,
         "mib": 2**20, "g": 10**9, "gb": 10**9, "gib": 2**30, "t": 10**12, "tb": 10**12,
         "tib": 2**40}


def parse_bytes(value: int | str, what: str = "device memory") -> int:
    """A memory size from a whole number of bytes or a number with a unit ('512MiB',
    '1.5 GB', '2g'; binary units with i, decimal without); ValueError naming `what` and the
    form it takes."""
    form = "give bytes or a number with a unit, e.g. 512MiB or 2GB"
    if isinstance(value, bool):
        raise ValueError(f"{what} {value!r} is not a size; {form}")
    if isinstance(value, int):
        number, unit = value, ""
    elif isinstance(value, str):
        text = value.strip().lower().replace(" ", "")
        digits = text.rstrip("abcdefghijklmnopqrstuvwxyz")
        number, unit = digits, text[len(digits):]
        try:
            number = float(digits)
        except ValueError:
            raise ValueError(f"{what} {value!r} is not a size; {form}") from None
        if unit not in UNITS:
            raise ValueError(f"{what} {value!r} has an unknown unit {unit!r}; {form}")
    else:
        raise ValueError(f"{what} {value!r} is not a size; {form}")
    size = number * UNITS[unit]
    if not size == size or size < 1 or size > 2**62:
        raise ValueError(f"{what} {value!r} must be at least 1 byte and at most 4 EiB; {form}")
    return int(size)

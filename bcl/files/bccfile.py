"""The BCC file: a zarr (v3) group, self-describing, chunked, readable without bcl.

Layout of `volume.bcc.zarr/`:
- array `a` (and `b` for a BCC volume), float32, shape (nz, ny, nx), chunks of at most 64^3,
  compressed losslessly with Blosc (zstd, byte shuffle);
- group attribute `bcl`: {"format": "bcl-volume", "version": 1, "lattice": "bcc" | "cc",
  "shape": [nz, ny, nx], "spacing": [hx, hy, hz], "origin": [x, y, z], "dtype": "float32",
  "convention": ..., "source": {...}, "signal": {...} or null}.
`a[k, j, i]` is the sample at `origin + spacing * (i, j, k)`, `b[k, j, i]` at
`origin + spacing * (i + 1/2, j + 1/2, k + 1/2)`. Any zarr v3 reader opens it:
`zarr.open_group(path)["b"][:]`, `group.attrs["bcl"]`.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from ..lattice.signals import MarschnerLobb
from ..lattice.volume import BCCVolume, CCVolume, Volume
from .atomic import atomic_directory, deferred_interrupt

FORMAT = "bcl-volume"
VERSION = 1
CHUNK = 64
CONVENTION = ("a[k, j, i] at origin + spacing * (i, j, k); "
              "b[k, j, i] at origin + spacing * (i + 1/2, j + 1/2, k + 1/2)")


def chunks_for(shape, chunk: int = CHUNK) -> tuple[int, ...]:
    return tuple(min(chunk, n) for n in shape)


def describe(lattice: str, shape, spacing, origin, source: dict | None = None,
             signal: Any = None, coefficients_for: str | None = None) -> dict:
    """The `bcl` attribute of a volume file. `content` says whether the arrays hold samples
    or the coefficients of one filter (`coefficients_for`, a spec such as 'cwb-cubic:lam=0.25'),
    which every reader must honour."""
    sig = None
    if isinstance(signal, MarschnerLobb):
        sig = {"name": "marschner_lobb", "fm": signal.fm, "alpha": signal.alpha}
    return {"format": FORMAT, "version": VERSION, "lattice": lattice,
            "shape": [int(n) for n in shape], "spacing": [float(h) for h in spacing],
            "origin": [float(o) for o in origin], "dtype": "float32",
            "convention": CONVENTION, "source": source or {}, "signal": sig,
            "content": "coefficients" if coefficients_for else "samples",
            "coefficients_for": coefficients_for}


def check_output(path: str | os.PathLike, force: bool = False,
                 inputs: tuple[str | os.PathLike, ...] = ()) -> Path:
    """The output path, after refusing: a symbolic link; the input itself or a folder that
    holds an input; an existing path unless `force`, and even with `force` anything but a
    BCC file bcl wrote (`check_replaceable`); a folder that does not exist or cannot be
    written."""
    out = Path(path)
    if out.is_symlink():
        raise ValueError(f"output {out} is a symbolic link; bcl does not write through links, "
                         f"give the real path ({out.resolve()})")
    target = out.resolve()
    for inp in inputs:
        real = Path(inp).resolve()
        if real == target:
            raise ValueError(f"output {out} is the input; choose another output path")
        if target in real.parents:
            raise ValueError(f"output {out} holds the input {inp}; choose another output path")
    if os.path.lexists(out):
        if not force:
            raise ValueError(f"output {out} exists; pass force=True (--force) to replace it")
        check_replaceable(out)
    parent = target.parent
    if not parent.is_dir():
        raise ValueError(f"cannot write {out}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"cannot write {out}: folder {parent} is not writable")
    return out


def check_replaceable(path: Path) -> None:
    """Raise unless `path` is a BCC file bcl wrote (or an empty folder), the one thing `force`
    may replace: a real folder holding nothing but zarr.json and the arrays a (and b), whose
    zarr.json carries bcl's attribute. Anything else (a file, a device, a link, a folder of
    other things) is refused, so --force can never delete data bcl did not write."""
    what = f"--force replaces only a BCC file that bcl wrote, and {path}"
    if path.is_symlink():
        raise ValueError(f"{what} is a symbolic link; remove it or choose another output")
    if not path.is_dir():
        kind = "a file" if path.is_file() else "not a folder (a device, pipe or socket)"
        raise ValueError(f"{what} is {kind}; remove it yourself or choose another output")
    entries = sorted(p.name for p in path.iterdir())
    if not entries:
        return   # an empty folder: replacing it loses nothing
    extra = [e for e in entries if e not in ("zarr.json", "a", "b")]
    if extra:
        shown = ", ".join(extra[:5]) + (", ..." if len(extra) > 5 else "")
        raise ValueError(f"{what} holds other things too ({shown}); remove them yourself or "
                         f"choose another output")
    arrays = [path / e for e in entries if e in ("a", "b")]
    if any(p.is_symlink() or not p.is_dir() for p in arrays):
        raise ValueError(f"{what} has an array that is not a plain folder; not replacing it")
    try:
        meta = json.loads((path / "zarr.json").read_text())
        ours = meta["attributes"]["bcl"]["format"] == FORMAT
    except (OSError, ValueError, KeyError, TypeError):
        ours = False
    if not ours:
        raise ValueError(f"{what} is not one (no bcl attribute in its zarr.json); remove it "
                         f"yourself or choose another output")


def write_array(array, data) -> None:
    """Store `data` in a zarr array one z-slab of chunks at a time, each slab under
    deferred_interrupt: Ctrl-C stops between slabs, never with a write still in flight."""
    step = array.chunks[0]
    for z in range(0, array.shape[0], step):
        with deferred_interrupt():
            array[z:z + step] = data[z:z + step]


def create_group(tmp: Path, attrs: dict, names: tuple[str, ...], chunk: int = CHUNK):
    """A new zarr group at tmp with empty float32 arrays `names` of attrs["shape"], chunked
    in cubes of `chunk`."""
    import zarr
    from zarr.codecs import BloscCodec

    with deferred_interrupt():
        group = zarr.open_group(str(tmp), mode="w-")
        group.attrs["bcl"] = attrs
        shape = tuple(attrs["shape"])
        for name in names:
            group.create_array(name, shape=shape, dtype="float32",
                               chunks=chunks_for(shape, chunk),
                               compressors=[BloscCodec(cname="zstd", clevel=5,
                                                       shuffle="shuffle")])
    return group


def save(volume: Volume, path: str | os.PathLike, source: dict | None = None,
         force: bool = False) -> Path:
    """Write `volume` to a BCC file (a zarr group folder, conventionally *.bcc.zarr)."""
    if not isinstance(volume, (BCCVolume, CCVolume)):
        raise TypeError(
            f"volume must be a bcl.BCCVolume or bcl.CCVolume, not {type(volume).__name__}"
        )
    out = check_output(path, force)
    names = ("a", "b") if isinstance(volume, BCCVolume) else ("a",)
    attrs = describe(volume.lattice, volume.shape, volume.spacing, volume.origin, source,
                     volume.signal, volume.coefficients_for)
    with atomic_directory(out, check_replaceable if force else None) as tmp:
        group = create_group(tmp, attrs, names)
        for name, plane in zip(names, volume.planes):
            write_array(group[name], plane)
    return out


def read_attrs(path: str | os.PathLike):
    """(zarr group, bcl attributes) of a volume file, or a clear error."""
    import zarr

    p = Path(path)
    if not p.exists():
        raise ValueError(f"no such volume file: {p}")
    try:
        group = zarr.open_group(str(p), mode="r")
        attrs = dict(group.attrs["bcl"])
    except Exception as exc:  # noqa: BLE001 - zarr raises many kinds; all mean "not ours"
        raise ValueError(
            f"{p} is not a bcl volume file (a zarr group with a 'bcl' attribute): {exc}"
        ) from None
    if attrs.get("format") != FORMAT:
        raise ValueError(f"{p} is not a bcl volume file (format {attrs.get('format')!r})")
    if attrs.get("version", 0) > VERSION:
        raise ValueError(f"{p} has version {attrs['version']}; this bcl reads up to {VERSION}")
    return group, attrs


def load(path: str | os.PathLike) -> Volume:
    """Read a volume file written by `save` or `bcl convert` into memory."""
    group, attrs = read_attrs(path)
    sig = attrs.get("signal")
    signal = (
        MarschnerLobb(sig["fm"], sig["alpha"])
        if sig and sig.get("name") == "marschner_lobb"
        else None
    )
    content = attrs.get("content", "samples")
    coefficients_for = attrs.get("coefficients_for")
    if content not in ("samples", "coefficients") or (content == "coefficients") != bool(
            coefficients_for):
        raise ValueError(f"{path}: inconsistent content {content!r} / coefficients_for "
                         f"{coefficients_for!r} in its bcl attribute; the file is damaged")
    kw = dict(spacing=attrs["spacing"], origin=attrs["origin"], signal=signal,
              coefficients_for=coefficients_for)
    if attrs["lattice"] == "bcc":
        vol = BCCVolume(group["a"][...], group["b"][...], **kw)
    else:
        vol = CCVolume(group["a"][...], **kw)
    vol.source = attrs.get("source", {})
    return vol

"""The old import path of the lattice volume file, kept so that code written against it
(`from bcl.files.bccfile import load`) still works: every name it had, from the modules of
`lattice_file/` that now hold them. New code imports from those modules."""
from ..lattice.levels import level_shape, level_spacing, max_levels
from .lattice_file.attributes import check_attrs, check_modality, describe
from .lattice_file.layout import (
    CHUNK,
    CONVENTION,
    FORMAT,
    VERSION,
    array_path,
    chunks_for,
    level_key,
    level_placements,
    sublattice_origin,
)
from .lattice_file.metadata import LatticeFile, check_level, is_bcl_file, open_file, read_attrs
from .lattice_file.output import check_output, check_replaceable
from .lattice_file.read import CHUNK_KEY, check_chunks, load, read_slabs
from .lattice_file.rereads import MISSING_REREADS, REREADS, reread_if_replaced
from .lattice_file.write import (
    check_volume,
    checksum,
    create_file,
    every_chunk,
    save_levels,
    write_array,
)

BCCFile = LatticeFile   # the class's old name

__all__ = [
    "BCCFile", "CHUNK", "CHUNK_KEY", "CONVENTION", "FORMAT", "MISSING_REREADS", "REREADS",
    "VERSION", "array_path", "check_attrs", "check_chunks", "check_level", "check_modality",
    "check_output", "check_replaceable", "check_volume", "checksum", "chunks_for",
    "create_file", "describe", "every_chunk", "is_bcl_file", "level_key", "level_placements",
    "level_shape", "level_spacing", "load", "max_levels", "open_file", "read_attrs",
    "read_slabs", "reread_if_replaced", "save_levels", "sublattice_origin", "write_array",
]

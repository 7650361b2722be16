"""The lattices: their descriptors (CC, BCC, FCC), volumes with their world placement,
analytic signals and the built-in datasets."""

from .lattices import LATTICES, Lattice
from .volume import BCCVolume, CCVolume, FCCVolume, Volume

__all__ = ["LATTICES", "BCCVolume", "CCVolume", "FCCVolume", "Lattice", "Volume"]

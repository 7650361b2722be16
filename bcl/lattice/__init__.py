"""The lattices: BCC and CC volumes with their world placement, analytic signals and the
built-in datasets."""

from .volume import BCCVolume, CCVolume, Volume

__all__ = ["BCCVolume", "CCVolume", "Volume"]

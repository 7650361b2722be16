"""Exceptions raised by bcl."""


class DeviceError(RuntimeError):
    """The OpenCL device cannot do what was asked (no device, no image support, too small)."""

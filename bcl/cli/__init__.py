"""The `bcl` command line: one module per command, shared argument groups in `args`."""
from .main import main

__all__ = ["main"]

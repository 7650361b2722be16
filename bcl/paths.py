"""Where files shipped with bcl are: inside the installed package (setup.py maps the
checkout's cl/ and data/ there), else in the checkout when bcl runs uninstalled."""
from __future__ import annotations

from importlib import resources
from pathlib import Path


def shipped(folder: str, marker: str) -> Path:
    """The folder `folder` ('cl' or 'data') that holds `marker`, or a FileNotFoundError that
    says how to repair the installation."""
    installed = Path(str(resources.files("bcl"))) / folder
    checkout = Path(__file__).resolve().parents[1] / folder
    for place in (installed, checkout):
        if (place / marker).exists():
            return place
    raise FileNotFoundError(f"bcl's {folder}/{marker} is missing (looked in {installed} and "
                            f"{checkout}); reinstall bcl with 'pip install .'")

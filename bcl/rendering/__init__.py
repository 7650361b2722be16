"""Rendering: the camera, the stateful ray caster (`Renderer`) and its modes, shading and
transfer functions. (Named `rendering`, not `render`, because `bcl.render` is the public
one-frame function.)"""
from .camera import Camera
from .renderer import Renderer, render
from .shading import Shading
from .transfer import TransferFunction

__all__ = ["Camera", "Renderer", "Shading", "TransferFunction", "render"]

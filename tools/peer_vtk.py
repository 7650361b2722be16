"""The peer a user of this CPU would pick instead of bcl for iso-surfaces: VTK's
vtkFixedPointVolumeRayCastMapper (CPU ray casting: threads, min/max block skipping,
quantised precomputed normals), offscreen through EGL (Mesa's llvmpipe needs no display).
It renders a CC volume: bcl's BCC volumes give it their `a` sub-lattice (half the samples,
same box). For iso an opacity step at the iso-value, shading with bcl's Blinn-Phong
parameters; for dvr bcl's transfer function, unshaded; the camera and step of bcl's frame.
Optional: `pip install .[peer]` (VTK from PyPI)."""
from __future__ import annotations

import os

# before VTK loads: offscreen EGL without a display (Debian: libegl1 libgl1-mesa-dri)
os.environ.setdefault("EGL_PLATFORM", "surfaceless")
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


def available() -> bool:
    try:
        import vtk  # noqa: F401
    except ImportError:
        return False
    return True


def iso_window(volume, iso: float, camera, size: tuple[int, int], step: float,
               threads: int | None = None, shading=None):
    """A VTK render window, set up once, whose Render() draws one frame of `volume`'s `a`
    samples (z, y, x) at the iso-value, shaded with bcl's Blinn-Phong parameters; `step` in
    world units like bcl's."""
    import vtk

    import bcl

    s = shading or bcl.Shading()
    lo, hi = volume.value_range
    opacity = vtk.vtkPiecewiseFunction()   # a step at the iso-value: a surface
    for value, alpha in ((lo, 0.0), (iso - 1e-4 * (hi - lo), 0.0), (iso, 1.0), (hi, 1.0)):
        opacity.AddPoint(value, alpha)
    colour = vtk.vtkColorTransferFunction()
    colour.AddRGBPoint(lo, *s.color)
    colour.AddRGBPoint(hi, *s.color)
    prop = vtk.vtkVolumeProperty()
    prop.SetScalarOpacity(opacity)
    prop.SetColor(colour)
    prop.ShadeOn()
    prop.SetAmbient(s.ambient)
    prop.SetDiffuse(s.diffuse)
    prop.SetSpecular(s.specular)
    prop.SetSpecularPower(s.shininess)
    return _window(volume, prop, camera, size, step, threads)


def dvr_window(volume, tf, camera, size: tuple[int, int], step: float,
               threads: int | None = None):
    """A VTK render window whose Render() composites `volume`'s `a` samples through bcl's
    transfer function `tf` unshaded, as bcl's dvr without shading: its table's entries as
    the colour and opacity functions' points, opacities per tf's reference step (the
    renderer's default, half the smallest spacing, where it names none)."""
    import numpy as np
    import vtk

    from bcl.rendering.settings import reference_step

    lo, hi = tf.value_range
    opacity, colour = vtk.vtkPiecewiseFunction(), vtk.vtkColorTransferFunction()
    for value, (r, g, b, a) in zip(np.linspace(lo, hi, len(tf.table)), tf.table):
        opacity.AddPoint(float(value), float(a))
        colour.AddRGBPoint(float(value), float(r), float(g), float(b))
    prop = vtk.vtkVolumeProperty()
    prop.SetScalarOpacity(opacity)
    prop.SetColor(colour)
    prop.SetScalarOpacityUnitDistance(reference_step(tf, volume))
    prop.ShadeOff()
    return _window(volume, prop, camera, size, step, threads)


def _window(volume, prop, camera, size: tuple[int, int], step: float, threads: int | None):
    """The offscreen window drawing `volume`'s `a` samples through `prop` (linear
    interpolation), from bcl's camera, at `step`."""
    import numpy as np
    import vtk
    from vtk.util import numpy_support

    a = np.ascontiguousarray(volume.a, dtype=np.float32)
    nz, ny, nx = a.shape
    image = vtk.vtkImageData()
    image.SetDimensions(nx, ny, nz)
    image.SetSpacing(*volume.spacing)
    image.SetOrigin(*volume.origin)
    image.GetPointData().SetScalars(numpy_support.numpy_to_vtk(a.ravel(), deep=True))

    mapper = vtk.vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputData(image)
    mapper.SetNumberOfThreads(threads or os.cpu_count() or 1)
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetSampleDistance(step)
    prop.SetInterpolationTypeToLinear()

    actor = vtk.vtkVolume()
    actor.SetMapper(mapper)
    actor.SetProperty(prop)
    renderer = vtk.vtkRenderer()
    renderer.AddVolume(actor)
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.AddRenderer(renderer)
    window.SetSize(*size)
    cam = renderer.GetActiveCamera()
    cam.SetPosition(*camera.eye)
    cam.SetFocalPoint(*camera.target)
    cam.SetViewUp(*camera.up)
    cam.SetViewAngle(camera.fov)   # vertical, as bcl's
    renderer.ResetCameraClippingRange()
    return window


def pixels(window):
    """The last frame's RGB(A) as a uint8 (height, width, channels) array, top row first."""
    import vtk
    from vtk.util import numpy_support

    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.Update()
    out = grab.GetOutput()
    width, height, _ = out.GetDimensions()
    flat = numpy_support.vtk_to_numpy(out.GetPointData().GetScalars())
    return flat.reshape(height, width, -1)[::-1]   # VTK's rows run bottom to top


def covered(window) -> float:
    """The fraction of the frame's pixels VTK drew something in (the background is black):
    a check that the peer shows the same surface from the same camera as bcl."""
    return float((pixels(window)[..., :3].max(axis=-1) > 0).mean())

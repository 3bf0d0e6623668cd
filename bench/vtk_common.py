"""Shared by bench/compare_vtk.py and bench/compare_vtk_mesh.py: PFM reading and
a timed VTK render of one volume with a given mapper, property and camera."""
import time

import numpy as np
import vtk
from vtk.util import numpy_support


def read_pfm(path):
    """Linear RGB as float64, row 0 at the top (PFM stores rows bottom-up)."""
    with open(path, "rb") as f:
        assert f.readline().strip() == b"PF"
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4").reshape(h, w, 3)
    return data[::-1].astype(np.float64)


def render_timed(mapper, prop, cam, width, height, frames):
    """Renders frames + 1 frames off screen; returns (seconds per frame, image in [0, 1])."""
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren = vtk.vtkRenderer()
    ren.SetBackground(0, 0, 0)
    ren.AddVolume(volume)
    c = ren.GetActiveCamera()
    c.SetPosition(*cam["position"])
    c.SetFocalPoint(*cam["focal_point"])
    c.SetViewUp(*cam["view_up"])
    c.SetViewAngle(cam["view_angle"])
    ren.ResetCameraClippingRange()
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(width, height)
    win.AddRenderer(ren)
    # One render with the volume hidden first, so that the first timed frame
    # is the mapper's first (its per-volume set-up: gradients, encodings)
    # and not the window's (the GL context).
    volume.VisibilityOff()
    win.Render()
    volume.VisibilityOn()
    times = []
    for _ in range(frames + 1):
        volume.Modified()
        t0 = time.perf_counter()
        win.Render()
        times.append(time.perf_counter() - t0)
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.Update()
    img = numpy_support.vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars())
    return times, img.reshape(height, width, 3)[::-1] / 255.0

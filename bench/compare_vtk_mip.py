#!/usr/bin/python3
"""Maximum intensity projection side by side: optivol's --estimator mip and
VTK 9.1's vtkFixedPointVolumeRayCastMapper in MAXIMUM_INTENSITY blend mode on
scenes/mri-ch2better.json (VTK reads the NIfTI with vtkNIFTIImageReader),
512x512, sample distance 0.5 mm for both, in alternating rounds on one machine.
Prints each round's medians (optivol: --repeat; VTK: the median of 5 renders
after the first) and the ratio.

  xvfb-run -a /usr/bin/python3 bench/compare_vtk_mip.py build/release [--rounds 3]
"""
import argparse
import json
import os
import statistics
import subprocess
import time

import vtk
from fresh_build import add_stale_option, require_fresh

ap = argparse.ArgumentParser()
ap.add_argument("build")
ap.add_argument("--rounds", type=int, default=3)
add_stale_option(ap)
args = ap.parse_args()
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
scene = json.load(open(os.path.join(root, "scenes/mri-ch2better.json")))
nii = os.path.normpath(os.path.join(root, "scenes", scene["volume"]))
cam = scene["camera"]

r = vtk.vtkNIFTIImageReader()
r.SetFileName(nii)
r.Update()
m = vtk.vtkFixedPointVolumeRayCastMapper()
m.SetInputData(r.GetOutput())
m.SetBlendModeToMaximumIntensity()
m.SetAutoAdjustSampleDistances(0)
m.SetSampleDistance(0.5)
ctf = vtk.vtkColorTransferFunction()
ctf.AddRGBPoint(0, 0, 0, 0)
ctf.AddRGBPoint(255, 1, 1, 1)
otf = vtk.vtkPiecewiseFunction()
otf.AddPoint(0, 0)
otf.AddPoint(255, 1)
prop = vtk.vtkVolumeProperty()
prop.SetColor(ctf)
prop.SetScalarOpacity(otf)
prop.SetInterpolationTypeToLinear()
vol = vtk.vtkVolume()
vol.SetMapper(m)
vol.SetProperty(prop)
ren = vtk.vtkRenderer()
ren.AddVolume(vol)
win = vtk.vtkRenderWindow()
win.SetOffScreenRendering(1)
win.AddRenderer(ren)
win.SetSize(512, 512)
c = ren.GetActiveCamera()
c.SetPosition(*cam["position"])
c.SetFocalPoint(*cam["focal_point"])
c.SetViewUp(*cam["view_up"])
c.SetViewAngle(cam.get("view_angle", 30))
ren.ResetCameraClippingRange()
win.Render()

cli = os.path.join(args.build, "apps/optivol/optivol")
require_fresh(cli, args.allow_stale)
tf = json.dumps({"points": [[0, 0, 0, 0, 0], [255, 1, 1, 1, 10]]})
ratios = []
for _ in range(args.rounds):
    out = subprocess.run([cli, "render", os.path.join(root, "scenes/mri-ch2better.json"), "--estimator", "mip",
                          "--tf", tf, "--step", "0.5", "--repeat", "5", "--stats", "--quiet", "-o", "/tmp/mip.png"],
                         check=True, capture_output=True, text=True).stdout.strip().splitlines()[-1]
    o = json.loads(out)["seconds"]
    ts = []
    for _ in range(5):
        c.Azimuth(0.0001)
        t0 = time.time()
        win.Render()
        ts.append(time.time() - t0)
    v = statistics.median(ts)
    ratios.append(v / o)
    print(f"optivol {o:.4f} s  VTK {v:.4f} s  VTK/optivol {v / o:.2f}")
print(f"median VTK/optivol {statistics.median(ratios):.2f}")

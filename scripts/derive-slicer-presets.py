#!/usr/bin/python3
"""3D Slicer's volume-rendering presets as npm's @cornerstonejs/core ships
them (dist/esm/constants/viewportPresets.js: Slicer's preset strings inside
a JavaScript module), written as Slicer .vp files in the order of
vtkMRMLVolumePropertyStorageNode (interpolation, shade, diffuse, ambient,
specular, specular power, scalar opacity, gradient opacity, colour), and the
colours and opacities VTK's vtkColorTransferFunction and vtkPiecewiseFunction
give them, for optivol's preset tests (tests/optics/slicer_presets_test.cpp).

Writes CACHE/presets/slicer/NAME.vp and CACHE/presets/slicer/reference.json;
and CT-Bone with a gradient opacity that varies (varying/CT-Bone-ramp.vp),
with VTK's scalar opacity, gradient opacity and colour at a grid of values
and gradient magnitudes (varying/reference.json), for the separable 2D TF.
Usage: derive-slicer-presets.py CACHE_DIR
"""
import json
import os
import re
import sys

import vtk

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from datagen import npm_member  # noqa: E402

VERSION = "5.14.0"
cache = sys.argv[1]
out = os.path.join(cache, "presets", "slicer")
ref_path = os.path.join(out, "reference.json")
varying_ref = os.path.join(out, "varying", "reference.json")
if os.path.exists(ref_path) and os.path.exists(varying_ref):
    sys.exit(0)
os.makedirs(out, exist_ok=True)
js = npm_member(cache, "@cornerstonejs/core", VERSION, "package/dist/esm/constants/viewportPresets.js")
presets = []
for body in re.findall(r"\{([^{}]*)\}", js):
    fields = dict(re.findall(r"(\w+):\s*'([^']*)'", body))
    if "name" in fields and "colorTransfer" in fields:
        presets.append(fields)
ref = {}
for p in presets:
    name = p["name"]
    lines = [p["interpolation"], p["shade"], p["diffuse"], p["ambient"], p["specular"], p["specularPower"],
             p["scalarOpacity"], p["gradientOpacity"], p["colorTransfer"]]
    with open(os.path.join(out, name + ".vp"), "w") as f:
        f.write("\n".join(lines) + "\n")
    col = [float(x) for x in p["colorTransfer"].split()[1:]]
    op = [float(x) for x in p["scalarOpacity"].split()[1:]]
    grad = [float(x) for x in p["gradientOpacity"].split()[1:]]
    ctf = vtk.vtkColorTransferFunction()
    for i in range(0, len(col), 4):
        ctf.AddRGBPoint(col[i], col[i + 1], col[i + 2], col[i + 3])
    pwf = vtk.vtkPiecewiseFunction()
    for i in range(0, len(op), 2):
        pwf.AddPoint(op[i], op[i + 1])
    gof = vtk.vtkPiecewiseFunction()
    for i in range(0, len(grad), 2):
        gof.AddPoint(grad[i], grad[i + 1])
    lo = min(col[0], op[0])
    hi = max(col[-4], op[-2])
    xs = [lo + (hi - lo) * k / 400.0 for k in range(401)]
    ref[name] = {"x": xs, "rgb": [list(ctf.GetColor(x)) for x in xs], "opacity": [pwf.GetValue(x) for x in xs],
                 "gradient_opacity": gof.GetValue(0.5 * (grad[0] + grad[-2])), "shade": p["shade"] == "1",
                 "diffuse": float(p["diffuse"]), "ambient": float(p["ambient"]), "specular": float(p["specular"]),
                 "specular_power": float(p["specularPower"])}
with open(ref_path + ".part", "w") as f:
    json.dump(ref, f)
os.replace(ref_path + ".part", ref_path)

# CT-Bone with a gradient opacity that rises with the gradient magnitude, as
# Slicer's editor makes one (and a step in it), and VTK's functions at a grid.
bone = next(p for p in presets if p["name"] == "CT-Bone")
ramp = "10 0 0 40 0.3 120 0.8 120 0.9 400 1"
os.makedirs(os.path.join(out, "varying"), exist_ok=True)
lines = [bone["interpolation"], bone["shade"], bone["diffuse"], bone["ambient"], bone["specular"],
         bone["specularPower"], bone["scalarOpacity"], ramp, bone["colorTransfer"]]
with open(os.path.join(out, "varying", "CT-Bone-ramp.vp"), "w") as f:
    f.write("\n".join(lines) + "\n")


def pwf_of(text, stride):
    v = [float(x) for x in text.split()[1:]]
    if stride == 2:
        f = vtk.vtkPiecewiseFunction()
        for i in range(0, len(v), 2):
            f.AddPoint(v[i], v[i + 1])
    else:
        f = vtk.vtkColorTransferFunction()
        for i in range(0, len(v), 4):
            f.AddRGBPoint(v[i], v[i + 1], v[i + 2], v[i + 3])
    return f, v


sop, sv = pwf_of(bone["scalarOpacity"], 2)
gop, gv = pwf_of(ramp, 2)
ctf, cv = pwf_of(bone["colorTransfer"], 4)
lo, hi = min(sv[0], cv[0]) - 50, max(sv[-2], cv[-4]) + 50
xs = [lo + (hi - lo) * k / 300.0 for k in range(301)]
gs = [450.0 * k / 90.0 for k in range(91)]
with open(varying_ref + ".part", "w") as f:
    json.dump({"x": xs, "g": gs, "opacity": [sop.GetValue(x) for x in xs], "rgb": [list(ctf.GetColor(x)) for x in xs],
               "gradient_opacity": [gop.GetValue(g) for g in gs]}, f)
os.replace(varying_ref + ".part", varying_ref)

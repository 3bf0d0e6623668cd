#!/usr/bin/python3
"""ParaView's colour-map presets as vtk.js ships them (npm @kitware/vtk.js,
Rendering/Core/ColorTransferFunction/ColorMaps.json.js: the JSON of
ParaView's preset list inside a JavaScript module), extracted to a ParaView
colormap JSON file, and the colours VTK's own vtkColorTransferFunction gives
for each preset (its ColorSpace, HSV without wrapping as ParaView sets it),
for optivol's preset tests (tests/optics/paraview_presets_test.cpp).

Writes CACHE/presets/vtkjs-colormaps.json and CACHE/presets/vtkjs-reference.json.
Usage: derive-presets.py CACHE_DIR
"""
import io
import json
import os
import re
import sys

import vtk

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from datagen import npm_member  # noqa: E402

VERSION = "37.4.3"
cache = sys.argv[1]
out = os.path.join(cache, "presets")
ref_path = os.path.join(out, "vtkjs-reference.json")
if os.path.exists(ref_path):
    sys.exit(0)
os.makedirs(out, exist_ok=True)
js = npm_member(cache, "@kitware/vtk.js", VERSION, "package/Rendering/Core/ColorTransferFunction/ColorMaps.json.js")
# var ColorMaps_default = JSON.parse("...");  -- a JavaScript string literal of JSON.
literal = re.search(r'JSON\.parse\((".*")\);', js, re.S).group(1)
maps = json.loads(json.loads(literal))
with open(os.path.join(out, "vtkjs-colormaps.json.part"), "w") as f:
    json.dump(maps, f)
os.replace(os.path.join(out, "vtkjs-colormaps.json.part"), os.path.join(out, "vtkjs-colormaps.json"))

ref = {}
for m in maps:
    pts = m.get("RGBPoints")
    if not pts:
        continue
    ctf = vtk.vtkColorTransferFunction()
    space = m.get("ColorSpace", "RGB")
    {"RGB": ctf.SetColorSpaceToRGB, "HSV": ctf.SetColorSpaceToHSV, "Lab": ctf.SetColorSpaceToLab,
     "CIELAB": ctf.SetColorSpaceToLab, "Diverging": ctf.SetColorSpaceToDiverging}[space]()
    ctf.HSVWrapOff()
    for i in range(0, len(pts), 4):
        ctf.AddRGBPoint(pts[i], pts[i + 1], pts[i + 2], pts[i + 3])
    lo, hi = pts[0], pts[-4]
    xs = [lo + (hi - lo) * k / 200.0 for k in range(201)]
    ref[m["Name"]] = {"space": space, "x": xs, "rgb": [list(ctf.GetColor(x)) for x in xs]}
with open(ref_path + ".part", "w") as f:
    json.dump(ref, f)
os.replace(ref_path + ".part", ref_path)

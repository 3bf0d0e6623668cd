#!/usr/bin/python3
"""Tetrahedral meshes: optivol's cell-traversal ray caster against VTK 9.1's
vtkUnstructuredGridVolumeRayCastMapper and vtkProjectedTetrahedraMapper, in
one run on one machine, 512x512 (issue 3 §5).

  xvfb-run -a /usr/bin/python3 bench/compare_vtk_mesh.py build/release [--frames 5]

Mesh: the bench's blob field sampled on 65^3 points, tetrahedralized by VTK's
vtkDataSetTriangleFilter (5 tets per voxel: 1,310,720 tets) and written as
.vtu, which optivol reads; the same TF (VTK's unstructured mappers take
opacity as tau per unit length: ../shared/NOTES.md) and camera. Also times
optivol alone on mayavi2's disk_out_ref.ex2 (44,832 tets).

Reports, per renderer: set-up (optivol: adjacency, then tet records and the
boundary BVH; VTK: its first frame, which builds its own structures), the
median per-frame time of the following frames, rays/s and segments/s, and
memory per tet of optivol's render structures; and the RMS difference of
each image to optivol's exact (linear) image.
"""
import argparse
import json
import os
import statistics
import subprocess
import tempfile

import numpy as np
import vtk
from vtk.util import numpy_support

from vtk_common import read_pfm, render_timed
from fresh_build import add_stale_option, require_fresh

ap = argparse.ArgumentParser()
ap.add_argument("build", help="optivol build folder (e.g. build/release)")
ap.add_argument("--frames", type=int, default=5)
ap.add_argument("--data", default="data/cache", help="folder with disk_out_ref.ex2")
ap.add_argument("--skip-projected", action="store_true")
add_stale_option(ap)
args = ap.parse_args()

cli = os.path.join(args.build, "apps/optivol/optivol")
require_fresh(cli, args.allow_stale)
tmp = tempfile.mkdtemp(prefix="optivol-vtk-mesh-")
subprocess.run([os.path.join(args.build, "bench/optivol_bench_scene"), tmp, "65"], check=True)
meta = json.load(open(os.path.join(tmp, "blobs65.json")))
tfp = json.load(open(os.path.join(tmp, "blobs_tf.json")))["points"]
cam = json.load(open(os.path.join(tmp, "blobs_camera.json")))
W = H = 512
n = meta["dims"][0]
h = meta["spacing"][0]

# The mesh, built by VTK and written for optivol.
raw = np.fromfile(os.path.join(tmp, "blobs65.raw"), dtype="<f4")
img = vtk.vtkImageData()
img.SetDimensions(n, n, n)
img.SetSpacing(h, h, h)
arr = numpy_support.numpy_to_vtk(raw, deep=1, array_type=vtk.VTK_FLOAT)
arr.SetName("blobs")
img.GetPointData().SetScalars(arr)
tri = vtk.vtkDataSetTriangleFilter()
tri.SetInputData(img)
tri.Update()
ug = tri.GetOutput()
mesh_path = os.path.join(tmp, "blobs65_tets.vtu")
wr = vtk.vtkXMLUnstructuredGridWriter()
wr.SetFileName(mesh_path)
wr.SetInputData(ug)
wr.SetDataModeToAppended()
wr.EncodeAppendedDataOff()
wr.Write()
ntets = ug.GetNumberOfCells()


def optivol(volume, tf, camera, out, extra=()):
    r = subprocess.run([cli, "render", "--volume", volume, "--tf", tf, "--camera", camera, "--size", f"{W}x{H}",
                        "--stats", "--quiet", "-o", out, *extra], check=True, capture_output=True, text=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


tf_path = os.path.join(tmp, "blobs_tf.json")
cam_path = os.path.join(tmp, "blobs_camera.json")
res = {"machine_cores": os.cpu_count(), "tets": ntets, "size": [W, H], "optivol": {}}
ref_path = os.path.join(tmp, "linear.pfm")
images = {}
for scheme in ("linear", "preintegrated", "constant"):
    out = os.path.join(tmp, scheme + ".pfm")
    st = optivol(mesh_path, tf_path, cam_path, out, ["--scheme", scheme, "--repeat", str(args.frames + 1)])
    images[scheme] = read_pfm(out)
    res["optivol"][scheme] = {
        "seconds_median": st["seconds"], "first_frame_seconds": st["first_seconds"],
        "adjacency_seconds": st["adjacency_seconds"], "setup_seconds": st["setup_seconds"],
        "rays_per_second": st["rays_per_second"], "segments_per_second": st["samples_per_second"],
        "segments": st["samples"], "bytes_per_tet": st["bytes_per_tet"]}
ref = images["linear"]


def rms(a):
    d = a - ref
    return float(np.sqrt(np.mean(d * d)))


for scheme in ("preintegrated", "constant"):
    res["optivol"][scheme]["rms_vs_linear"] = rms(images[scheme])

# VTK
otf = vtk.vtkPiecewiseFunction()
ctf = vtk.vtkColorTransferFunction()
for p in tfp:
    otf.AddPoint(p[0], p[4])  # tau per unit length (unit distance 1)
    ctf.AddRGBPoint(p[0], p[1], p[2], p[3])
prop = vtk.vtkVolumeProperty()
prop.SetScalarOpacity(otf)
prop.SetScalarOpacityUnitDistance(1.0)
prop.SetColor(ctf)
prop.ShadeOff()


def vtk_render(mapper):
    mapper.SetInputData(ug)
    times, im = render_timed(mapper, prop, cam, W, H, args.frames)
    return {"first_frame_seconds": times[0], "seconds_median": statistics.median(times[1:]),
            "rms_vs_optivol_linear": rms(im)}


rc = vtk.vtkUnstructuredGridVolumeRayCastMapper()
rc.SetNumberOfThreads(os.cpu_count())
res["vtk_raycast"] = vtk_render(rc)
if not args.skip_projected:
    res["vtk_projected_tetrahedra"] = vtk_render(vtk.vtkProjectedTetrahedraMapper())
lin = res["optivol"]["linear"]
res["speedup_vtk_raycast_over_optivol_linear"] = res["vtk_raycast"]["seconds_median"] / lin["seconds_median"]
res["optivol_setup_seconds"] = lin["adjacency_seconds"] + lin["setup_seconds"]

# disk_out_ref: optivol alone (44,832 tets after the 6-tet split).
disk = os.path.join(args.data, "disk_out_ref.ex2")
if os.path.exists(disk):
    here = os.path.dirname(os.path.abspath(__file__))
    scene = json.load(open(os.path.join(here, "../scenes/disk_out_ref.json")))
    disk_cam = os.path.join(tmp, "disk_camera.json")
    json.dump(scene["camera"], open(disk_cam, "w"))
    st = optivol(disk, os.path.join(here, "../scenes/tf/disk-temperature.json"), disk_cam,
                 os.path.join(tmp, "disk.pfm"), ["--field", "Temp", "--repeat", str(args.frames + 1)])
    res["disk_out_ref"] = {"tets": st["tets"], "seconds_median": st["seconds"],
                           "rays_per_second": st["rays_per_second"], "segments_per_second": st["samples_per_second"],
                           "adjacency_seconds": st["adjacency_seconds"], "setup_seconds": st["setup_seconds"],
                           "bytes_per_tet": st["bytes_per_tet"]}
print(json.dumps(res, indent=1))

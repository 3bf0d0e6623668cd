#!/usr/bin/python3
"""Side-by-side timing and error of optivol and VTK 9.1's CPU ray caster
(vtkFixedPointVolumeRayCastMapper) in one run on one machine, on one of:
  --scene blobs     the bench's 128^3 float blob scene, 512x512, step half a voxel (default);
  --scene ch2better scenes/mri-ch2better.json (301x370x316 uint8 MRI; VTK reads the
                    NIfTI file with its own vtkNIFTIImageReader), step one voxel;
  --scene cube      an n^3 uint8 volume (--cube-n, default 512) over [0, 1]^3, zero but
                    for a centred cube of side 1/4 and value 100, TF
                    [[0,1,1,1,0],[50,1,1,1,0],[100,1,1,1,20]], camera (1.6, 1.25, 1.9)
                    looking at the centre, view angle 30, step one voxel;
at --size WxH (default 512x512).

  xvfb-run -a /usr/bin/python3 bench/compare_vtk.py build/release [--scene ch2better] [--frames 7]

Both render the same raw volume, camera and transfer function. Each stops
a ray at its own early-termination threshold unless --ert says otherwise:
optivol at T < 1e-3, VTK at T < 255/32768 = 0.0078 (--ert vtk gives optivol
VTK's). VTK takes
opacity per unit distance u: we give it a = 1 - exp(-tau u) sampled densely
from optivol's piecewise-linear tau, and colour c (VTK premultiplies by the
per-sample opacity, source tau c: ../shared/NOTES.md). Trilinear
interpolation, fixed sample distance, no shading. The error of each image is
measured against an optivol render with a 16x finer step (the converged
integral), as RMS and max over pixels of linear RGB.
Prints medians of the per-frame times (VTK: frames after the first).
With --rounds N the two renderers take turns N times (optivol's frames, then
VTK's, each round), and the speedup reported is the median of the N rounds'
ratios: the machine's load changes over seconds, and turns that close
together see nearly the same load.

With --shade both shade with a headlight: VTK's Phong-style shading
(ambient 0.15, diffuse 0.8, specular 0.2, power 32) against optivol's
Blinn–Phong with the same constants (glow 0.15). The two models differ in
detail, so only optivol's error (against its own converged shaded render)
is meaningful then; the timing is the point.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

import numpy as np
import vtk
from vtk.util import numpy_support

from vtk_common import read_pfm, render_timed
from fresh_build import add_stale_option, require_fresh

ap = argparse.ArgumentParser()
ap.add_argument("build", help="optivol build folder (e.g. build/release)")
ap.add_argument("--frames", type=int, default=7)
ap.add_argument("--save", help="folder for the two images (PNG, linear values x 255) and their difference")
ap.add_argument("--step-factor", type=float, default=1.0,
                help="optivol's step as a multiple of half a voxel (VTK keeps half a voxel)")
ap.add_argument("--sweep", action="store_true",
                help="also time optivol at steps of 2, 4, 8, 16 and 32 half-voxels and report each error, "
                     "to compare at equal error")
ap.add_argument("--shade", action="store_true", help="shaded renders (headlight, Blinn-Phong / VTK Phong)")
ap.add_argument("--gradient", default=None,
                help="with --shade, optivol's gradient estimator (default: central differences, as VTK's; cell: "
                     "the derivative of the trilinear reconstruction); the reference keeps central differences")
ap.add_argument("--scene", choices=["blobs", "ch2better", "cube"], default="blobs")
ap.add_argument("--size", default="512x512", help="image WxH")
ap.add_argument("--cube-n", type=int, default=512, help="--scene cube: samples per axis")
ap.add_argument("--ert", default=None,
                help="optivol's early-termination threshold on T (default: optivol's own, 1e-3); 'vtk' for "
                     "the fixed-point caster's own, T < 255/32768 (its REMAININGOPACITY < 0xff)")
ap.add_argument("--rounds", type=int, default=1,
                help="alternate the two renderers this many times; report the median of the rounds' ratios")
add_stale_option(ap)
args = ap.parse_args()
if args.gradient and not args.shade:
    ap.error("--gradient needs --shade")
# vtkFixedPointVolumeRayCastMapper's early ray termination: a ray stops once
# its remaining opacity, in 15-bit fixed point, falls below 0xff.
VTK_ERT = 255 / 32768
ert_args = [] if args.ert is None else ["--ert", repr(VTK_ERT) if args.ert == "vtk" else args.ert]
shade_args = ["--shading", "blinn-phong", "--kd", "0.8", "--ks", "0.2", "--shininess", "32", "--glow", "0.15"] \
    if args.shade else []

cli = os.path.join(args.build, "apps/optivol/optivol")
stale_count = require_fresh(cli, args.allow_stale)
scene_writer = os.path.join(args.build, "bench/optivol_bench_scene")
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
tmp = tempfile.mkdtemp(prefix="optivol-vtk-")
W, H = map(int, args.size.split("x"))


def vtk_image(a, spacing, origin, vtk_type):
    """vtkImageData of numpy array a (z, y, x order, x fastest)."""
    im = vtk.vtkImageData()
    im.SetDimensions(a.shape[2], a.shape[1], a.shape[0])
    im.SetSpacing(*spacing)
    im.SetOrigin(*origin)
    im.GetPointData().SetScalars(numpy_support.numpy_to_vtk(a.reshape(-1), deep=1, array_type=vtk_type))
    return im


if args.scene == "blobs":
    subprocess.run([scene_writer, tmp], check=True)
    meta = json.load(open(os.path.join(tmp, "blobs128.json")))
    tf = json.load(open(os.path.join(tmp, "blobs_tf.json")))["points"]
    cam = json.load(open(os.path.join(tmp, "blobs_camera.json")))
    n = meta["dims"][0]
    h = meta["spacing"][0]
    step = 0.5 * h
    volume_args = ["--volume", os.path.join(tmp, "blobs128.json"), "--tf", os.path.join(tmp, "blobs_tf.json"),
                   "--camera", os.path.join(tmp, "blobs_camera.json")]
    raw = np.fromfile(os.path.join(tmp, "blobs128.raw"), dtype="<f4").reshape(n, n, n)
    img = vtk_image(raw, (h, h, h), (0, 0, 0), vtk.VTK_FLOAT)
elif args.scene == "ch2better":
    scene = json.load(open(os.path.join(root, "scenes/mri-ch2better.json")))
    nii = os.path.normpath(os.path.join(root, "scenes", scene["volume"]))
    tf_path = os.path.join(root, "scenes", scene["tf"])
    tf = json.load(open(tf_path))["points"]
    cam = scene["camera"]
    # VTK reads the file with its own reader; the placement (origin) is
    # optivol's, which VTK's reader leaves in its separate qform matrix.
    info = subprocess.run([cli, "info", nii], check=True, capture_output=True, text=True).stdout
    origin = [float(x) for x in info.split("origin:")[1].split("\n")[0].split()]
    reader = vtk.vtkNIFTIImageReader()
    reader.SetFileName(nii)
    reader.Update()
    img = vtk.vtkImageData()
    img.DeepCopy(reader.GetOutput())
    img.SetOrigin(*origin)
    h = min(img.GetSpacing())
    step = h
    volume_args = ["--volume", nii, "--tf", tf_path, "--camera", json.dumps(cam), "--background", "0,0,0"]
else:
    n = args.cube_n
    a = np.zeros((n, n, n), np.uint8)
    q, o = n // 4, (n - n // 4) // 2
    a[o:o + q, o:o + q, o:o + q] = 100
    a.tofile(os.path.join(tmp, "cube.raw"))
    json.dump({"file": "cube.raw", "dims": [n, n, n], "spacing": [1 / n] * 3, "dtype": "uint8"},
              open(os.path.join(tmp, "cube.json"), "w"))
    tf = [[0, 1, 1, 1, 0], [50, 1, 1, 1, 0], [100, 1, 1, 1, 20]]
    cam = {"position": [1.6, 1.25, 1.9], "focal_point": [0.5, 0.5, 0.5], "view_up": [0, 1, 0], "view_angle": 30}
    h = 1 / n
    step = h
    volume_args = ["--volume", os.path.join(tmp, "cube.json"), "--tf", json.dumps({"points": tf}),
                   "--camera", json.dumps(cam)]
    img = vtk_image(a, (h, h, h), (0, 0, 0), vtk.VTK_UNSIGNED_CHAR)
    del a


def optivol(step_, out, extra=()):
    r = subprocess.run([cli, "render", *volume_args, "--size", f"{W}x{H}", "--step", repr(step_), "--stats",
                        "--quiet", "-o", out, *extra],
                       check=True, capture_output=True, text=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


# Reference: 16x finer step, no early termination (shaded: central
# differences, whatever --gradient times).
ref_path = os.path.join(tmp, "ref.pfm")
optivol(step / 16, ref_path, ["--ert", "0", "--no-jitter", *shade_args])
if args.gradient:
    shade_args += ["--gradient", args.gradient]
ref = read_pfm(ref_path)

ov_path = os.path.join(tmp, "ov.pfm")

u = 1.0
otf = vtk.vtkPiecewiseFunction()
ctf = vtk.vtkColorTransferFunction()
pts = np.array(tf, dtype=float)
xs = np.linspace(pts[0, 0], pts[-1, 0], 1025)
tau = np.interp(xs, pts[:, 0], pts[:, 4])
for x, t in zip(xs, tau):
    otf.AddPoint(float(x), float(1 - np.exp(-t * u)))
for p in tf:
    ctf.AddRGBPoint(p[0], p[1], p[2], p[3])
prop = vtk.vtkVolumeProperty()
prop.SetScalarOpacity(otf)
prop.SetScalarOpacityUnitDistance(u)
prop.SetColor(ctf)
prop.SetInterpolationTypeToLinear()
if args.shade:
    prop.ShadeOn()
    prop.SetAmbient(0.15)
    prop.SetDiffuse(0.8)
    prop.SetSpecular(0.2)
    prop.SetSpecularPower(32)
else:
    prop.ShadeOff()


def make_mapper():
    m = vtk.vtkFixedPointVolumeRayCastMapper()
    m.SetInputData(img)
    m.SetAutoAdjustSampleDistances(0)
    m.SetSampleDistance(step)
    m.SetNumberOfThreads(os.cpu_count())
    return m


# Each round: optivol in one process renders `frames` frames (loading
# excluded) and reports their median; then VTK's median of its frames after
# the first. Each round's first frames are first frames of the volume: a new
# optivol process (its per-volume set-up plus the first render) and a new VTK
# mapper (whose first render builds its gradients and encodings) in a window
# already made.
rounds = []
firsts = []
for _ in range(max(1, args.rounds)):
    ov_stats = optivol(step * args.step_factor, ov_path, ["--repeat", str(args.frames + 1), *shade_args, *ert_args])
    vtk_times, vimg = render_timed(make_mapper(), prop, cam, W, H, args.frames)
    rounds.append((ov_stats["seconds"], statistics.median(vtk_times[1:])))
    firsts.append((ov_stats["setup_seconds"] + ov_stats["first_seconds"], vtk_times[0]))
ov = read_pfm(ov_path)


def err(a):
    d = a - ref
    return float(np.sqrt(np.mean(d * d))), float(np.abs(d).max())


if args.save:
    os.makedirs(args.save, exist_ok=True)
    for name, im in (("optivol", ov), ("vtk", vimg), ("reference", ref), ("vtk_minus_reference_x10", np.abs(vimg - ref) * 10)):
        a = (np.clip(im, 0, 1) * 255 + 0.5).astype(np.uint8)
        v = vtk.vtkImageData()
        v.SetDimensions(W, H, 1)
        v.GetPointData().SetScalars(numpy_support.numpy_to_vtk(a[::-1].reshape(-1, 3), deep=1))
        w = vtk.vtkPNGWriter()
        w.SetFileName(os.path.join(args.save, name + ".png"))
        w.SetInputData(v)
        w.Write()

res = {
    "scene": args.scene, "size": args.size,
    "machine_cores": os.cpu_count(), "optivol_sources_newer_than_binary": stale_count,
    "shaded": args.shade, "optivol_gradient": args.gradient or "central",
    "optivol_step": step * args.step_factor, "vtk_step": step,
    "optivol_ert": float(ert_args[1]) if ert_args else "default", "vtk_ert": VTK_ERT,
    "optivol_samples": ov_stats["samples"],
    "optivol_seconds_median": statistics.median(r[0] for r in rounds),
    "optivol_first_frame_seconds": statistics.median(f[0] for f in firsts),
    "vtk_seconds_median": statistics.median(r[1] for r in rounds),
    "vtk_first_frame_seconds": statistics.median(f[1] for f in firsts),
    "first_frame_speedup": statistics.median(v / o for o, v in firsts),
    "optivol_rms_error": err(ov)[0], "optivol_max_error": err(ov)[1],
    "vtk_rms_error": err(vimg)[0], "vtk_max_error": err(vimg)[1],
}
res["speedup_vtk_over_optivol"] = statistics.median(v / o for o, v in rounds)
if len(rounds) > 1:
    res["rounds"] = [{"optivol_seconds": o, "vtk_seconds": v, "speedup": v / o} for o, v in rounds]
if args.sweep:
    rows = []
    for f in (2, 4, 8, 16, 32):
        st = optivol(step * f, ov_path, ["--repeat", str(args.frames + 1), *shade_args, *ert_args])
        e = err(read_pfm(ov_path))
        rows.append({"step_factor": f, "optivol_seconds_median": st["seconds"], "optivol_rms_error": e[0],
                     "optivol_max_error": e[1], "speedup_vtk_over_optivol": res["vtk_seconds_median"] / st["seconds"]})
    res["sweep"] = rows
print(json.dumps(res, indent=1))

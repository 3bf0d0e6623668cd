#!/usr/bin/python3
"""optivol's path tracer against Blender Cycles (Debian's blender 3.4, CPU) at
equal time, on the bench's 128^3 blob density (issue 12).

  /usr/bin/python3 bench/compare_cycles.py build/release [--size 128]

Needs `optivol_bench_scene out/bench` (the blob volume), and, for the bench
only (not for the build or the tests): apt-get install blender python3-openvdb
python3-numpy.

The same medium in both: extinction sigma * v (v the blob value), single-
scattering albedo a, Henyey-Greenstein g; a sun of irradiance E travelling
along D (angle 0); the background as a constant world of radiance B that
lights the medium; the same perspective camera; a box pixel filter; no
clamping, denoising or adaptive sampling; Cycles' volume bounces = max depth
- 1 (optivol's depth counts the first scattering). The density goes to
Cycles as an OpenVDB grid written with pyopenvdb (voxel i at i * spacing,
like optivol's grid point i).

The reference is a long optivol render. For each renderer and sample count
it reports the wall time of the render and the RMSE over pixels and channels
against the reference; the time each needs to reach a given RMSE is read off
by log-log interpolation. Cycles 3.4 ray-marches heterogeneous volumes, so its
converged images carry a bias set by its step rate: its RMSE at the largest
sample count, against the reference, at the default step rate 1 and at a fine
one, shows it.
"""
import argparse
import json
import math
import os
import struct
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def read_pfm(path):
    with open(path, "rb") as f:
        kind = f.readline().strip()
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    c = 3 if kind == b"PF" else 1
    return data.reshape(h, w, c)[::-1, :, :3]  # PFM rows run from the bottom


def rmse(a, b):
    return float(np.sqrt(np.mean((a.astype(np.float64) - b) ** 2)))


def time_at(points, target):
    """Seconds at which RMSE reaches target, log-log interpolated over (s, rmse)."""
    pts = sorted(points)
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        if e0 >= target >= e1 and e0 > e1:
            x = (math.log(e0) - math.log(target)) / (math.log(e0) - math.log(e1))
            return math.exp(math.log(t0) + x * (math.log(t1) - math.log(t0)))
    return None


def main():
    p = argparse.ArgumentParser()
    p.add_argument("build")
    p.add_argument("--size", type=int, default=128)
    p.add_argument("--reference-samples", type=int, default=4096)
    p.add_argument("--samples", default="4,16,64,256,1024", help="optivol's sample counts")
    p.add_argument("--cycles-samples", default="4,16,64,256", help="Cycles' at step rate 1")
    p.add_argument("--fine-samples", default="64", help="Cycles' at the fine step rate 0.25")
    p.add_argument("--threads", type=int, default=os.cpu_count())
    a = p.parse_args()
    exe = os.path.join(os.path.abspath(a.build), "apps", "optivol", "optivol")
    spp = [int(s) for s in a.samples.split(",")]
    cycles_spp = {1.0: [int(s) for s in a.cycles_samples.split(",")],
                  0.25: [int(s) for s in a.fine_samples.split(",")]}
    tmp = tempfile.mkdtemp(prefix="optivol_cycles_")
    sigma, albedo, g, E = 20.0, 0.8, 0.5, 3.0
    D = [-1.0, -1.0, -0.4]
    B = [0.25, 0.3, 0.4]
    cam = json.load(open(os.path.join(ROOT, "out/bench/blobs_camera.json")))
    side = json.load(open(os.path.join(ROOT, "out/bench/blobs128.json")))
    n = side["dims"]
    h = side["spacing"][0]
    vol = np.fromfile(os.path.join(ROOT, "out/bench", side["file"]), dtype=np.float32).reshape(n[2], n[1], n[0])

    # The density as an OpenVDB grid (index [x, y, z]).
    import pyopenvdb as vdb
    grid = vdb.FloatGrid()
    grid.copyFromArray(np.ascontiguousarray(vol.transpose(2, 1, 0)))
    grid.transform = vdb.createLinearTransform(voxelSize=h)
    grid.name = "density"
    vdb_path = os.path.join(tmp, "blobs.vdb")
    vdb.write(vdb_path, grids=[grid])

    tf = os.path.join(tmp, "tf.json")
    json.dump({"points": [[0, albedo, albedo, albedo, 0], [1, albedo, albedo, albedo, sigma]]}, open(tf, "w"))
    scene = ["--volume", os.path.join(ROOT, "out/bench/blobs128.json"), "--tf", tf,
             "--camera", os.path.join(ROOT, "out/bench/blobs_camera.json"),
             "--size", "%dx%d" % (a.size, a.size), "--estimator", "path", "--phase", "hg", "--g", str(g),
             "--light", "directional:%g,%g,%g:%g" % (*D, E), "--background", "%g,%g,%g" % tuple(B),
             "--threads", str(a.threads), "--quiet", "--stats"]

    def optivol(samples, seed, out):
        r = subprocess.run([exe, "render", *scene, "--samples", str(samples), "--seed", str(seed), "-o", out],
                           check=True, capture_output=True, text=True)
        return json.loads(r.stdout.strip().splitlines()[-1])["seconds"]

    ref_path = os.path.join(tmp, "reference.pfm")
    ref_seconds = optivol(a.reference_samples, 999, ref_path)
    ref = read_pfm(ref_path)
    print("reference: optivol %d spp, %.1f s" % (a.reference_samples, ref_seconds), flush=True)

    rows = {"optivol": [], "cycles (step rate 1)": [], "cycles (step rate 0.25)": []}
    for s in spp:
        out = os.path.join(tmp, "optivol_%d.pfm" % s)
        t = optivol(s, 1, out)
        rows["optivol"].append((s, t, rmse(read_pfm(out), ref)))
        print("optivol %d spp: %.3f s, RMSE %.5f" % rows["optivol"][-1], flush=True)

    for name, rate in (("cycles (step rate 1)", 1.0), ("cycles (step rate 0.25)", 0.25)):
        d = os.path.join(tmp, "rate_%g" % rate)
        os.makedirs(d)
        cfg = {"vdb": vdb_path, "sigma": sigma, "albedo": albedo, "g": g, "sun_irradiance": E,
               "sun_direction": D, "background": B, "size": a.size, "samples": [1] + cycles_spp[rate], "max_depth": 64,
               "step_rate": rate, "threads": a.threads, "dir": d, "result": os.path.join(d, "result.json"),
               "position": cam["position"], "focal_point": cam["focal_point"], "view_up": cam["view_up"],
               "view_angle": cam["view_angle"]}
        cfg_path = os.path.join(d, "config.json")
        json.dump(cfg, open(cfg_path, "w"))
        subprocess.run(["blender", "-b", "--factory-startup", "-noaudio", "-P",
                        os.path.join(ROOT, "bench", "cycles_scene.py"), "--", cfg_path],
                       check=True, capture_output=True, text=True)
        res = json.load(open(cfg["result"]))
        for r in res[1:]:
            img = np.fromfile(os.path.join(d, "cycles_%d.f32" % r["samples"]), dtype=np.float32)
            img = img.reshape(a.size, a.size, 3)
            rows[name].append((r["samples"], r["seconds"], rmse(img, ref)))
            print("%s %d spp: %.3f s, RMSE %.5f" % (name, *rows[name][-1]), flush=True)
        print("%s: 1-spp render (scene sync and set-up) %.3f s" % (name, res[0]["seconds"]), flush=True)

    print()
    print("| renderer | samples per pixel: seconds, RMSE |")
    print("|---|---|")
    for name, r in rows.items():
        print("| %s | %s |" % (name, "; ".join("%d: %.3f s, %.4f" % x for x in r)))
    print()
    for name in ("cycles (step rate 1)", "cycles (step rate 0.25)"):
        for (_, tc, ec) in rows[name]:
            to = time_at([(t, e) for _, t, e in rows["optivol"]], ec)
            if to:
                print("%s reaches RMSE %.4f in %.3f s; optivol in %.3f s (%.1fx less time)" %
                      (name, ec, tc, to, tc / to))


if __name__ == "__main__":
    sys.exit(main())

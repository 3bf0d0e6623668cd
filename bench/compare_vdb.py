#!/usr/bin/python3
"""Sparse against dense: the same field rendered from an OpenVDB file (the
sparse medium, medium/vdb_medium.h) and from a dense float32 NIfTI, in
alternating rounds on one machine. Fields: the bench's blob field
(bench/bench_scenes.h) at N^3, values below 0.01 set to 0 (so the tree is
sparse), and mricron-data's ch2better (data/cache/vdb, from
scripts/derive-vdb.py). Prints per scene and estimator the median frame
time of each (optivol --repeat), the samples, the sparse bytes against the
dense grid's, and the peak resident memory of each process.

  /usr/bin/python3 bench/compare_vdb.py build/release [--n 256] [--rounds 3]
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import tempfile

import nibabel as nib
import numpy as np
import pyopenvdb as vdb
from fresh_build import add_stale_option, require_fresh

ap = argparse.ArgumentParser()
ap.add_argument("build")
ap.add_argument("--n", type=int, default=256)
ap.add_argument("--rounds", type=int, default=3)
ap.add_argument("--size", default="512x512")
add_stale_option(ap)
args = ap.parse_args()
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
cli = os.path.join(args.build, "apps/optivol/optivol")
require_fresh(cli, args.allow_stale)
tmp = tempfile.mkdtemp(prefix="optivol-vdb-")


def blobs(n):
    h = 1.0 / (n - 1)
    x, y, z = np.meshgrid(*(np.arange(n, dtype=np.float32) * h,) * 3, indexing="ij")
    c = [(0.3, 0.35, 0.5), (0.68, 0.62, 0.45), (0.5, 0.28, 0.72), (0.42, 0.72, 0.3), (0.7, 0.3, 0.3), (0.3, 0.7, 0.72)]
    v = np.zeros_like(x)
    for p in c:
        v += np.exp(-((x - p[0]) ** 2 + (y - p[1]) ** 2 + (z - p[2]) ** 2) / (2 * 0.08**2))
    edge = 64 * x * (1 - x) * y * (1 - y) * z * (1 - z)
    f = np.minimum(1, v) * np.minimum(1, 4 * edge)
    f[f < 0.01] = 0
    return np.ascontiguousarray(f, dtype=np.float32), h


field, h = blobs(args.n)
affine = np.diag([h, h, h, 1.0])
g = vdb.FloatGrid(0.0)
g.copyFromArray(field, tolerance=0)
g.transform = vdb.createLinearTransform(affine.T.tolist())
g.name = "density"
blob_vdb, blob_nii = os.path.join(tmp, "blobs.vdb"), os.path.join(tmp, "blobs.nii")
vdb.write(blob_vdb, grids=[g])
img = nib.Nifti1Image(field, affine)
img.set_sform(affine, code=1)
nib.save(img, blob_nii)
print(f"blobs {args.n}^3: {np.count_nonzero(field) / field.size:.1%} of the voxels non-zero")

blob_tf = {"points": [[0, 0, 0, 0, 0], [0.1, 0, 0, 0, 0], [0.3, 0.9, 0.4, 0.1, 3], [0.6, 0.2, 0.8, 0.3, 8],
                      [1, 1, 1, 1, 20]]}
blob_cam = {"position": [0.5, 0.5, 3.2], "focal_point": [0.5, 0.5, 0.5], "view_up": [0, 1, 0], "view_angle": 30}
head = json.load(open(os.path.join(root, "scenes/mri-ch2better.json")))
head_tf = os.path.join(root, "scenes", head["tf"])
scenes = [
    ("blobs", blob_vdb, blob_nii, json.dumps(blob_tf), json.dumps(blob_cam), "0.3,0.6"),
    ("ch2better", os.path.join(root, "data/cache/vdb/ch2better.vdb"),
     os.path.join(root, "data/cache/vdb/ch2better-crop.nii.gz"), head_tf, json.dumps(head["camera"]), "60,110"),
]
# (label, estimator, flags); "iso": two exact isosurfaces, opacity 0.6,
# Blinn-Phong on the on-the-fly central gradient (the sparse medium's).
estimators = [("emission", "emission", []), ("mip", "mip", []),
              ("path", "path", ["--samples", "4", "--light", "directional:0,-1,-1:2"]),
              ("iso", "emission", ["--iso-opacity", "0.6", "--shading", "blinn-phong", "--gradient-storage",
                                   "on-the-fly"])]


def run(volume, tf, cam, est, extra):
    cmd = ["/usr/bin/time", "-f", "%M", cli, "render", "--volume", volume, "--tf", tf, "--camera", cam, "--size",
           args.size, "--estimator", est, "--repeat", "5", "--stats", "--quiet", "-o",
           os.path.join(tmp, "out.pfm")] + extra
    p = subprocess.run(cmd, capture_output=True, text=True, check=True)
    lines = p.stderr.strip().splitlines() + p.stdout.strip().splitlines()
    stats = json.loads(next(l for l in lines if l.startswith("{")))
    rss_kb = int(next(l for l in reversed(lines) if l.strip().isdigit()))
    return stats, rss_kb / 1024.0


for name, sparse, dense, tf, cam, iso in scenes:
    for label, est, extra in estimators:
        if label == "iso":
            extra = extra + ["--iso", iso]
        ts, td = [], []
        for _ in range(args.rounds):
            s, rs = run(sparse, tf, cam, est, extra)
            d, rd = run(dense, tf, cam, est, extra)
            ts.append(s["seconds"])
            td.append(d["seconds"])
        a, b = statistics.median(ts), statistics.median(td)
        print(f"{name:9s} {label:8s} sparse {a:.4f} s ({s['samples']} samples, {rs:.0f} MB peak)  dense {b:.4f} s "
              f"({d['samples']} samples, {rd:.0f} MB peak)  sparse/dense {a / b:.2f}  "
              f"tree {s['sparse_bytes'] / 1e6:.1f} MB against {s['dense_bytes'] / 1e6:.1f} MB dense")

#!/usr/bin/python3
"""Paths per second of the scattering estimators, and the cost of --shadows
for local shading, on the bench's blob volume, the ch2better head and
disk_out_ref, in one run on one machine (issue 12).

  python3 bench/scattering.py build/release [--repeat 3]

Needs `optivol_bench_scene out/bench` (the blob scene) and
scripts/fetch-data.sh (ch2better, disk_out_ref). Each configuration renders
--repeat frames and reports the median, as paths (camera samples) per second
for the estimators, and as seconds per frame with and without --shadows
(the ratio is in the same run, back to back), and with --shadow-volume on grids
(the light volume is built in the first frame, reported beside the median).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BLOBS = ["--volume", "out/bench/blobs128.json", "--tf", "out/bench/blobs_tf.json",
         "--camera", "out/bench/blobs_camera.json"]
SCENES = {
    "blob bench (128^3)": BLOBS,
    "scenes/mri-ch2better.json": ["scenes/mri-ch2better.json"],
    "scenes/disk_out_ref.json": ["scenes/disk_out_ref.json"],
}
LIGHT = ["--light", "directional:-1,-1,-0.4:3"]


def run(exe, args, repeat):
    out = subprocess.run([exe, "render", *args, "--repeat", str(repeat), "--stats", "--quiet",
                          "-o", "/tmp/optivol_scattering_bench.pfm"],
                         cwd=ROOT, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    p = argparse.ArgumentParser()
    p.add_argument("build")
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    exe = os.path.join(os.path.abspath(a.build), "apps", "optivol", "optivol")
    print("| scene | `path` (MIS) | `path --light-sampling phase` (no NEE) | `single` |")
    print("|---|---|---|---|")
    for name, scene in SCENES.items():
        cells = []
        for est in (["--estimator", "path"], ["--estimator", "path", "--light-sampling", "phase"],
                    ["--estimator", "single"]):
            args = scene + ["--size", "128x128", "--samples", "8", "--background", "0.25,0.3,0.4"] + LIGHT + est
            s = run(exe, args, a.repeat)
            cells.append("%.2f M/s" % (s["rays"] / s["seconds"] / 1e6))
        print("| %s | %s |" % (name, " | ".join(cells)))
    sys.stdout.flush()
    print()
    print("| scene | model | unshadowed | `--shadows` (march) | cost | `--shadows --shadow-volume` (first frame) | cost |")
    print("|---|---|---|---|---|---|---|")
    for name, scene in SCENES.items():
        mesh = "disk_out_ref" in name
        for model in ("blinn-phong", "hg"):
            t = []
            for shadows in ([], ["--shadows"]) + (() if mesh else (["--shadows", "--shadow-volume"],)):
                args = scene + ["--size", "256x256", "--shading", model] + LIGHT + shadows
                if mesh:
                    args += ["--scheme", "gauss"]
                st = run(exe, args, a.repeat)
                t.append((st["seconds"], st["first_seconds"]))
            vol = "%.3f s (%.3f s) | %.1f×" % (t[2][0], t[2][1], t[2][0] / t[0][0]) if len(t) > 2 else "grids only | "
            print("| %s | %s | %.3f s | %.3f s | %.1f× | %s |" % (name, model, t[0][0], t[1][0], t[1][0] / t[0][0], vol))
            sys.stdout.flush()


if __name__ == "__main__":
    main()

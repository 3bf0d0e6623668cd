#!/usr/bin/env python3
"""Writes a latitude-longitude environment map (PFM, z up, row 0 at the zenith)
for the pictures in the README: a blue sky over a brown ground, with an
optional checkerboard (--checks N: N x N/2 squares) that shows how refraction
bends the paths leaving the volume. Standard library only.

  scripts/make-sky.py OUT.pfm [--size 256x128] [--checks 16] [--sun]
"""
import argparse
import math
import struct


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--size", default="256x128")
    ap.add_argument("--checks", type=int, default=0, help="checkerboard squares around the horizon (0: none)")
    ap.add_argument("--sun", action="store_true", help="a small bright sun at 40 degrees elevation")
    a = ap.parse_args()
    w, h = (int(v) for v in a.size.lower().split("x"))
    if w < 4 or h < 2:
        ap.error("size must be at least 4x2")
    rows = []
    for y in range(h):
        theta = (y + 0.5) * math.pi / h  # from +z
        row = []
        for x in range(w):
            phi = (x + 0.5) * 2 * math.pi / w
            z = math.cos(theta)
            if z >= 0:
                c = (0.35 + 0.35 * z, 0.5 + 0.3 * z, 0.9)  # sky, deeper towards the zenith
            else:
                c = (0.35, 0.25, 0.15)  # ground
            if a.checks > 0:
                cx = int(phi / (2 * math.pi) * a.checks)
                cy = int(theta / math.pi * a.checks / 2)
                if (cx + cy) % 2:
                    c = tuple(0.25 * v for v in c)
            if a.sun:
                d = (math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), z)
                s = (math.cos(math.radians(40)), 0.0, math.sin(math.radians(40)))
                if sum(p * q for p, q in zip(d, s)) > math.cos(math.radians(4)):
                    c = (20.0, 19.0, 17.0)
            row.append(c)
        rows.append(row)
    with open(a.out, "wb") as f:
        f.write(b"PF\n%d %d\n-1.0\n" % (w, h))
        # PFM rows run bottom to top.
        for row in reversed(rows):
            for c in row:
                f.write(struct.pack("<3f", *c))


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Sparse volumes written by OpenVDB's own Python module (python3-openvdb),
each beside the same field stored densely by nibabel, for optivol's sparse
medium tests (tests/render/vdb_test.cpp):

  ch2better.vdb          mricron-data's ch2better head (uint8 as float), its
                         zero voxels inactive (pyopenvdb's copyFromArray), the
                         voxels at their own indices and the NIfTI affine as
                         the grid's linear transform
  ch2better-crop.nii.gz  the same voxels over the VDB's domain (the active
                         box grown by one voxel), placed by the same affine
  ch2better-rotated.vdb  the same grid under a rotated, anisotropically
  ch2better-rotated.nii.gz  scaled placement (and its dense copy)
  ch2better-sheared.vdb  ... and under a sheared one (and its dense copy)
  tiles.vdb              a grid of tiles and leaves: an upper node's 128^3
                         tile, a lower node's 8^3 tile, leaves of a smooth
                         field beside them (OpenVDB's fill() makes the tiles)
  tiles.nii.gz           the same field dense over the domain
  roottile.vdb           one root tile: 4096^3 voxels of value 1 (a closed form)
  grids.vdb              two float grids ('smoke', 'temperature') and a Vec3
                         grid ('velocity'), for choosing grids
  truncated.vdb          ch2better.vdb cut to half its bytes

Usage: derive-vdb.py CACHE_DIR
"""
import os
import sys

import nibabel as nib
import numpy as np
import pyopenvdb as vdb

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from datagen import output_dir, rotation  # noqa: E402

cache = sys.argv[1]
path = output_dir(cache, "vdb")


def write_pair(name, dense, lo, affine, grid, dense_name=None):
    """The grid (its transform set from `affine`, index -> world) as
    name.vdb, and `dense` (the field over indices lo ..) as name.nii.gz
    (or dense_name)."""
    grid.transform = vdb.createLinearTransform(affine.T.tolist())  # OpenVDB: world = [i j k 1] M
    grid.name = "density"
    vdb.write(path(name + ".vdb"), grids=[grid])
    shift = np.eye(4)
    shift[:3, 3] = lo
    img = nib.Nifti1Image(dense.astype(np.float32), affine @ shift)
    img.set_sform(affine @ shift, code=1)
    img.set_qform(affine @ shift, code=1)
    nib.save(img, path(dense_name or name + ".nii.gz"))


# ch2better: the voxels at their own indices, the dense copy over the domain.
im = nib.load(os.path.join(cache, "ch2better.nii.gz"))
# (C order: pyopenvdb's copyFromArray reads the buffer as C-ordered; NIfTI's
# arrays come Fortran-ordered)
head = np.ascontiguousarray(np.asarray(im.dataobj), dtype=np.float32)
nz = np.argwhere(head > 0)
lo, hi = nz.min(0) - 1, nz.max(0) + 1  # the domain: the active box grown by one voxel
crop = np.zeros(tuple(hi - lo + 1), np.float32)
src_lo, src_hi = np.maximum(lo, 0), np.minimum(hi, np.array(head.shape) - 1)
crop[tuple(slice(a - l, b - l + 1) for a, b, l in zip(src_lo, src_hi, lo))] = head[
    tuple(slice(a, b + 1) for a, b in zip(src_lo, src_hi))
]


def head_grid():
    g = vdb.FloatGrid(0.0)
    g.copyFromArray(head, ijk=(0, 0, 0), tolerance=0)
    return g


write_pair("ch2better", crop, lo, im.affine, head_grid(), "ch2better-crop.nii.gz")


rot = np.eye(4)
rot[:3, :3] = rotation(2, 30) @ rotation(0, -20) @ np.diag([0.6, 0.45, 0.5])
rot[:3, 3] = [10, -20, 5]
write_pair("ch2better-rotated", crop, lo, rot, head_grid())
shear = np.array([[0.5, 0.15, 0.0, -70], [0.0, 0.5, 0.1, -100], [0.0, 0.0, 0.5, -60], [0, 0, 0, 1]])
write_pair("ch2better-sheared", crop, lo, shear, head_grid())

# Tiles and leaves. OpenVDB's fill() makes an aligned 128^3 box a tile of
# an upper node and an aligned 8^3 box a tile of a lower node; the leaves
# hold a smooth field. Index box [0, 141] x [0, 127] x [0, 127].
g = vdb.FloatGrid(0.0)
g.fill((0, 0, 0), (127, 127, 127), 2.0, True)
g.fill((128, 0, 0), (135, 7, 7), 5.0, True)
x, y, z = np.meshgrid(np.arange(12), np.arange(14), np.arange(20), indexing="ij")
field = np.ascontiguousarray(1.0 + np.sin(0.5 * x) * np.cos(0.3 * y) + 0.05 * z, dtype=np.float32)
g.copyFromArray(field, ijk=(130, 20, 5), tolerance=0)
lo_t = np.array([-1, -1, -1])
hi_t = np.array([142, 128, 128])
dense = np.zeros(tuple(hi_t - lo_t + 1), np.float32)
dense[1:129, 1:129, 1:129] = 2.0
dense[129:137, 1:9, 1:9] = 5.0
dense[131:143, 21:35, 6:26] = field
tiles_affine = np.diag([0.02, 0.025, 0.02, 1.0])
tiles_affine[:3, 3] = [-1.0, -1.5, -1.2]
write_pair("tiles", dense, lo_t, tiles_affine, g)

# A root tile: OpenVDB's fill() of an aligned 4096^3 box, voxel size 1e-3.
g = vdb.FloatGrid(0.0)
g.fill((0, 0, 0), (4095, 4095, 4095), 1.0, True)
g.transform = vdb.createLinearTransform(voxelSize=1e-3)
g.name = "density"
vdb.write(path("roottile.vdb"), grids=[g])

# Several grids.
smoke, temp, vel = vdb.FloatGrid(0.0), vdb.FloatGrid(0.0), vdb.Vec3SGrid()
smoke.copyFromArray(np.ones((4, 4, 4), np.float32), tolerance=0)
temp.copyFromArray(np.full((4, 4, 4), 300.0, np.float32), tolerance=0)
vel.copyFromArray(np.ones((4, 4, 4, 3), np.float32))
smoke.name, temp.name, vel.name = "smoke", "temperature", "velocity"
vdb.write(path("grids.vdb"), grids=[smoke, temp, vel])

data = open(path("ch2better.vdb"), "rb").read()
open(path("truncated.vdb"), "wb").write(data[: len(data) // 2])

open(path("done"), "w").write("ok\n")

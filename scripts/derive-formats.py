#!/usr/bin/python3
"""Derives test files in the other volume formats from the real volumes
fetched from Debian packages, using independent writers (VTK's MetaImage
writer, Python's gzip, hand-laid NRRD headers per the NRRD spec), so that each
of optivol's readers is checked on data it did not write itself.

Usage: derive-formats.py CACHE_DIR   (idempotent; writes only missing files)
"""
import gzip
import json
import os
import sys

import numpy as np
import vtk
from vtk.util import numpy_support

cache = sys.argv[1]


def out(name):
    return os.path.join(cache, name)


def missing(*names):
    return any(not os.path.exists(out(n)) for n in names)


def atomic_write(name, data):
    tmp = out(name) + ".part"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, out(name))


# ch2.nii.gz -> ch2.nii (uncompressed single file)
if missing("ch2.nii"):
    with gzip.open(out("ch2.nii.gz"), "rb") as f:
        atomic_write("ch2.nii", f.read())

# heart.vti -> numpy (x fastest)
r = vtk.vtkXMLImageDataReader()
r.SetFileName(out("heart.vti"))
r.Update()
img = r.GetOutput()
dims = img.GetDimensions()
spacing = img.GetSpacing()
origin = img.GetOrigin()
arr = numpy_support.vtk_to_numpy(img.GetPointData().GetScalars())

if missing("heart_vtk.mha"):
    w = vtk.vtkMetaImageWriter()
    w.SetFileName(out("heart_vtk.mha"))
    w.SetInputData(img)
    w.SetCompression(True)
    w.Write()
if missing("heart_vtk.mhd", "heart_vtk.raw"):
    w = vtk.vtkMetaImageWriter()
    w.SetFileName(out("heart_vtk.mhd"))
    w.SetRAWFileName(out("heart_vtk.raw"))
    w.SetInputData(img)
    w.SetCompression(False)
    w.Write()

nrrd_type = {np.dtype("uint8"): "uint8", np.dtype("int16"): "int16", np.dtype("uint16"): "uint16",
             np.dtype("float32"): "float", np.dtype("float64"): "double"}[arr.dtype]


def nrrd_header(encoding, endian, extra=""):
    return ("NRRD0004\n# derived from mayavi2's heart.vti\n"
            f"type: {nrrd_type}\ndimension: 3\nsizes: {dims[0]} {dims[1]} {dims[2]}\n"
            f"space dimension: 3\nspace directions: ({spacing[0]},0,0) (0,{spacing[1]},0) (0,0,{spacing[2]})\n"
            f"space origin: ({origin[0]},{origin[1]},{origin[2]})\nkinds: domain domain domain\n"
            f"endian: {endian}\nencoding: {encoding}\n{extra}")


if missing("heart_raw.nrrd"):
    atomic_write("heart_raw.nrrd", (nrrd_header("raw", "little") + "\n").encode() + arr.astype("<" + arr.dtype.str[1:]).tobytes())
if missing("heart_gzip.nrrd"):
    atomic_write("heart_gzip.nrrd", (nrrd_header("gzip", "big") + "\n").encode()
                 + gzip.compress(arr.astype(">" + arr.dtype.str[1:]).tobytes()))
if missing("heart_detached.nhdr", "heart_detached.raw.gz"):
    atomic_write("heart_detached.raw.gz", gzip.compress(arr.tobytes()))
    atomic_write("heart_detached.nhdr", nrrd_header("gzip", "little", "data file: heart_detached.raw.gz\n").encode())
if missing("heart_sidecar.json", "heart_sidecar.raw"):
    atomic_write("heart_sidecar.raw", arr.astype(">" + arr.dtype.str[1:]).tobytes())
    atomic_write("heart_sidecar.json", json.dumps({
        "file": "heart_sidecar.raw", "dims": list(dims), "spacing": list(spacing), "origin": list(origin),
        "dtype": {"float": "float32", "double": "float64"}.get(nrrd_type, nrrd_type), "endian": "big"}).encode())
# The reference values every reader must reproduce: dims, spacing, origin, and
# the samples as float64 (x fastest).
if missing("heart_reference.npy"):
    np.save(out("heart_reference.npy"), arr.astype(np.float64))
    atomic_write("heart_reference.json", json.dumps({"dims": list(dims), "spacing": list(spacing),
                                                     "origin": list(origin), "dtype": str(arr.dtype),
                                                     "sum": float(arr.astype(np.float64).sum()),
                                                     "min": float(arr.min()), "max": float(arr.max())}).encode())

# ch2.nii: reference dims, pixdim, origin (sform offsets) and the sum of the
# uint8 samples, read straight from the NIfTI-1 header layout with struct.
if missing("ch2_reference.json"):
    import struct
    with open(out("ch2.nii"), "rb") as f:
        raw = f.read()
    dim = struct.unpack_from("<8h", raw, 40)
    pixdim = struct.unpack_from("<8f", raw, 76)
    datatype = struct.unpack_from("<h", raw, 70)[0]
    vox = int(struct.unpack_from("<f", raw, 108)[0])
    srow = [struct.unpack_from("<4f", raw, 280 + 16 * i) for i in range(3)]
    assert datatype == 2, datatype
    n = dim[1] * dim[2] * dim[3]
    samples = np.frombuffer(raw, dtype=np.uint8, count=n, offset=vox)
    atomic_write("ch2_reference.json", json.dumps({
        "dims": list(dim[1:4]), "pixdim": list(pixdim[1:4]), "origin": [srow[i][3] for i in range(3)],
        "sum": float(samples.astype(np.float64).sum())}).encode())

# Meshes: reference counts, field ranges, boundary-face counts and total volume
# of the real meshes, computed by VTK's own filters on the original cells.
def mesh_reference(grid, out_name):
    surf = vtk.vtkDataSetSurfaceFilter()
    surf.SetInputData(grid)
    surf.Update()
    polys = surf.GetOutput()
    quads = sum(1 for i in range(polys.GetNumberOfCells()) if polys.GetCell(i).GetNumberOfPoints() == 4)
    tris = sum(1 for i in range(polys.GetNumberOfCells()) if polys.GetCell(i).GetNumberOfPoints() == 3)
    sizes = vtk.vtkCellSizeFilter()
    sizes.SetInputData(grid)
    sizes.ComputeVolumeOn()
    sizes.Update()
    vol = numpy_support.vtk_to_numpy(sizes.GetOutput().GetCellData().GetArray("Volume"))
    ranges = {}
    pd = grid.GetPointData()
    for a in range(pd.GetNumberOfArrays()):
        arr = pd.GetArray(a)
        if arr is None or arr.GetName() in ("GlobalNodeId", "PedigreeNodeId"):
            continue
        name = arr.GetName() if arr.GetNumberOfComponents() == 1 else arr.GetName() + "_magnitude"
        ranges[name] = list(arr.GetRange(-1 if arr.GetNumberOfComponents() > 1 else 0))
    atomic_write(out_name, json.dumps({
        "points": grid.GetNumberOfPoints(), "cells": grid.GetNumberOfCells(),
        "boundary_triangles": 2 * quads + tris, "volume": float(np.abs(vol).sum()), "ranges": ranges}).encode())


if missing("fire_ug_reference.json"):
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(out("fire_ug.vtu"))
    r.Update()
    mesh_reference(r.GetOutput(), "fire_ug_reference.json")
if missing("disk_out_ref_reference.json"):
    r = vtk.vtkExodusIIReader()
    r.SetFileName(out("disk_out_ref.ex2"))
    r.UpdateInformation()
    r.SetAllArrayStatus(vtk.vtkExodusIIReader.NODAL, 1)
    r.Update()
    it = r.GetOutput().NewIterator()
    it.InitTraversal()
    grids = []
    while not it.IsDoneWithTraversal():
        grids.append(it.GetCurrentDataObject())
        it.GoToNextItem()
    assert len(grids) == 1, len(grids)
    mesh_reference(grids[0], "disk_out_ref_reference.json")

# fire_ug in the other mesh formats, by independent writers: meshio (Gmsh 2.2
# and 4.1, ASCII and binary, point fields as $NodeData) and VTK's legacy
# writer (ASCII and big-endian binary UNSTRUCTURED_GRID). Each is checked
# against fire_ug_reference.json.
if missing("fire_ug_v22.msh", "fire_ug_v22_binary.msh", "fire_ug_v41.msh", "fire_ug_v41_binary.msh",
           "fire_ug_ascii.vtk", "fire_ug_binary.vtk"):
    import meshio
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(out("fire_ug.vtu"))
    r.Update()
    g = r.GetOutput()
    for name, binary in (("fire_ug_ascii.vtk", False), ("fire_ug_binary.vtk", True)):
        w = vtk.vtkUnstructuredGridWriter()
        w.SetFileName(out(name) + ".part")
        w.SetInputData(g)
        if binary:
            w.SetFileTypeToBinary()
        else:
            w.SetFileTypeToASCII()
        w.Write()
        os.replace(out(name) + ".part", out(name))
    m = meshio.read(out("fire_ug.vtu"))
    m.cell_data = {}
    for name, fmt, binary in (("fire_ug_v22.msh", "gmsh22", False), ("fire_ug_v22_binary.msh", "gmsh22", True),
                              ("fire_ug_v41.msh", "gmsh", False), ("fire_ug_v41_binary.msh", "gmsh", True)):
        meshio.write(out(name) + ".part", m, file_format=fmt, binary=binary)
        os.replace(out(name) + ".part", out(name))

# hyper.dx (dxsamples): counts, data range and boundary faces, from the header
# offsets and numpy's own face counting.
if missing("hyper_reference.json"):
    import re
    raw = open(out("hyper.dx"), "rb").read()
    end = raw.index(b"\nend\n") + len(b"\nend\n")
    header = raw[:end].decode()
    objs = {}
    for m in re.finditer(r"object (\d+) class array type (\w+) rank (\d+)(?: shape (\d+))? items (\d+) (msb|lsb) ieee data (\d+)", header):
        oid, typ, rank, shape, items, order, off = m.groups()
        shape = int(shape or 1)
        dt = (">" if order == "msb" else "<") + ("f4" if typ == "float" else "i4")
        objs[oid] = np.frombuffer(raw, dtype=dt, count=int(items) * shape, offset=end + int(off)).reshape(int(items), shape)
    pos, con, data = objs["2"], objs["3"], objs["1"]
    faces = np.sort(np.concatenate([con[:, [1, 2, 3]], con[:, [0, 2, 3]], con[:, [0, 1, 3]], con[:, [0, 1, 2]]]), axis=1)
    _, counts = np.unique(faces, axis=0, return_counts=True)
    atomic_write("hyper_reference.json", json.dumps({
        "points": int(pos.shape[0]), "tets": int(con.shape[0]), "boundary_faces": int((counts == 1).sum()),
        "max_face_share": int(counts.max()), "function_range": [float(data.min()), float(data.max())]}).encode())

# irregular.dx (dxsamples): a small tetrahedral field with inline ("data
# follows") text arrays, read here by splitting the text.
if missing("irregular_reference.json"):
    import re
    text = open(out("irregular.dx")).read()
    arrays = {}
    for m in re.finditer(r"object (\d+) class array type (\w+) rank (\d+)(?: shape (\d+))? items (\d+) data follows\n",
                         text):
        oid, typ, rank, shape, items = m.groups()
        k = int(items) * int(shape or 1)
        nums = re.sub(r"#[^\n]*", "", text[m.end():]).split()[:k]
        arrays[oid] = np.array([float(x) for x in nums]).reshape(int(items), int(shape or 1))
    pos, con, data = arrays["1"], arrays["2"].astype(int), arrays["3"]
    faces = np.sort(np.concatenate([con[:, [1, 2, 3]], con[:, [0, 2, 3]], con[:, [0, 1, 3]], con[:, [0, 1, 2]]]), axis=1)
    _, counts = np.unique(faces, axis=0, return_counts=True)
    atomic_write("irregular_reference.json", json.dumps({
        "points": int(pos.shape[0]), "tets": int(con.shape[0]), "boundary_faces": int((counts == 1).sum()),
        "data_range": [float(data.min()), float(data.max())]}).encode())

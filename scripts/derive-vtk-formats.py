#!/usr/bin/python3
"""More of VTK's formats, written by VTK's own writers, h5py (VTKHDF, by its
published layout) and netCDF4 (CF conventions), for optivol's reader tests
(tests/io/vtk_formats_test.cpp):

  heart_2pieces.pvti   mayavi2's heart.vti as a partitioned image (2 pieces)
  heart_blocks.vtm     the same as a multiblock of two image blocks
  heart.vtkhdf         the same as VTKHDF image data (h5py)
  heart.nc             the same as a NetCDF-CF variable on uniform axes
  vectors.vti          a 3-component point array v = (x, y^2, x + z) and a scalar
  disk_2pieces.pvtu    disk_out_ref.ex2 merged and written in 2 pieces
  disk_blocks.vtm      the same as a multiblock of its two pieces
  disk.vtkhdf          the same as VTKHDF unstructured grid (h5py)

Usage: derive-vtk-formats.py CACHE_DIR
"""
import os
import sys

import h5py
import netCDF4
import numpy as np
import vtk
from vtk.util import numpy_support as ns

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from datagen import output_dir  # noqa: E402

cache = sys.argv[1]
path = output_dir(cache, "vtkformats")


def write(writer, data, name, pieces=None):
    """Writes `data` (a data object or an algorithm's output port) with a
    VTK writer to out/name, in `pieces` pieces where given."""
    w = writer()
    w.SetFileName(path(name))
    if isinstance(data, vtk.vtkAlgorithmOutput):
        w.SetInputConnection(data)
    else:
        w.SetInputData(data)
    if pieces:
        w.SetNumberOfPieces(pieces)
        w.SetStartPiece(0)
        w.SetEndPiece(pieces - 1)
    w.Write()


r = vtk.vtkXMLImageDataReader()
r.SetFileName(os.path.join(cache, "heart.vti"))
r.Update()
heart = r.GetOutput()
dims = heart.GetDimensions()
sp, org = heart.GetSpacing(), heart.GetOrigin()
scal = heart.GetPointData().GetScalars()
arr = ns.vtk_to_numpy(scal).reshape(dims[2], dims[1], dims[0])

write(vtk.vtkXMLPImageDataWriter, heart, "heart_2pieces.pvti", pieces=2)

mb = vtk.vtkMultiBlockDataSet()
half = dims[2] // 2
for b, (z0, z1) in enumerate(((0, half), (half, dims[2] - 1))):
    voi = vtk.vtkExtractVOI()
    voi.SetInputData(heart)
    voi.SetVOI(0, dims[0] - 1, 0, dims[1] - 1, z0, z1)
    voi.Update()
    img = vtk.vtkImageData()
    img.DeepCopy(voi.GetOutput())
    mb.SetBlock(b, img)
write(vtk.vtkXMLMultiBlockDataWriter, mb, "heart_blocks.vtm")

# VTKHDF image data (VTK's file format documentation, "VTKHDF ImageData").
with h5py.File(path("heart.vtkhdf"), "w") as f:
    g = f.create_group("VTKHDF")
    g.attrs["Version"] = np.array([1, 0], dtype="i8")
    g.attrs.create("Type", np.string_("ImageData"), dtype=h5py.string_dtype("ascii", len("ImageData")))
    g.attrs["WholeExtent"] = np.array([0, dims[0] - 1, 0, dims[1] - 1, 0, dims[2] - 1], dtype="i8")
    g.attrs["Origin"] = np.array(org, dtype="f8")
    g.attrs["Spacing"] = np.array(sp, dtype="f8")
    g.attrs["Direction"] = np.array([1, 0, 0, 0, 1, 0, 0, 0, 1], dtype="f8")
    pd = g.create_group("PointData")
    pd.attrs.create("Scalars", np.string_(scal.GetName()), dtype=h5py.string_dtype("ascii", len(scal.GetName())))
    pd.create_dataset(scal.GetName(), data=arr)

# NetCDF-CF: the samples on uniformly spaced z, y, x coordinate variables.
with netCDF4.Dataset(path("heart.nc"), "w") as f:
    f.Conventions = "CF-1.8"
    for name, n, o, s in (("z", dims[2], org[2], sp[2]), ("y", dims[1], org[1], sp[1]), ("x", dims[0], org[0], sp[0])):
        f.createDimension(name, n)
        v = f.createVariable(name, "f8", (name,))
        v[:] = o + s * np.arange(n)
        v.units = "m"
        v.axis = name.upper()
    v = f.createVariable("density", "f4", ("z", "y", "x"))
    v[:] = arr.astype(np.float32)

# A vector field and a scalar on a small image.
vi = vtk.vtkImageData()
vi.SetDimensions(6, 5, 4)
vi.SetSpacing(0.5, 0.25, 1.0)
vi.SetOrigin(-1, 0, 2)
pts = np.array([vi.GetPoint(i) for i in range(vi.GetNumberOfPoints())])
vec = np.stack([pts[:, 0], pts[:, 1] ** 2, pts[:, 0] + pts[:, 2]], axis=1).astype(np.float32)
va = ns.numpy_to_vtk(vec, deep=1)
va.SetName("v")
vi.GetPointData().AddArray(va)
sa = ns.numpy_to_vtk((pts[:, 2] * 10).astype(np.float32), deep=1)
sa.SetName("s")
vi.GetPointData().AddArray(sa)
write(vtk.vtkXMLImageDataWriter, vi, "vectors.vti")

# disk_out_ref.ex2 as one unstructured grid, then in pieces.
ex = vtk.vtkExodusIIReader()
ex.SetFileName(os.path.join(cache, "disk_out_ref.ex2"))
ex.UpdateInformation()
ex.SetAllArrayStatus(vtk.vtkExodusIIReader.NODAL, 1)
ex.Update()
app = vtk.vtkAppendFilter()
app.MergePointsOn()
it = ex.GetOutput().NewIterator()
it.InitTraversal()
while not it.IsDoneWithTraversal():
    app.AddInputData(it.GetCurrentDataObject())
    it.GoToNextItem()
app.Update()
disk = app.GetOutput()
# Pieces of an unstructured grid come from a source that honours piece
# requests (vtkExtractUnstructuredGridPiece), each with its own copy of the
# points on the faces it shares with the other.
piece = vtk.vtkExtractUnstructuredGridPiece()
piece.SetInputData(disk)
write(vtk.vtkXMLPUnstructuredGridWriter, piece.GetOutputPort(), "disk_2pieces.pvtu", pieces=2)
# Two blocks: the cells split by their first point's z.
mbd = vtk.vtkMultiBlockDataSet()
centers = vtk.vtkCellCenters()
centers.SetInputData(disk)
centers.Update()
cz = ns.vtk_to_numpy(centers.GetOutput().GetPoints().GetData())[:, 2]
zmid = float(np.median(cz))
for b, keep in enumerate((cz < zmid, cz >= zmid)):
    ids = vtk.vtkIdTypeArray()
    for c in np.nonzero(keep)[0]:
        ids.InsertNextValue(int(c))
    sel_node = vtk.vtkSelectionNode()
    sel_node.SetFieldType(vtk.vtkSelectionNode.CELL)
    sel_node.SetContentType(vtk.vtkSelectionNode.INDICES)
    sel_node.SetSelectionList(ids)
    sel = vtk.vtkSelection()
    sel.AddNode(sel_node)
    ext = vtk.vtkExtractSelection()
    ext.SetInputData(0, disk)
    ext.SetInputData(1, sel)
    ext.Update()
    ug = vtk.vtkUnstructuredGrid()
    ug.DeepCopy(ext.GetOutput())
    mbd.SetBlock(b, ug)
write(vtk.vtkXMLMultiBlockDataWriter, mbd, "disk_blocks.vtm")

# VTKHDF unstructured grid (VTK's file format documentation, "VTKHDF
# UnstructuredGrid"): one piece.
pts = ns.vtk_to_numpy(disk.GetPoints().GetData()).astype("f8")
conn = ns.vtk_to_numpy(disk.GetCells().GetConnectivityArray()).astype("i8")
offs = ns.vtk_to_numpy(disk.GetCells().GetOffsetsArray()).astype("i8")
types = ns.vtk_to_numpy(disk.GetCellTypesArray()).astype("u1")
with h5py.File(path("disk.vtkhdf"), "w") as f:
    g = f.create_group("VTKHDF")
    g.attrs["Version"] = np.array([1, 0], dtype="i8")
    g.attrs.create("Type", np.string_("UnstructuredGrid"), dtype=h5py.string_dtype("ascii", len("UnstructuredGrid")))
    g.create_dataset("NumberOfPoints", data=np.array([len(pts)], dtype="i8"))
    g.create_dataset("NumberOfCells", data=np.array([len(types)], dtype="i8"))
    g.create_dataset("NumberOfConnectivityIds", data=np.array([len(conn)], dtype="i8"))
    g.create_dataset("Points", data=pts)
    g.create_dataset("Connectivity", data=conn)
    g.create_dataset("Offsets", data=offs)
    g.create_dataset("Types", data=types)
    pd = g.create_group("PointData")
    for a in range(disk.GetPointData().GetNumberOfArrays()):
        name = disk.GetPointData().GetArrayName(a)
        if name in ("Temp", "V"):
            pd.create_dataset(name, data=ns.vtk_to_numpy(disk.GetPointData().GetArray(a)))

open(path("done"), "w").close()

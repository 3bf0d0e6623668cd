#!/usr/bin/python3
"""Files that VTK reads without complaint but that optivol cannot render,
written by VTK's own writers, for tests/io/vtk_formats_test.cpp
(VtkFormats.WhatVtkReturnsIsCheckedBeforeUse): what optivol does with what
VTK returns (docs/reliability.md).

  no_scalars.vti    image data with no point arrays
  flat.vti          8 x 8 x 1 image data (one sample along z)
  vectors_only.vti  its only point array has 3 components
  nan_scalars.vti   a point scalar that is NaN
  empty.vtu         an unstructured grid with no points and no cells
  surface_only.vtu  triangles only (no volume cells), with a point field
  no_fields.vtu     one tetrahedron and no arrays
  nan_point.vtu     one tetrahedron with a NaN coordinate
  nan_field.vtu     one tetrahedron whose point field holds a NaN
  six_components.vtu a point field of 6 components (a symmetric tensor)

Usage: derive-vtk-bad.py CACHE_DIR
"""
import os
import sys

import numpy as np
import vtk
from vtk.util import numpy_support as ns

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from datagen import output_dir  # noqa: E402

path = output_dir(sys.argv[1], "vtkbad")


def write(writer_class, data, name):
    w = writer_class()
    w.SetFileName(path(name))
    w.SetInputData(data)
    if not w.Write():
        sys.exit("derive-vtk-bad: VTK could not write " + name)


def image(dims, arrays):
    img = vtk.vtkImageData()
    img.SetDimensions(*dims)
    img.SetSpacing(1.0, 1.0, 1.0)
    for k, (name, values) in enumerate(arrays):
        a = ns.numpy_to_vtk(np.ascontiguousarray(values, dtype=np.float32), deep=True)
        a.SetName(name)
        if k == 0:
            img.GetPointData().SetScalars(a)
        else:
            img.GetPointData().AddArray(a)
    return img


n = 4 * 4 * 4
write(vtk.vtkXMLImageDataWriter, image((4, 4, 4), []), "no_scalars.vti")
write(vtk.vtkXMLImageDataWriter, image((8, 8, 1), [("f", np.arange(64))]), "flat.vti")
write(vtk.vtkXMLImageDataWriter, image((4, 4, 4), [("v", np.arange(3 * n).reshape(n, 3))]), "vectors_only.vti")
nan = np.arange(n, dtype=np.float32)
nan[21] = np.nan
write(vtk.vtkXMLImageDataWriter, image((4, 4, 4), [("f", nan)]), "nan_scalars.vti")


def grid(points, cells, arrays):
    g = vtk.vtkUnstructuredGrid()
    p = vtk.vtkPoints()
    for q in points:
        p.InsertNextPoint(*q)
    g.SetPoints(p)
    for cell_type, ids in cells:
        g.InsertNextCell(cell_type, len(ids), ids)
    for name, values in arrays:
        a = ns.numpy_to_vtk(np.ascontiguousarray(values, dtype=np.float32), deep=True)
        a.SetName(name)
        g.GetPointData().AddArray(a)
    return g


tet = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
write(vtk.vtkXMLUnstructuredGridWriter, grid([], [], []), "empty.vtu")
write(vtk.vtkXMLUnstructuredGridWriter,
      grid(tet, [(vtk.VTK_TRIANGLE, [0, 1, 2]), (vtk.VTK_TRIANGLE, [0, 1, 3])], [("f", [0, 1, 2, 3])]),
      "surface_only.vtu")
write(vtk.vtkXMLUnstructuredGridWriter, grid(tet, [(vtk.VTK_TETRA, [0, 1, 2, 3])], []), "no_fields.vtu")
write(vtk.vtkXMLUnstructuredGridWriter,
      grid([(0, 0, 0), (1, 0, 0), (0, float("nan"), 0), (0, 0, 1)], [(vtk.VTK_TETRA, [0, 1, 2, 3])],
           [("f", [0, 1, 2, 3])]), "nan_point.vtu")
write(vtk.vtkXMLUnstructuredGridWriter,
      grid(tet, [(vtk.VTK_TETRA, [0, 1, 2, 3])], [("f", [0, 1, float("nan"), 3])]), "nan_field.vtu")
write(vtk.vtkXMLUnstructuredGridWriter,
      grid(tet, [(vtk.VTK_TETRA, [0, 1, 2, 3])], [("t", np.arange(24).reshape(4, 6))]), "six_components.vtu")

open(path("done"), "w").close()

#!/usr/bin/python3
"""Volumes with known placements, written by independent software, and the
placements that software gives them, for optivol's orientation tests
(tests/io/orientation_test.cpp):

  nibabel  NIfTI-1 and NIfTI-2 files: mricron-data's templates as shipped,
           and files nibabel writes with a rotated qform, a qform with
           qfac = -1, a sheared sform, no codes at all (nibabel's base
           affine), metre and micrometre units, NIfTI-2 copies of ch2
           (.nii.gz and an .hdr/.img pair), and ch2 reoriented to another
           index order (as_reoriented). The reference is nibabel's own
           get_best_affine and aff2axcodes.
  teem     NRRD files written by `teem-unu make` with rotated and flipped
           space directions in LPS, RAS and LAS space, and ch2's samples in
           LPS; the reference is what was given to unu.
  VTK      .vti image data with a direction matrix and an extent that does
           not start at 0, written by vtkXMLImageDataWriter; the reference
           is vtkImageData.TransformIndexToPhysicalPoint of the corners.

Writes CACHE/orientation/ and CACHE/orientation/reference.json.
Usage: derive-orientation.py CACHE_DIR TEMPLATES_DIR
"""
import json
import os
import subprocess
import sys
import tempfile

import nibabel as nib
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from datagen import rotation  # noqa: E402
from nibabel.orientations import aff2axcodes, axcodes2ornt, io_orientation, ornt_transform

cache, templates = sys.argv[1], sys.argv[2]
out_dir = os.path.join(cache, "orientation")
os.makedirs(out_dir, exist_ok=True)
ref_path = os.path.join(out_dir, "reference.json")
if os.path.exists(ref_path):
    sys.exit(0)
entries = []


def path(name):
    return os.path.join(out_dir, name)


def nifti_entry(name, fname, note):
    img = nib.load(fname)
    hdr = img.header
    unit = hdr.get_xyzt_units()[0]
    scale = {"meter": 1000.0, "mm": 1.0, "micron": 1e-3, "unknown": 1.0}[unit]
    entries.append({
        "file": os.path.relpath(fname, cache), "name": name, "by": "nibabel " + nib.__version__, "note": note,
        "affine": (hdr.get_best_affine()[:3]).tolist(), "unit_scale": scale, "frame": "RAS",
        "axcodes": "".join(aff2axcodes(hdr.get_best_affine())), "shape": list(img.shape[:3]),
        "sum": float(np.asarray(img.dataobj, dtype=np.float64).sum()),
    })


def affine(M, t):
    A = np.eye(4)
    A[:3, :3] = M
    A[:3, 3] = t
    return A


# mricron-data's templates, as shipped.
for f in sorted(os.listdir(templates)):
    if f.endswith(".nii.gz"):
        nifti_entry(f[:-7], os.path.join(templates, f), "mricron-data template as shipped")
for f in ("ch2.nii.gz", "ch2better.nii.gz"):
    nifti_entry(f[:-7], os.path.join(cache, f), "mricron-data template as shipped")

rng = np.random.default_rng(7)
small = rng.random((7, 6, 5)).astype(np.float32)
R = rotation(2, 30) @ rotation(0, 20)

# A rotated qform (qform code 1, no sform).
img = nib.Nifti1Image(small, None)
img.set_qform(affine(R @ np.diag([1.5, 2.0, 2.5]), [10, -20, 30]), code=1)
img.set_sform(None, code=0)
nib.save(img, path("qform_rotated.nii.gz"))
nifti_entry("qform_rotated", path("qform_rotated.nii.gz"), "qform only: a rotation, anisotropic pixdim")

# A qform with a reflection: nibabel stores qfac = -1.
img = nib.Nifti1Image(small, None)
img.set_qform(affine(R @ np.diag([1.0, 1.25, -0.75]), [-5, 6, -7]), code=2)
img.set_sform(None, code=0)
nib.save(img, path("qform_qfac.nii"))
assert img.header["pixdim"][0] == -1
nifti_entry("qform_qfac", path("qform_qfac.nii"), "qform with qfac = -1")

# A sheared sform (tilted gantry), with a different qform that must lose.
shear = np.array([[0.9, 0.0, 0.0], [0.0, 0.9, 0.3], [0.0, 0.0, 1.2]])
img = nib.Nifti1Image(small, None)
img.set_sform(affine(shear, [1, 2, 3]), code=1)
img.set_qform(affine(np.diag([2.0, 2.0, 2.0]), [0, 0, 0]), code=1)
nib.save(img, path("sform_shear.nii.gz"))
nifti_entry("sform_shear", path("sform_shear.nii.gz"), "sheared sform beside a qform")

# No codes at all: nibabel's base affine (x flipped, centred).
img = nib.Nifti1Image(small, None)
img.header.set_zooms((1.5, 2.0, 2.5))
img.set_qform(None, code=0)
img.set_sform(None, code=0)
nib.save(img, path("no_codes.nii"))
nifti_entry("no_codes", path("no_codes.nii"), "qform_code = sform_code = 0")

# Units: metres and micrometres.
for unit, name in (("meter", "units_m"), ("micron", "units_um")):
    img = nib.Nifti1Image(small, affine(np.diag([0.002, 0.003, 0.004]) * (1 if unit == "meter" else 1e6), [0.1, 0.2, 0.3]))
    img.header.set_xyzt_units(xyz=unit)
    nib.save(img, path(name + ".nii"))
    nifti_entry(name, path(name + ".nii"), "xyzt_units " + unit)

# NIfTI-2 copies of ch2 (single gzipped file) and of AICHAmc (a .hdr/.img pair).
ch2 = nib.load(os.path.join(cache, "ch2.nii.gz"))
n2 = nib.Nifti2Image(np.asarray(ch2.dataobj), ch2.affine, ch2.header)
nib.save(n2, path("ch2_nifti2.nii.gz"))
nifti_entry("ch2_nifti2", path("ch2_nifti2.nii.gz"), "NIfTI-2 copy of ch2.nii.gz")
aicha = nib.load(os.path.join(templates, "AICHAmc.nii.gz"))
pair = nib.Nifti2Pair(np.asarray(aicha.dataobj), aicha.affine, aicha.header)
nib.save(pair, path("aicha_nifti2.hdr"))
nifti_entry("aicha_nifti2", path("aicha_nifti2.hdr"), "NIfTI-2 .hdr/.img copy of AICHAmc.nii.gz")

# ch2 in another index order: reoriented to P, I, L axes (data permuted and
# flipped, the affine to match): the same anatomy.
target = axcodes2ornt(("P", "I", "L"))
ch2_pil = ch2.as_reoriented(ornt_transform(io_orientation(ch2.affine), target))
nib.save(ch2_pil, path("ch2_pil.nii.gz"))
nifti_entry("ch2_pil", path("ch2_pil.nii.gz"), "ch2 reoriented to PIL by nibabel (same anatomy)")


# NRRD files written by teem's unu.
def unu_make(name, data, space, dirs, origin, encoding="raw"):
    with tempfile.NamedTemporaryFile(suffix=".raw", delete=False) as f:
        f.write(np.ascontiguousarray(data.transpose(2, 1, 0)).tobytes())  # x fastest
        raw = f.name
    dirs_s = " ".join("(" + ",".join(repr(float(c)) for c in v) + ")" for v in dirs)
    origin_s = "(" + ",".join(repr(float(c)) for c in origin) + ")"
    kind = {np.dtype("uint8"): "uchar", np.dtype("float32"): "float"}[data.dtype]
    subprocess.run(["teem-unu", "make", "-i", raw, "-t", kind, "-s", *map(str, data.shape), "-spc", space,
                    "-dirs", dirs_s, "-orig", origin_s, "-e", encoding, "-o", path(name)], check=True)
    os.unlink(raw)
    # The reference: the affine given to unu (columns = space directions), in
    # that space; the test converts LPS and LAS to RAS.
    M = np.array(dirs, dtype=np.float64).T
    entries.append({"file": os.path.relpath(path(name), cache), "name": name[:-5], "by": "teem-unu make",
                    "note": "space " + space, "affine": affine(M, origin)[:3].tolist(), "unit_scale": 1.0,
                    "frame": space, "shape": list(data.shape), "sum": float(data.astype(np.float64).sum())})


Rn = rotation(1, 25) @ rotation(2, -40)
unu_make("nrrd_lps_rotated.nrrd", small, "LPS", (Rn @ np.diag([0.8, 1.1, -1.3])).T, [12.5, -3.0, 40.0])
unu_make("nrrd_ras_flipped.nrrd", small, "RAS", [[-1.5, 0, 0], [0, 0, 2.0], [0, -2.5, 0]], [1.0, 2.0, 3.0], "gzip")
unu_make("nrrd_las.nrrd", small, "LAS", [[0.7, 0, 0], [0, 0.9, 0], [0, 0, 1.1]], [-4.0, 5.0, -6.0])
# ch2's samples in LPS coordinates: x and y negated, the same anatomy.
ch2_data = np.asarray(ch2.dataobj).astype(np.uint8)
A = ch2.affine
unu_make("ch2_lps.nrrd", ch2_data, "LPS", (np.diag([-1, -1, 1]) @ A[:3, :3]).T, np.diag([-1, -1, 1]) @ A[:3, 3], "gzip")

# VTK image data with a direction matrix.
import vtk  # noqa: E402
from vtk.util import numpy_support as ns  # noqa: E402

im = vtk.vtkImageData()
im.SetExtent(2, 8, -1, 4, 3, 7)
im.SetSpacing(0.5, 1.5, 2.0)
im.SetOrigin(1.0, -2.0, 3.0)
Dv = rotation(0, 35) @ np.diag([1, -1, 1])
im.SetDirectionMatrix(*Dv.flatten().tolist())
vals = rng.random(7 * 6 * 5).astype(np.float32)
arr = ns.numpy_to_vtk(vals, deep=1)
arr.SetName("f")
im.GetPointData().SetScalars(arr)
w = vtk.vtkXMLImageDataWriter()
w.SetFileName(path("direction.vti"))
w.SetInputData(im)
w.Write()
corners = []
for c in range(8):
    ijk = [(2, 8)[c & 1], (-1, 4)[(c >> 1) & 1], (3, 7)[(c >> 2) & 1]]
    p = [0.0, 0.0, 0.0]
    im.TransformIndexToPhysicalPoint(*ijk, p)
    corners.append(p)
# The affine from optivol's index 0 (the extent's first sample): VTK's map of
# the first corner and of unit steps along each axis.
p0 = np.array(corners[0])
cols = [np.array(corners[1]) - p0, np.array(corners[2]) - p0, np.array(corners[4]) - p0]
steps = [6, 5, 4]
M = np.stack([cols[a] / steps[a] for a in range(3)], axis=1)
entries.append({"file": os.path.relpath(path("direction.vti"), cache), "name": "direction_vti",
                "by": "VTK " + vtk.vtkVersion.GetVTKVersion(), "note": "vtkImageData direction matrix, extent from 2, -1, 3",
                "affine": affine(M, p0)[:3].tolist(), "corners": corners, "unit_scale": 1.0, "frame": "none",
                "shape": [7, 6, 5], "sum": float(vals.astype(np.float64).sum())})

with open(ref_path + ".part", "w") as f:
    json.dump({"entries": entries}, f, indent=1)
os.replace(ref_path + ".part", ref_path)

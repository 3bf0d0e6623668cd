#!/usr/bin/python3
"""DICOM series written by independent software, for optivol's DICOM reader
tests (tests/io/dicom_test.cpp):

  ch2_mr/        vtk-dicom's niftitodicom of mricron-data's ch2.nii.gz (an MR
                 series in LPS, its rows and columns reordered as radiologists
                 view them); the reference is the NIfTI file itself.
  mixed/         two series in one folder, written by pydicom: an oblique,
                 tilted-gantry CT (int16, RescaleIntercept -1024, slices under
                 shuffled file names and instance numbers) and a small MR.
  ct_jpegls/, ct_rle/, ct_jpeg_lossless/: the CT re-encoded by DCMTK
                 (dcmcjpls, dcmcrle, dcmcjpeg) in lossless syntaxes;
  ct_j2k/        the same by GDCM's gdcmconv (JPEG 2000 lossless);
  ct_implicit/, ct_big_endian/, ct_deflated/: the CT rewritten by DCMTK's
                 dcmconv in implicit VR little endian, explicit VR big endian
                 and deflated explicit VR little endian (the byte orders and
                 the zlib stream optivol's framing check walks);
  enhanced_ct.dcm an Enhanced CT multi-frame file with the CT's geometry in
                 its functional groups, frames in reverse order (pydicom);
  rescale_varies/ a series whose slices have different RescaleSlope;
  uneven/        a series with one slice missing (non-uniform spacing).

The reference (reference.json): the writer's own geometry (LPS), dims, series
UIDs and the sum of the values (slope * stored + intercept).
Usage: derive-dicom.py CACHE_DIR
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from datagen import rotation  # noqa: E402
import pydicom
from pydicom.dataset import Dataset, FileDataset, FileMetaDataset
from pydicom.sequence import Sequence
from pydicom.uid import ExplicitVRLittleEndian, generate_uid

cache = sys.argv[1]
out = os.path.join(cache, "dicom")
ref_path = os.path.join(out, "reference.json")
if os.path.exists(ref_path):
    sys.exit(0)
shutil.rmtree(out, ignore_errors=True)
os.makedirs(out)
rng = np.random.default_rng(11)
refs = {}

CT_STORAGE = "1.2.840.10008.5.1.4.1.1.2"
MR_STORAGE = "1.2.840.10008.5.1.4.1.1.4"
ENHANCED_CT = "1.2.840.10008.5.1.4.1.1.2.1"


def dataset(sop_class, path):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = sop_class
    meta.MediaStorageSOPInstanceUID = generate_uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = FileDataset(path, {}, file_meta=meta, preamble=b"\0" * 128)
    ds.is_little_endian = True
    ds.is_implicit_VR = False
    ds.SOPClassUID = sop_class
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.PatientName = "optivol^test"
    ds.PatientID = "optivol"
    ds.StudyInstanceUID = study
    return ds


def pixels(ds, plane, signed):
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.Rows, ds.Columns = plane.shape
    ds.BitsAllocated = 16
    ds.BitsStored = 16
    ds.HighBit = 15
    ds.PixelRepresentation = 1 if signed else 0
    ds.PixelData = plane.astype("<i2" if signed else "<u2").tobytes()


def write_series(folder, name, volume, row, col, spacing, positions, modality, slopes, intercept, signed,
                 uid=None, order=None):
    """volume[k][r][c]; positions[k] the ImagePositionPatient of slice k."""
    os.makedirs(folder, exist_ok=True)
    uid = uid or generate_uid()
    n = volume.shape[0]
    order = list(range(n)) if order is None else order
    names = rng.permutation(1000)[:n]
    for k in range(n):
        path = os.path.join(folder, f"{name}_{names[k]:03d}.dcm")
        ds = dataset(CT_STORAGE if modality == "CT" else MR_STORAGE, path)
        ds.Modality = modality
        ds.SeriesInstanceUID = uid
        ds.SeriesDescription = name
        ds.InstanceNumber = int(order[k]) + 1
        ds.ImageOrientationPatient = [f"{v:.10g}" for v in list(row) + list(col)]
        ds.ImagePositionPatient = [f"{v:.10g}" for v in positions[k]]
        ds.PixelSpacing = [f"{spacing[0]:.10g}", f"{spacing[1]:.10g}"]
        ds.SliceThickness = "9.9"  # wrong on purpose: the spacing comes from the positions
        ds.RescaleSlope = f"{slopes[k]:.10g}"
        ds.RescaleIntercept = f"{intercept:.10g}"
        pixels(ds, volume[k], signed)
        ds.save_as(path, write_like_original=False)
    return uid


def reference(name, folder, uid, volume, row, col, spacing, p0, step, slopes, intercept, kind="series"):
    M = np.stack([np.array(row) * spacing[1], np.array(col) * spacing[0], np.array(step)], axis=1)
    values = sum(float((volume[k].astype(np.float64) * slopes[k] + intercept).sum()) for k in range(volume.shape[0]))
    refs[name] = {"path": os.path.relpath(folder, cache), "series": uid, "kind": kind,
                  "dims": [volume.shape[2], volume.shape[1], volume.shape[0]],
                  "affine_lps": [list(M[r]) + [float(p0[r])] for r in range(3)], "sum": values,
                  "slope": float(slopes[0]), "intercept": float(intercept),
                  "varying_rescale": bool(len(set(slopes)) > 1)}


study = generate_uid()

# The oblique, tilted-gantry CT: 24 columns, 20 rows, 12 slices.
nx, ny, nz = 24, 20, 12
z, y, x = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
ct = (1024 + 400 * np.sin(x / 4.0) * np.cos(y / 5.0) + 30 * z + rng.integers(-20, 20, (nz, ny, nx))).astype(np.int16)
R = rotation(2, 25) @ rotation(0, -15)
row, col = R[:, 0], R[:, 1]
normal = np.cross(row, col)
gap, tilt = 2.5, np.tan(np.radians(12))
p0 = np.array([-40.0, 30.0, -120.0])
step = gap * normal + gap * tilt * col  # the gantry tilt moves each slice along the column direction
positions = [p0 + k * step for k in range(nz)]
mixed = os.path.join(out, "mixed")
ct_uid = write_series(mixed, "ct", ct, row, col, (0.8, 0.7), positions, "CT", [1.0] * nz, -1024, True,
                      order=list(rng.permutation(nz)))
reference("ct", mixed, ct_uid, ct, row, col, (0.8, 0.7), p0, step, [1.0] * nz, -1024)
mr = rng.integers(0, 4000, (5, 16, 18)).astype(np.uint16)
mr_pos = [np.array([0.0, 0.0, 3.0 * k]) for k in range(5)]
mr_uid = write_series(mixed, "mr", mr, [1, 0, 0], [0, 1, 0], (1.5, 1.25), mr_pos, "MR", [1.0] * 5, 0, False)
reference("mr", mixed, mr_uid, mr, [1, 0, 0], [0, 1, 0], (1.5, 1.25), mr_pos[0], [0, 0, 3.0], [1.0] * 5, 0)

# The CT alone, then re-encoded by DCMTK and GDCM (lossless).
ct_only = os.path.join(out, "ct")
os.makedirs(ct_only)
for f in sorted(os.listdir(mixed)):
    if f.startswith("ct_"):
        shutil.copy(os.path.join(mixed, f), ct_only)
for name, cmd in (("ct_jpegls", ["dcmcjpls", "--encode-lossless"]), ("ct_rle", ["dcmcrle"]),
                  ("ct_jpeg_lossless", ["dcmcjpeg", "--encode-lossless-sv1"]), ("ct_j2k", ["gdcmconv", "--j2k"]),
                  ("ct_implicit", ["dcmconv", "+ti"]), ("ct_big_endian", ["dcmconv", "+tb"]),
                  ("ct_deflated", ["dcmconv", "+td"])):
    d = os.path.join(out, name)
    os.makedirs(d)
    for f in sorted(os.listdir(ct_only)):
        subprocess.run(cmd + [os.path.join(ct_only, f), os.path.join(d, f)], check=True,
                       stdout=subprocess.DEVNULL)
    syntax = pydicom.dcmread(os.path.join(d, sorted(os.listdir(d))[0])).file_meta.TransferSyntaxUID
    reference(name, d, ct_uid, ct, row, col, (0.8, 0.7), p0, step, [1.0] * nz, -1024)
    refs[name]["transfer_syntax"] = str(syntax)
    assert syntax != ExplicitVRLittleEndian, name

# Enhanced CT: one multi-frame file, frames in reverse order.
path = os.path.join(out, "enhanced_ct.dcm")
ds = dataset(ENHANCED_CT, path)
ds.Modality = "CT"
ds.SeriesInstanceUID = generate_uid()
ds.NumberOfFrames = nz
shared = Dataset()
po = Dataset()
po.ImageOrientationPatient = [f"{v:.10g}" for v in list(row) + list(col)]
shared.PlaneOrientationSequence = Sequence([po])
pm = Dataset()
pm.PixelSpacing = ["0.8", "0.7"]
pm.SliceThickness = "2.5"
shared.PixelMeasuresSequence = Sequence([pm])
vt = Dataset()
vt.RescaleSlope = "1"
vt.RescaleIntercept = "-1024"
vt.RescaleType = "HU"
shared.PixelValueTransformationSequence = Sequence([vt])
ds.SharedFunctionalGroupsSequence = Sequence([shared])
frames = []
for f in range(nz):
    k = nz - 1 - f
    item = Dataset()
    pp = Dataset()
    pp.ImagePositionPatient = [f"{v:.10g}" for v in positions[k]]
    item.PlanePositionSequence = Sequence([pp])
    frames.append(item)
ds.PerFrameFunctionalGroupsSequence = Sequence(frames)
pixels(ds, ct[0], True)
ds.PixelData = np.ascontiguousarray(ct[::-1]).astype("<i2").tobytes()
ds.save_as(path, write_like_original=False)
reference("enhanced_ct", path, ds.SeriesInstanceUID, ct, row, col, (0.8, 0.7), p0, step, [1.0] * nz, -1024,
          kind="multiframe")

# Slices with different rescale slopes (the reader then stores values).
small = rng.integers(0, 1000, (4, 6, 7)).astype(np.uint16)
slopes = [1.0, 2.0, 0.5, 1.5]
sp = [np.array([10.0, 20.0, 30.0 + 2.0 * k]) for k in range(4)]
d = os.path.join(out, "rescale_varies")
uid = write_series(d, "pet", small, [1, 0, 0], [0, 1, 0], (2.0, 2.0), sp, "MR", slopes, 5.0, False)
reference("rescale_varies", d, uid, small, [1, 0, 0], [0, 1, 0], (2.0, 2.0), sp[0], [0, 0, 2.0], slopes, 5.0)

# One slice missing: positions 0, 2, 4, 8 mm.
d = os.path.join(out, "uneven")
up = [np.array([0.0, 0.0, z]) for z in (0.0, 2.0, 4.0, 8.0)]
write_series(d, "uneven", small, [1, 0, 0], [0, 1, 0], (1.0, 1.0), up, "MR", [1.0] * 4, 0, False)

# niftitodicom of ch2.nii.gz.
subprocess.run(["niftitodicom", "-s", "-o", os.path.join(out, "ch2_mr"), "--modality", "MR",
                os.path.join(cache, "ch2.nii.gz")], check=True)
refs["ch2_mr"] = {"path": "dicom/ch2_mr", "kind": "nifti", "nifti": "ch2.nii.gz"}

with open(ref_path + ".part", "w") as f:
    json.dump(refs, f, indent=1)
os.replace(ref_path + ".part", ref_path)

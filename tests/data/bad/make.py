#!/usr/bin/env python3
"""Writes the catalogue of bad inputs (issue 15, part 3) into this folder:
each a malformed file (or a malformed flag) and, in catalogue.json, the CLI
arguments that read it and a phrase its error must contain. Run once by a
developer (the files are committed; python3's standard library only):

  python3 tests/data/bad/make.py

Cli.BadInputCatalogue runs optivol on every entry: exit 1, one line naming the
file (or flag) and the problem, no output file. docs/reliability.md lists them."""
import json
import os
import struct

here = os.path.dirname(os.path.abspath(__file__))
entries = []
TF = "--tf '{\"points\": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}'"


def put(name, data):
    with open(os.path.join(here, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def entry(name, what, says, args=None, names=None):
    """args: the CLI arguments ({dir}: this folder); default a render of the volume `name`."""
    entries.append({"name": name, "what": what, "says": says,
                    "args": args or ("render --volume {dir}/" + name + " " + TF + " --size 8x8"),
                    "names": name if names is None else names})


def sidecar(name, obj, what, says, raw=None, rawname=None):
    put(name, json.dumps(obj) if not isinstance(obj, str) else obj)
    if raw is not None:
        put(rawname or name.replace(".json", ".raw"), raw)
    entry(name, what, says)


u8 = bytes(range(64))
# --- raw + JSON sidecar
sidecar("raw_truncated.json", {"file": "raw_truncated.raw", "dims": [8, 8, 8], "dtype": "uint8"},
        "512 samples promised, 64 bytes given", "holds only 64 bytes", u8)
sidecar("raw_negative_dims.json", {"file": "raw_ok.raw", "dims": [4, -4, 4], "dtype": "uint8"},
        "a negative dimension", "dims", u8, "raw_ok.raw")
sidecar("raw_overflow_dims.json", {"file": "raw_ok.raw", "dims": [2147483647, 2147483647, 2147483647],
                                   "dtype": "float32"}, "dims whose product overflows", "overflow")
sidecar("raw_huge_dims.json", {"file": "raw_ok.raw", "dims": [100000, 100000, 1000], "dtype": "uint8"},
        "10^13 samples: more than the machine holds", "memory limit")
sidecar("raw_flat_dims.json", {"file": "raw_ok.raw", "dims": [64, 1, 1], "dtype": "uint8"},
        "one sample along y", "at least 2 samples")
sidecar("raw_zero_spacing.json", {"file": "raw_ok.raw", "dims": [4, 4, 4], "dtype": "uint8", "spacing": [1, 0, 1]},
        "zero spacing", "spacing")
sidecar("raw_negative_spacing.json", {"file": "raw_ok.raw", "dims": [4, 4, 4], "dtype": "uint8",
                                      "spacing": [1, 1, -2]}, "negative spacing", "spacing")
sidecar("raw_unknown_dtype.json", {"file": "raw_ok.raw", "dims": [4, 4, 4], "dtype": "complex64"},
        "an unknown sample type", "complex64")
sidecar("raw_missing_file_key.json", {"dims": [4, 4, 4], "dtype": "uint8"}, "no 'file' key", "file")
sidecar("raw_missing_data.json", {"file": "nowhere.raw", "dims": [4, 4, 4], "dtype": "uint8"},
        "the data file does not exist", "nowhere.raw")
sidecar("raw_unknown_key.json", {"file": "raw_ok.raw", "dims": [4, 4, 4], "dtype": "uint8", "colour": 3},
        "an unknown key", "colour")
sidecar("raw_wrong_type.json", {"file": "raw_ok.raw", "dims": "4x4x4", "dtype": "uint8"},
        "dims as a string", "dims")
sidecar("raw_empty.json", "", "an empty sidecar", "JSON")
sidecar("raw_not_json.json", "dims = 4 4 4\n", "not JSON", "JSON")
nan = struct.pack("<8f", 0, 1, 2, 3, float("nan"), 5, 6, 7)
sidecar("raw_nan.json", {"file": "raw_nan.raw", "dims": [2, 2, 2], "dtype": "float32"}, "a NaN sample", "NaN", nan)
inf = struct.pack("<8f", 0, 1, 2, float("inf"), 4, 5, 6, 7)
sidecar("raw_inf.json", {"file": "raw_inf.raw", "dims": [2, 2, 2], "dtype": "float32"}, "an infinite sample",
        "sample", inf)
# --- NRRD
hdr = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n"
put("nrrd_truncated.nrrd", hdr + "x" * 10)
entry("nrrd_truncated.nrrd", "64 samples promised, 10 given", "truncated")
put("nrrd_unknown_encoding.nrrd", hdr.replace("raw", "bzip9") + "x" * 64)
entry("nrrd_unknown_encoding.nrrd", "an unknown encoding", "bzip9")
put("nrrd_two_dims.nrrd", "NRRD0004\ntype: uint8\ndimension: 2\nsizes: 8 8\nencoding: raw\n\n" + "x" * 64)
entry("nrrd_two_dims.nrrd", "a 2D image", "dimension")
put("nrrd_negative_sizes.nrrd", hdr.replace("4 4 4", "4 -4 4") + "x" * 64)
entry("nrrd_negative_sizes.nrrd", "a negative size", "at least 2")
put("nrrd_bad_gzip.nrrd", hdr.replace("raw", "gzip") + "\x1f\x8b\x08garbage")
entry("nrrd_bad_gzip.nrrd", "a corrupt gzip stream", "nrrd_bad_gzip.nrrd")
put("nrrd_no_sizes.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nencoding: raw\n\n" + "x" * 64)
entry("nrrd_no_sizes.nrrd", "no sizes field", "sizes")
put("nrrd_missing_data.nhdr", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n"
    "data file: gone.raw\n")
entry("nrrd_missing_data.nhdr", "its detached data file does not exist", "gone.raw")
put("nrrd_zero_direction.nrrd", hdr.replace("encoding", "space: RAS\nspace directions: (1,0,0) (0,0,0) (0,0,1)\n"
                                            "encoding") + "x" * 64)
entry("nrrd_zero_direction.nrrd", "a zero space direction", "nrrd_zero_direction.nrrd")
put("nrrd_not_nrrd.nrrd", "hello, world\n")
entry("nrrd_not_nrrd.nrrd", "no NRRD magic", "NRRD")
# --- NIfTI-1
def nifti(dims, datatype=2, bitpix=8, vox_offset=352.0, sizeof_hdr=348, pixdim=(1, 1, 1, 1)):
    h = bytearray(352)
    struct.pack_into("<i", h, 0, sizeof_hdr)
    struct.pack_into("<8h", h, 40, *([len(dims)] + list(dims) + [1] * (7 - len(dims))))
    struct.pack_into("<h", h, 70, datatype)
    struct.pack_into("<h", h, 72, bitpix)
    struct.pack_into("<8f", h, 76, *([1.0] + list(pixdim[1:]) + [1.0] * (8 - len(pixdim))))
    struct.pack_into("<f", h, 108, vox_offset)
    h[344:348] = b"n+1\0"
    return bytes(h)


put("nifti_truncated.nii", nifti([8, 8, 8]) + bytes(100))
entry("nifti_truncated.nii", "512 samples promised, 100 given", "truncated")
put("nifti_bad_sizeof_hdr.nii", nifti([4, 4, 4], sizeof_hdr=1234) + bytes(64))
entry("nifti_bad_sizeof_hdr.nii", "sizeof_hdr neither 348 nor 540", "nifti_bad_sizeof_hdr.nii")
put("nifti_zero_dim.nii", nifti([4, 0, 4]) + bytes(64))
entry("nifti_zero_dim.nii", "a zero dimension", "nifti_zero_dim.nii")
put("nifti_header_only.hdr", nifti([4, 4, 4], vox_offset=0.0)[:348].replace(b"n+1\0", b"ni1\0"))
entry("nifti_header_only.hdr", "an .hdr without its .img", "nifti_header_only")
put("nifti_unknown_datatype.nii", nifti([4, 4, 4], datatype=2048, bitpix=8) + bytes(64))
entry("nifti_unknown_datatype.nii", "datatype 2048 (RGBA64 is not a scalar)", "datatype")
put("nifti_empty.nii", b"")
entry("nifti_empty.nii", "an empty file", "nifti_empty.nii")
# --- MetaImage
mha = "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n"
put("mha_truncated.mha", mha + "x" * 20)
entry("mha_truncated.mha", "64 samples promised, 20 given", "truncated")
put("mha_unknown_type.mha", mha.replace("MET_UCHAR", "MET_QUATERNION") + "x" * 64)
entry("mha_unknown_type.mha", "an unknown element type", "MET_QUATERNION")
put("mha_missing_data.mhd", mha.replace("LOCAL", "absent.raw"))
entry("mha_missing_data.mhd", "its data file does not exist", "absent.raw")
put("mha_ndims2.mha", mha.replace("NDims = 3", "NDims = 2").replace("4 4 4", "8 8") + "x" * 64)
entry("mha_ndims2.mha", "a 2D image", "mha_ndims2.mha")
# --- Gmsh
msh = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n$EndNodes\n" \
      "$Elements\n1\n1 4 2 0 1 1 2 3 4\n$EndElements\n"
put("gmsh_truncated.msh", msh[: msh.index("3 0 1 0")])
entry("gmsh_truncated.msh", "cut in its $Nodes", "gmsh_truncated.msh")
put("gmsh_dangling.msh", msh.replace("1 4 2 0 1 1 2 3 4", "1 4 2 0 1 1 2 3 9"))
entry("gmsh_dangling.msh", "a tet naming node 9 of 4", "gmsh_dangling.msh")
put("gmsh_version.msh", msh.replace("2.2 0 8", "7.3 0 8"))
entry("gmsh_version.msh", "an unknown format version", "7.3")
put("gmsh_no_field.msh", msh)
entry("gmsh_no_field.msh", "a mesh without a field to render", "gmsh_no_field.msh")
# --- OpenDX
dx = ('object 1 class array type float rank 1 shape 3 items 4 data follows\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n'
      'object 2 class array type int rank 1 shape 4 items 1 data follows\n0 1 2 3\n'
      'attribute "element type" string "tetrahedra"\nattribute "ref" string "positions"\n'
      'object 3 class array type float rank 0 items 4 data follows\n0 1 2 3\nattribute "dep" string "positions"\n'
      'object "f" class field\ncomponent "positions" value 1\ncomponent "connections" value 2\n'
      'component "data" value 3\nend\n')
put("dx_dangling.dx", dx.replace("0 1 2 3\nattribute \"element", "0 1 2 7\nattribute \"element"))
entry("dx_dangling.dx", "a tet naming point 7 of 4", "dx_dangling.dx")
put("dx_truncated.dx", dx[: dx.index("1 0 0\n")])
entry("dx_truncated.dx", "cut inside its positions", "dx_truncated.dx")
# --- environment maps (PFM)
put("env_truncated.pfm", b"PF\n16 8\n-1.0\n" + bytes(100))
entry("env_truncated.pfm", "16 x 8 promised, 100 bytes given", "env_truncated.pfm",
      args="render --volume {dir}/raw_good.json " + TF + " --size 8x8 --shading lambert --environment "
           "{dir}/env_truncated.pfm")
put("env_bad_header.pfm", b"P6\n16 8\n255\n" + bytes(384))
entry("env_bad_header.pfm", "a PPM, not a PFM", "env_bad_header.pfm",
      args="render --volume {dir}/raw_good.json " + TF + " --size 8x8 --shading lambert --environment "
           "{dir}/env_bad_header.pfm")
# --- a good volume for the parameter cases
put("raw_good.raw", bytes(range(64)))
put("raw_good.json", json.dumps({"file": "raw_good.raw", "dims": [4, 4, 4], "dtype": "uint8"}))
good = "render --volume {dir}/raw_good.json " + TF + " --size 8x8"
# --- scene, TF and camera files; flags
put("scene_unknown_key.json", json.dumps({"volume": "raw_good.json", "tf": {"points": [[0, 0, 0, 0, 0]]},
                                          "fov": 30}))
entry("scene_unknown_key.json", "an unknown scene key", "fov", args="render {dir}/scene_unknown_key.json --size 8x8")
put("scene_wrong_type.json", json.dumps({"volume": "raw_good.json", "step": "small"}))
entry("scene_wrong_type.json", "step as a string", "step", args="render {dir}/scene_wrong_type.json " + TF)
put("scene_out_of_range.json", json.dumps({"volume": "raw_good.json", "step": -1}))
entry("scene_out_of_range.json", "a negative step", "step", args="render {dir}/scene_out_of_range.json " + TF)
put("tf_unsorted.json", json.dumps({"points": [[1, 1, 1, 1, 1], [0, 0, 0, 0, 0]]}))
entry("tf_unsorted.json", "TF points out of order", "tf_unsorted.json",
      args="render --volume {dir}/raw_good.json --tf {dir}/tf_unsorted.json --size 8x8")
put("tf_empty.json", "")
entry("tf_empty.json", "an empty TF file", "tf_empty.json",
      args="render --volume {dir}/raw_good.json --tf {dir}/tf_empty.json --size 8x8")
put("tf_negative_tau.json", json.dumps({"points": [[0, 0, 0, 0, -1], [1, 1, 1, 1, 1]]}))
entry("tf_negative_tau.json", "a negative tau", "tf_negative_tau.json",
      args="render --volume {dir}/raw_good.json --tf {dir}/tf_negative_tau.json --size 8x8")
put("camera_degenerate.json", json.dumps({"position": [1, 1, 1], "focal_point": [1, 1, 1]}))
entry("camera_degenerate.json", "the eye at its focal point", "camera",
      args=good + " --camera {dir}/camera_degenerate.json")
entry("light_malformed", "a directional light without its third component", "light",
      args=good + " --light directional:1,2", names="--light")
entry("clip_zero_normal", "a clip plane with a zero normal", "clip", args=good + " --clip-plane 0,0,0,1",
      names="--clip-plane")
entry("size_too_large", "an image of 2^32 pixels", "268435456", args=good.replace("8x8", "65536x65536"),
      names="size")
# --- paths
entry("volume_is_directory", "a folder without DICOM images as the volume", "DICOM",
      args="render --volume {dir} " + TF + " --size 8x8", names="bad")
entry("volume_missing", "a volume that does not exist", "No such file",
      args="render --volume {dir}/no_such_volume.nrrd " + TF + " --size 8x8", names="no_such_volume.nrrd")
entry("output_missing_folder", "the output in a missing folder", "does not exist",
      args=good + " -o {dir}/no_such_folder/out.png", names="no_such_folder/out.png")
entry("output_is_folder", "the output path a folder", "unknown image format", args=good + " -o {dir}", names="bad")

with open(os.path.join(here, "catalogue.json"), "w") as f:
    json.dump(entries, f, indent=1)
print(len(entries), "entries")

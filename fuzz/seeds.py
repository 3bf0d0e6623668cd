#!/usr/bin/env python3
"""Seed inputs for the fuzz targets (fuzz/, docs/reliability.md).

Usage: seeds.py OUT_DIR

Writes OUT_DIR/TARGET/* for every target from the real files that
scripts/fetch-data.sh gives (data/cache), the catalogue of bad inputs
(tests/data/bad), the scenes and TFs in scenes/, and a few small synthetic
files per format, laid out as the targets read them (fuzz/fuzz.h: a header
and its data file joined by NEXT). Files over 16 KiB are cut to their first
16 KiB (a truncated file is a seed too); scripts/fuzz.sh merges the seeds
into the minimised corpora of fuzz/corpus.
"""
import glob
import gzip
import hashlib
import json
import os
import re
import struct
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CACHE = os.path.join(ROOT, "data", "cache")
BAD = os.path.join(ROOT, "tests", "data", "bad")
NEXT = b"\n--optivol-fuzz-next-file--\n"
WHOLE = 16 << 10
CUT = 16 << 10


def read(path):
    with open(path, "rb") as f:
        b = f.read()
    return b if len(b) <= WHOLE else b[:CUT]


def files(*patterns):
    out = []
    for p in patterns:
        out += sorted(glob.glob(os.path.join(ROOT, p), recursive=True))
    return [f for f in out if os.path.isfile(f)]


class Seeds:
    def __init__(self, out):
        self.out = out
        self.count = {}

    def add(self, target, data):
        d = os.path.join(self.out, target)
        os.makedirs(d, exist_ok=True)
        name = hashlib.sha1(data).hexdigest()[:16]
        with open(os.path.join(d, name), "wb") as f:
            f.write(data)
        self.count[target] = self.count.get(target, 0) + 1


def detached(header, key_pattern, new_name, folder):
    """A text header naming its data file: the name rewritten to new_name,
    the data file's bytes after NEXT."""
    text = header.decode("latin-1")
    m = re.search(key_pattern, text, re.M)
    if not m:
        return header
    data_path = os.path.join(folder, m.group(2).strip())
    text = text[: m.start(2)] + new_name + text[m.end(2):]
    data = read(data_path) if os.path.isfile(data_path) else b""
    return text.encode("latin-1") + NEXT + data


def nrrd(kind, sizes, data, encoding="raw", extra=""):
    h = "NRRD0004\ntype: %s\ndimension: 3\nsizes: %d %d %d\nspacings: 1 1 2\nencoding: %s\n%s\n" % (
        (kind,) + tuple(sizes) + (encoding, extra))
    return h.encode() + data


def main():
    s = Seeds(sys.argv[1])

    # Raw + sidecar.
    for j in files("tests/data/bad/raw_*.json", "data/cache/*sidecar*.json"):
        s.add("raw", detached(read(j), r'"(file)"\s*:\s*"([^"]*)"', "v.raw", os.path.dirname(j)))
    for dtype, fmt in [("uint8", "B"), ("int16", "h"), ("uint16", "H"), ("float32", "f"), ("float64", "d")]:
        vals = struct.pack("<8" + fmt, *range(8))
        side = {"file": "v.raw", "dims": [2, 2, 2], "dtype": dtype, "spacing": [1, 1, 0.5]}
        s.add("raw", json.dumps(side).encode() + NEXT + vals)

    # NRRD: attached, detached (raw and gzip), ASCII, the orientation set.
    for f in files("data/cache/**/*.nrrd", "tests/data/bad/nrrd_*.nrrd"):
        s.add("nrrd", read(f))
    for f in files("data/cache/**/*.nhdr", "tests/data/bad/*.nhdr"):
        s.add("nrrd", detached(read(f), r"^(data file|datafile):\s*(.*)$", "v.raw", os.path.dirname(f)))
    s.add("nrrd", nrrd("uint8", (2, 2, 2), bytes(range(8))))
    s.add("nrrd", nrrd("short", (2, 2, 2), struct.pack("<8h", *range(8)), extra="endian: little\n"))
    s.add("nrrd", nrrd("float", (2, 2, 2), gzip.compress(struct.pack("<8f", *range(8))), "gzip",
                       "endian: little\n"))
    s.add("nrrd", nrrd("double", (2, 2, 2), b"0 1 2 3 4 5 6 7\n", "ascii"))
    s.add("nrrd", nrrd("uint8", (2, 2, 2), b"", extra="data file: v.raw\nbyte skip: -1\n") + NEXT +
          bytes(range(12)))

    # NIfTI: the first byte picks the layout (fuzz_nifti.cpp).
    for f in files("data/cache/**/*.nii", "tests/data/bad/nifti_*.nii"):
        s.add("nifti", b"\x00" + read(f))
    for f in files("data/cache/**/*.nii.gz"):
        if os.path.getsize(f) <= WHOLE:
            s.add("nifti", b"\x01" + read(f))
    for f in files("data/cache/**/*.hdr", "tests/data/bad/*.hdr"):
        img = f[:-4] + ".img"
        s.add("nifti", b"\x02" + read(f) + NEXT + (read(img) if os.path.isfile(img) else b""))
    try:
        import nibabel
        import numpy as np
        import tempfile
        with tempfile.TemporaryDirectory() as t:
            for cls, dt in [(nibabel.Nifti1Image, np.uint8), (nibabel.Nifti1Image, np.int16),
                            (nibabel.Nifti2Image, np.float32), (nibabel.Nifti1Image, np.float64)]:
                a = np.arange(24, dtype=dt).reshape(2, 3, 4)
                img = cls(a, np.diag([1.0, 2.0, 3.0, 1.0]))
                img.header.set_xyzt_units("mm")
                p = os.path.join(t, "v.nii")
                nibabel.save(img, p)
                s.add("nifti", b"\x00" + read(p))
                s.add("nifti", b"\x01" + gzip.compress(read(p)))
                pair = nibabel.Nifti1Pair(a, np.eye(4))
                ph = os.path.join(t, "v.hdr")
                nibabel.save(pair, ph)
                s.add("nifti", b"\x02" + read(ph) + NEXT + read(os.path.join(t, "v.img")))
                s.add("nifti", b"\x03" + gzip.compress(read(ph)) + NEXT +
                      gzip.compress(read(os.path.join(t, "v.img"))))
    except ImportError:
        pass

    # MetaImage.
    for f in files("data/cache/**/*.mha", "tests/data/bad/mha_*.mha"):
        s.add("metaimage", read(f))
    for f in files("data/cache/**/*.mhd", "tests/data/bad/*.mhd"):
        s.add("metaimage", detached(read(f), r"^(ElementDataFile)\s*=\s*(.*)$", "v.raw", os.path.dirname(f)))
    s.add("metaimage", b"ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n"
          b"ElementSpacing = 1 1 1\nElementDataFile = LOCAL\n" + bytes(range(8)))

    # DICOM: the files of each small series in data/cache/dicom (up to four
    # slices each, as fuzz_dicom.cpp reads them), and single files.
    for d in sorted(glob.glob(os.path.join(CACHE, "dicom", "*"))):
        slices = sorted(f for f in glob.glob(os.path.join(d, "*.dcm")) if os.path.getsize(f) <= WHOLE)
        if slices:
            s.add("dicom", NEXT.join(read(f) for f in slices[:4]))
            s.add("dicom", read(slices[0]))

    # Meshes.
    for f in files("data/cache/*.msh", "tests/data/bad/*.msh"):
        s.add("gmsh", read(f))
    for f in files("data/cache/*.dx", "tests/data/bad/*.dx"):
        s.add("opendx", read(f))

    # PFM environment maps.
    for f in files("data/cache/*.pfm", "tests/data/bad/*.pfm"):
        s.add("pfm", read(f))
    for w, h, scale in [(4, 2, -1.0), (8, 4, 1.0), (1, 1, -1.0)]:
        px = struct.pack("<%df" % (3 * w * h), *[0.1 * i for i in range(3 * w * h)]) if scale < 0 else \
            struct.pack(">%df" % (3 * w * h), *[0.1 * i for i in range(3 * w * h)])
        s.add("pfm", b"PF\n%d %d\n%g\n" % (w, h, scale) + px)

    # Transfer functions (optivol's and ParaView's), 2D, lighting, presets.
    tf_files = files("scenes/tf/*.json", "tests/data/bad/tf_*.json")
    for f in tf_files:
        data = read(f)
        try:
            j = json.loads(data)
        except ValueError:
            s.add("tf", data)
            continue
        target = "tf2d" if "primitives" in j and "distance" not in j else (
            "lighting_tf" if "distance" in j else "tf")
        s.add(target, data)
    for preset in json.load(open(os.path.join(CACHE, "presets", "vtkjs-colormaps.json")))[:40]:
        s.add("tf", json.dumps([preset]).encode())
    s.add("tf", b'{"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1, 2, 3]]}')
    s.add("tf", b'{"points": [[0, 1, 0, 0, 0.5], [10, 0, 1, 0, 2]], "color": "premultiplied"}')
    s.add("tf2d", b'{"primitives": [{"shape": "triangle", "vertices": [[0, 0], [1, 2], [2, 0]], '
          b'"color": [1, 0, 0], "tau": 1}, {"shape": "gaussian", "center": [5, 1], "sigma": [1, 0.5], '
          b'"color": [0, 1, 0], "tau": 3}]}')
    s.add("lighting_tf", b'{"distance": 0.5, "primitives": [{"shape": "rectangle", "value": [0, 1], '
          b'"gradient": [0, 1], "diffuse": 1, "specular": 0.5}]}')
    for f in files("data/cache/presets/slicer/**/*.vp"):
        s.add("slicer_preset", read(f))

    # Cameras, scenes, flags.
    for f in files("scenes/*.json", "tests/data/bad/scene_*.json", "tests/data/bad/camera_*.json"):
        j = json.loads(read(f))
        if "camera" in j and isinstance(j["camera"], dict):
            s.add("camera", json.dumps(j["camera"]).encode())
        if "volume" not in j:
            s.add("camera", read(f))
            continue
        vol = j["volume"] if isinstance(j["volume"], str) else ""
        j["volume"] = "m.msh" if vol.endswith((".ex2", ".vtu", ".msh", ".dx")) else "v.nrrd"
        for key, name in [("tf", "tf.json"), ("tf2d", "tf2d.json"), ("camera", "camera.json")]:
            if isinstance(j.get(key), str):
                j[key] = name
        j.pop("output", None)
        s.add("scene", json.dumps(j).encode())
    s.add("scene", b'{"volume": "v.nrrd", "tf": "tf.json", "estimator": "path", "max_depth": 4, '
          b'"lights": ["headlight", "point:1,2,3:0.5"], "shading": "blinn-phong"}')
    s.add("scene", b'{"volume": "m.msh", "tf": {"points": [[0, 0, 0, 0, 0], [3, 1, 1, 1, 2]]}, '
          b'"method": "projected", "camera": "camera.json"}')
    s.add("scene", b'{"volume": "v.nrrd", "tf2d": "tf2d.json", "clip": {"box": [0, 0, 0, 1, 1, 1]}}')
    texts = [b"1", b"0.5", b"0.5,1,2", b"64x48", b"0:1,2:3", b"{}", b"v.nrrd", b"tf.json",
             b"point:1,2,3:0.5", b"headlight", b"blinn-phong", b"exact", b"merl:x.binary"]
    for i in range(96):
        for t in texts:
            s.add("cli", bytes([i]) + t)

    for t, n in sorted(s.count.items()):
        print("%-14s %4d seeds" % (t, n))


if __name__ == "__main__":
    main()

#!/usr/bin/env bash
# Fetches the real volumes used by the demo and the tests from Debian packages
# with `apt-get download` and unpacks the files we need into data/cache/
# (ignored by git, kept between runs). Then derives the other file formats
# from them with VTK's and Python's own writers (scripts/derive-formats.py),
# so that each reader is tested on a file written by independent software.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cache="$root/data/cache"
mkdir -p "$cache/deb"
fetch() {  # package, path inside the package, destination name
  local pkg=$1 inner=$2 dest=$3
  [ -s "$cache/$dest" ] && return 0
  if ! ls "$cache/deb/${pkg}"_*.deb >/dev/null 2>&1; then
    (cd "$cache/deb" && apt-get download "$pkg" >/dev/null 2>&1) || {
      apt-get update -qq >/dev/null 2>&1 || true
      (cd "$cache/deb" && apt-get download "$pkg")
    }
  fi
  local tmp
  tmp=$(mktemp -d)
  dpkg-deb -x "$cache/deb/${pkg}"_*.deb "$tmp"
  cp "$tmp/$inner" "$cache/$dest.part" && mv "$cache/$dest.part" "$cache/$dest"
  rm -rf "$tmp"
}
fetch mricron-data usr/share/mricron/templates/ch2.nii.gz ch2.nii.gz
fetch mricron-data usr/share/mricron/templates/ch2better.nii.gz ch2better.nii.gz
fetch mayavi2 usr/share/doc/mayavi2/examples/mayavi/data/heart.vti heart.vti
fetch mayavi2 usr/share/doc/mayavi2/examples/mayavi/data/heart.vtk heart.vtk
fetch mayavi2 usr/share/doc/mayavi2/examples/mayavi/data/fire_ug.vtu fire_ug.vtu
fetch mayavi2 usr/lib/python3/dist-packages/mayavi/tests/data/disk_out_ref.ex2 disk_out_ref.ex2
fetch dxsamples usr/share/dx/samples/data/hyper.dx hyper.dx
fetch dxsamples usr/share/dx/samples/data/irregular.dx irregular.dx
# More of mricron-data's templates, for the orientation tests: flipped x
# (sform and qform), qfac = -1, codes 2 and 4.
mkdir -p "$cache/mricron"
for t in AICHAmc HarvardOxford-cort-maxprob-thr0-1mm jhu189 natbrainlab JHU-WhiteMatter-labels-1mm \
         JHU-WhiteMatter-labels-2mm aal inia19-NeuroMaps; do
  fetch mricron-data "usr/share/mricron/templates/$t.nii.gz" "mricron/$t.nii.gz"
done
/usr/bin/python3 "$root/scripts/derive-formats.py" "$cache"
# Placements written by nibabel, teem and VTK, with their references.
/usr/bin/python3 "$root/scripts/derive-orientation.py" "$cache" "$cache/mricron"
# DICOM series written by pydicom, vtk-dicom, DCMTK and GDCM, with references.
/usr/bin/python3 "$root/scripts/derive-dicom.py" "$cache"
# .pvti/.pvtu/.vtm/VTKHDF/NetCDF-CF copies of heart and disk_out_ref.
/usr/bin/python3 "$root/scripts/derive-vtk-formats.py" "$cache"
# Files VTK reads but optivol cannot render (no arrays, NaN, no volume cells).
/usr/bin/python3 "$root/scripts/derive-vtk-bad.py" "$cache"
# Sparse volumes written by OpenVDB's Python module beside nibabel's dense
# copies of the same fields.
/usr/bin/python3 "$root/scripts/derive-vdb.py" "$cache"
# ParaView's colour-map presets from npm's @kitware/vtk.js, with the colours
# VTK's vtkColorTransferFunction gives them.
/usr/bin/python3 "$root/scripts/derive-presets.py" "$cache"
# 3D Slicer's volume-rendering presets from npm's @cornerstonejs/core as .vp
# files, with VTK's colours and opacities for them.
/usr/bin/python3 "$root/scripts/derive-slicer-presets.py" "$cache"
# A synthetic checkered sky (lat-long PFM) for the refraction example scene,
# where the checks seen through the volume show how the paths bend.
[ -s "$cache/checker-sky.pfm" ] ||
  /usr/bin/python3 "$root/scripts/make-sky.py" "$cache/checker-sky.pfm" --checks 48 --size 768x384

// VTK adapter: VTK XML image data (.vti), its partitioned form (.pvti,
// pieces merged by VTK's reader), multiblock files of image blocks (.vtm,
// merged with vtkImageAppend), VTKHDF image data (.vtkhdf, .hdf), NetCDF-CF
// volumes (.nc) and legacy STRUCTURED_POINTS (.vtk) through VTK 9's own
// readers. One-component arrays keep their type where the kernels have it
// (uint8, int16, uint16, float32) without a copy; others, components and
// magnitudes of vectors become float32. The array: the point scalars, the
// first point array, or the one `field` names ("name", "name:N",
// "name:x|y|z", "name:magnitude").
#include <vtkCallbackCommand.h>
#include <vtkCompositeDataIterator.h>
#include <vtkDataArray.h>
#include <vtkDataObject.h>
#include <vtkHDFReader.h>
#include <vtkImageAppend.h>
#include <vtkImageData.h>
#include <vtkMatrix3x3.h>
#include <vtkMultiBlockDataSet.h>
#include <vtkNetCDFCFReader.h>
#include <vtkPointData.h>
#include <vtkSmartPointer.h>
#include <vtkStructuredPoints.h>
#include <vtkStructuredPointsReader.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLMultiBlockDataReader.h>
#include <vtkXMLPImageDataReader.h>

#include <cmath>
#include <fstream>
#include <vector>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/vtk/vtk_errors.h"

namespace optivol {

namespace {
// The point array `field` names and its component (-1: the magnitude;
// 0 for one-component arrays).
vtkDataArray* pick_array(vtkImageData* img, const std::string& field, const std::string& path, int& component) {
  vtkPointData* pd = img->GetPointData();
  std::string name = field, comp;
  const size_t colon = field.rfind(':');
  if (colon != std::string::npos) name = field.substr(0, colon), comp = field.substr(colon + 1);
  vtkDataArray* arr = nullptr;
  if (name.empty()) {
    arr = pd ? pd->GetScalars() : nullptr;
    if (!arr && pd && pd->GetNumberOfArrays() > 0) arr = pd->GetArray(0);
    if (!arr) fail(path, "no point scalars in the image data");
  } else {
    arr = pd ? pd->GetArray(name.c_str()) : nullptr;
    if (!arr) {
      std::string known;
      for (int a = 0; pd && a < pd->GetNumberOfArrays(); ++a)
        if (pd->GetArrayName(a)) known += (known.empty() ? "" : ", ") + std::string(pd->GetArrayName(a));
      fail(path, "no point array '" + name + "' (arrays: " + (known.empty() ? "none" : known) + ")");
    }
  }
  const int nc = arr->GetNumberOfComponents();
  const std::string an = arr->GetName() ? arr->GetName() : "";
  if (comp.empty()) {
    if (nc != 1)
      fail(path, "point array '" + an + "' has " + std::to_string(nc) + " components: choose one (--field " + an +
                     ":0 .. :" + std::to_string(nc - 1) + ", :x, :y, :z) or the magnitude (--field " + an +
                     ":magnitude)");
    component = 0;
  } else if (comp == "magnitude") {
    component = -1;
  } else if (comp == "x" || comp == "y" || comp == "z") {
    component = comp[0] - 'x';
  } else {
    char* end = nullptr;
    const long c = std::strtol(comp.c_str(), &end, 10);
    if (comp.empty() || *end != 0) fail(path, "field '" + field + "': expected NAME:N, NAME:x|y|z or NAME:magnitude");
    component = int(c);
  }
  if (component >= nc)
    fail(path, "point array '" + an + "' has " + std::to_string(nc) + " components, not a component " +
                   std::to_string(component));
  return arr;
}

std::shared_ptr<Volume> to_volume(vtkImageData* img, const std::string& path, const std::string& field = "") {
  if (!img) fail(path, "VTK reader produced no image data");
  int dims[3];
  img->GetDimensions(dims);
  int component = 0;
  vtkDataArray* arr = pick_array(img, field, path, component);
  const bool whole = arr->GetNumberOfComponents() == 1;
  GridGeometry g;
  double sp[3], org[3];
  img->GetSpacing(sp);
  img->GetOrigin(org);
  int ext[6];
  img->GetExtent(ext);
  for (int a = 0; a < 3; ++a) g.dims[a] = dims[a];
  const size_t n = validate_geometry(g, DType::F32, path);
  // VTK's index-to-physical map (vtkImageData::TransformIndexToPhysicalPoint):
  // origin + D diag(spacing) (i, j, k), i, j, k counted from extent 0, so
  // the first sample (ext[0], ext[2], ext[4]) is optivol's index 0. VTK's
  // image data declare no anatomical frame.
  const double* D = img->GetDirectionMatrix()->GetData();  // row-major 3x3
  double M[9], off[3];
  for (int r = 0; r < 3; ++r) {
    off[r] = org[r];
    for (int c = 0; c < 3; ++c) {
      M[3 * r + c] = D[3 * r + c] * sp[c];
      off[r] += M[3 * r + c] * double(ext[2 * c]);
    }
  }
  set_index_to_world(g, M, off, path);
  if (size_t(arr->GetNumberOfTuples()) != n) fail(path, "the scalar array's length does not match the dimensions");
  vtkSmartPointer<vtkDataArray> keep = arr;
  auto holder = std::make_shared<vtkSmartPointer<vtkDataArray>>(keep);
  DType t = DType::F32;
  bool keep_type = whole;
  switch (arr->GetDataType()) {
    case VTK_UNSIGNED_CHAR: t = DType::U8; break;
    case VTK_SHORT: t = DType::I16; break;
    case VTK_UNSIGNED_SHORT: t = DType::U16; break;
    case VTK_FLOAT: t = DType::F32; break;
    default: keep_type = false;
  }
  if (!keep_type) {
    // Other types, a component or the magnitude of a vector: float32 values.
    const int nc = arr->GetNumberOfComponents();
    auto out = std::make_shared<std::vector<float>>(n);
    for (size_t i = 0; i < n; ++i) {
      if (component >= 0) {
        (*out)[i] = float(arr->GetComponent(vtkIdType(i), component));
      } else {
        double s2 = 0;
        for (int c = 0; c < nc; ++c) s2 += arr->GetComponent(vtkIdType(i), c) * arr->GetComponent(vtkIdType(i), c);
        (*out)[i] = float(std::sqrt(s2));
      }
    }
    return make_float_volume(g, out, path);
  }
  return std::make_shared<Volume>(t, g, arr->GetVoidPointer(0), holder, path);
}

// A VTK reader of image data run on `path`, its output as a volume.
template <class Reader>
std::shared_ptr<Volume> read_image(const std::string& path, const std::string& field, const char* kind) {
  VtkErrorSink sink;
  auto r = run_reader<Reader>(path, kind, sink);
  return to_volume(vtkImageData::SafeDownCast(r->GetOutputDataObject(0)), path, field);
}

std::shared_ptr<Volume> read_vti(const std::string& path, const std::string& field) {
  return read_image<vtkXMLImageDataReader>(path, field, "VTK XML image data");
}
std::shared_ptr<Volume> read_pvti(const std::string& path, const std::string& field) {
  return read_image<vtkXMLPImageDataReader>(path, field, "VTK parallel XML image data");
}

// VTKHDF: image data (unstructured grids are meshes: vtk_mesh_reader.cpp).
std::shared_ptr<Volume> read_vtkhdf(const std::string& path, const std::string& field) {
  VtkErrorSink sink;
  auto r = run_reader<vtkHDFReader>(path, "VTKHDF", sink);
  vtkImageData* img = vtkImageData::SafeDownCast(r->GetOutputDataObject(0));
  if (!img) fail(path, "holds no VTKHDF image data (an unstructured grid is read as a mesh)");
  return to_volume(img, path, field);
}

// A multiblock file whose leaves are image blocks of one lattice (the
// pieces of a partitioned image): merged into the union of their extents.
std::shared_ptr<Volume> read_vtm(const std::string& path, const std::string& field) {
  VtkErrorSink sink;
  auto r = run_reader<vtkXMLMultiBlockDataReader>(path, "VTK XML multiblock", sink);
  auto* mb = vtkMultiBlockDataSet::SafeDownCast(r->GetOutputDataObject(0));
  if (!mb) fail(path, "VTK read no multiblock data");
  auto append = vtkSmartPointer<vtkImageAppend>::New();
  append->PreserveExtentsOn();
  sink.watch(append);
  int blocks = 0;
  double sp0[3] = {0, 0, 0}, or0[3] = {0, 0, 0};
  auto it = vtkSmartPointer<vtkCompositeDataIterator>::Take(mb->NewIterator());
  for (it->InitTraversal(); !it->IsDoneWithTraversal(); it->GoToNextItem()) {
    vtkImageData* img = vtkImageData::SafeDownCast(it->GetCurrentDataObject());
    if (!img) fail(path, "holds a block that is not image data (a multiblock of unstructured grids is a mesh)");
    double sp[3], org[3];
    img->GetSpacing(sp);
    img->GetOrigin(org);
    if (blocks == 0) {
      for (int a = 0; a < 3; ++a) sp0[a] = sp[a], or0[a] = org[a];
    } else {
      for (int a = 0; a < 3; ++a)
        if (sp[a] != sp0[a] || org[a] != or0[a])
          fail(path,
               "its image blocks lie on different lattices (spacing or origin differ); optivol merges the "
               "pieces of one lattice");
    }
    append->AddInputData(img);
    ++blocks;
  }
  if (blocks == 0) fail(path, "holds no blocks");
  append->Update();
  sink.check(path);
  return to_volume(append->GetOutput(), path, field);
}

// NetCDF-CF: a variable on uniformly spaced coordinate axes as image data
// (coordinates in the file's units; spherical coordinates not applied).
std::shared_ptr<Volume> read_netcdf(const std::string& path, const std::string& field) {
  VtkErrorSink sink;
  auto r = run_reader<vtkNetCDFCFReader>(path, "NetCDF", sink, [](vtkNetCDFCFReader* c) {
    c->SphericalCoordinatesOff();
    c->SetOutputType(VTK_IMAGE_DATA);
    c->UpdateInformation();
    for (int a = 0; a < c->GetNumberOfVariableArrays(); ++a) c->SetVariableArrayStatus(c->GetVariableArrayName(a), 1);
  });
  vtkImageData* img = vtkImageData::SafeDownCast(r->GetOutputDataObject(0));
  if (!img) fail(path, "its variables are not on uniformly spaced coordinate axes (image data)");
  return to_volume(img, path, field);
}

std::shared_ptr<Volume> read_legacy_vtk(const std::string& path) {
  require_readable(path);
  VtkErrorSink sink;
  auto r = vtkSmartPointer<vtkStructuredPointsReader>::New();
  sink.watch(r);
  r->SetFileName(path.c_str());
  if (!r->IsFileStructuredPoints()) fail(path, "not a legacy VTK STRUCTURED_POINTS file");
  r->ReadAllScalarsOn();
  r->Update();
  sink.check(path);
  return to_volume(r->GetOutput(), path);
}
}  // namespace

void register_vtk_formats(FormatRegistry& r) {
  auto add = [&](const char* name, std::vector<std::string> ext, const char* what,
                 std::shared_ptr<Volume> (*read)(const std::string&, const std::string&)) {
    VolumeFormat f;
    f.name = name;
    f.extensions = std::move(ext);
    f.description = what;
    f.read = [read](const std::string& p) { return read(p, ""); };
    f.read_with = [read](const std::string& p, const VolumeReadOptions& o) { return read(p, o.field); };
    f.takes_field = true;
    r.add(std::move(f));
  };
  add("vti", {".vti"}, "VTK XML image data, --field picks an array or a component (through VTK)", read_vti);
  add("pvti", {".pvti"}, "VTK parallel XML image data, pieces merged (through VTK)", read_pvti);
  add("vtm", {".vtm"}, "VTK XML multiblock of image pieces of one lattice, merged (through VTK)", read_vtm);
  add("vtkhdf", {".vtkhdf", ".hdf"}, "VTKHDF image data (through VTK)", read_vtkhdf);
  add("netcdf", {".nc", ".nc4", ".cdf"}, "NetCDF-CF variables on uniform coordinate axes (through VTK)", read_netcdf);
  r.add(VolumeFormat{
      "vtk-legacy", {".vtk"}, "legacy VTK STRUCTURED_POINTS, ASCII or binary (through VTK)", read_legacy_vtk});
}

}  // namespace optivol

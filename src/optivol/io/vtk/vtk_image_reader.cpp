// VTK adapter: VTK XML image data (.vti) and legacy STRUCTURED_POINTS (.vtk)
// through VTK 9's own readers. Point scalars keep their type where the kernels
// have it (uint8, int16, uint16, float32) without a copy; others become float32.
#include <vtkCallbackCommand.h>
#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkMatrix3x3.h>
#include <vtkPointData.h>
#include <vtkSmartPointer.h>
#include <vtkStructuredPoints.h>
#include <vtkStructuredPointsReader.h>
#include <vtkXMLImageDataReader.h>

#include <fstream>
#include <vector>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/vtk/vtk_errors.h"

namespace optivol {

namespace {
std::shared_ptr<Volume> to_volume(vtkImageData* img, const std::string& path) {
  if (!img) fail(path, "VTK reader produced no image data");
  int dims[3];
  img->GetDimensions(dims);
  vtkDataArray* arr = img->GetPointData() ? img->GetPointData()->GetScalars() : nullptr;
  if (!arr && img->GetPointData() && img->GetPointData()->GetNumberOfArrays() > 0)
    arr = img->GetPointData()->GetArray(0);
  if (!arr) fail(path, "no point scalars in the image data");
  if (arr->GetNumberOfComponents() != 1)
    fail(path, "point array '" + std::string(arr->GetName() ? arr->GetName() : "") + "' has " +
                   std::to_string(arr->GetNumberOfComponents()) + " components; a scalar field is needed");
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
  DType t;
  switch (arr->GetDataType()) {
    case VTK_UNSIGNED_CHAR: t = DType::U8; break;
    case VTK_SHORT: t = DType::I16; break;
    case VTK_UNSIGNED_SHORT: t = DType::U16; break;
    case VTK_FLOAT: t = DType::F32; break;
    default: {
      auto out = std::make_shared<std::vector<float>>(n);
      for (size_t i = 0; i < n; ++i) (*out)[i] = float(arr->GetTuple1(vtkIdType(i)));
      return make_float_volume(g, out, path);
    }
  }
  return std::make_shared<Volume>(t, g, arr->GetVoidPointer(0), holder, path);
}

std::shared_ptr<Volume> read_vti(const std::string& path) {
  require_readable(path);
  VtkErrorSink sink;
  auto r = vtkSmartPointer<vtkXMLImageDataReader>::New();
  sink.watch(r);
  if (!r->CanReadFile(path.c_str())) fail(path, "not a VTK XML image data file");
  r->SetFileName(path.c_str());
  r->Update();
  sink.check(path);
  return to_volume(r->GetOutput(), path);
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
  r.add(VolumeFormat{"vti", {".vti"}, "VTK XML image data (through VTK)", read_vti});
  r.add(VolumeFormat{
      "vtk-legacy", {".vtk"}, "legacy VTK STRUCTURED_POINTS, ASCII or binary (through VTK)", read_legacy_vtk});
}

}  // namespace optivol

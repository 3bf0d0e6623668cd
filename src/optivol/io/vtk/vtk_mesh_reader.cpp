// VTK adapter, meshes: VTK XML unstructured grids (.vtu), legacy
// UNSTRUCTURED_GRID (.vtk) and Exodus II (.ex2/.exo/.e) through VTK 9's own
// readers, into a TetMesh. Tetrahedra are kept; hexahedra, voxels, wedges and
// pyramids are split conformingly (TetMesh::add_*); other cells (points, lines,
// surfaces, higher order) carry no volume and are counted as skipped.
#include <vtkCallbackCommand.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkCompositeDataIterator.h>
#include <vtkDataArray.h>
#include <vtkExodusIIReader.h>
#include <vtkHDFReader.h>
#include <vtkMultiBlockDataSet.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkSmartPointer.h>
#include <vtkUnstructuredGrid.h>
#include <vtkUnstructuredGridReader.h>
#include <vtkXMLMultiBlockDataReader.h>
#include <vtkXMLPUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <unordered_map>

#include "optivol/bulk_allocator.h"
#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/vtk/vtk_errors.h"

namespace optivol {

namespace {
// Named per-point or per-cell values accumulated over blocks. A field missing
// from a block gets NaN there, which TetMesh::finalize reports.
struct FieldSet {
  size_t count = 0;  // entries so far
  std::vector<std::pair<std::string, std::vector<float>>> fields;
  // Appends, for the rows `take` of the block's arrays, one value per field.
  template <class Data>
  void append(Data* data, const std::vector<vtkIdType>& take) {
    std::vector<std::string> seen;
    for (int a = 0; data && a < data->GetNumberOfArrays(); ++a) {
      vtkDataArray* arr = data->GetArray(a);
      if (!arr || !arr->GetName()) continue;  // non-numeric or unnamed arrays
      const std::string raw = arr->GetName();
      // Readers' bookkeeping (Exodus ids), not data.
      if (raw == "GlobalNodeId" || raw == "PedigreeNodeId" || raw == "GlobalElementId" || raw == "PedigreeElementId" ||
          raw == "ObjectId")
        continue;
      const int nc = arr->GetNumberOfComponents();
      // One-component arrays as they are, vectors as their magnitude
      // ("name_magnitude", also picked as --field name:magnitude) and as
      // their components ("name:0", "name:1", ...; also name:x|y|z).
      const std::string name = nc == 1 ? std::string(arr->GetName()) : std::string(arr->GetName()) + "_magnitude";
      auto& vals = slot(name);
      for (vtkIdType i : take) {
        double s = 0;
        for (int c = 0; c < nc; ++c) s += arr->GetComponent(i, c) * arr->GetComponent(i, c);
        vals.push_back(float(nc == 1 ? arr->GetComponent(i, 0) : std::sqrt(s)));
      }
      seen.push_back(name);
      for (int c = 0; nc > 1 && nc <= 9 && c < nc; ++c) {
        const std::string cn = raw + ":" + std::to_string(c);
        auto& cv = slot(cn);
        for (vtkIdType i : take) cv.push_back(float(arr->GetComponent(i, c)));
        seen.push_back(cn);
      }
    }
    count += take.size();
    for (auto& [name, vals] : fields) vals.resize(count, NAN);
  }
  std::vector<float>& slot(const std::string& name) {
    for (auto& f : fields)
      if (f.first == name) return f.second;
    fields.emplace_back(name, std::vector<float>(count, NAN));
    return fields.back().second;
  }
};

// Appends one unstructured grid. Points are shared with earlier blocks through
// `global_ids` (Exodus global node ids) when given, so the mesh stays
// conforming across element blocks.
// Points of several pieces at bitwise equal coordinates are one point (the
// copies that the pieces of a partitioned mesh keep of their shared faces).
struct PointKey {
  uint32_t b[3];
  bool operator==(const PointKey& o) const { return b[0] == o.b[0] && b[1] == o.b[1] && b[2] == o.b[2]; }
};
struct PointKeyHash {
  size_t operator()(const PointKey& k) const {
    return (size_t(k.b[0]) * 0x9E3779B97F4A7C15ull) ^ (size_t(k.b[1]) * 0xC2B2AE3D27D4EB4Full) ^ size_t(k.b[2]);
  }
};
using CoincidentPoints = std::unordered_map<PointKey, int32_t, PointKeyHash>;

void append_grid(vtkUnstructuredGrid* g, TetMesh& m, FieldSet& pf, FieldSet& cf, size_t& skipped,
                 std::unordered_map<int64_t, int32_t>* global_ids, const std::string& path,
                 CoincidentPoints* coincident = nullptr) {
  if (!g || !g->GetPoints()) return;
  const vtkIdType np = g->GetNumberOfPoints();
  // What VTK read is held by VTK; optivol's copy (points, ids, about 5 tets
  // a cell at most) is checked against the memory limit before it is made.
  check_memory(path, "its " + std::to_string(np) + " points and " + std::to_string(g->GetNumberOfCells()) + " cells",
               size_t(np) * (sizeof(Vec3) + 2 * sizeof(int32_t)) + size_t(g->GetNumberOfCells()) * 5 * 16);
  vtkDataArray* gid = global_ids ? g->GetPointData()->GetArray("GlobalNodeId") : nullptr;
  std::vector<int32_t> mesh_id(static_cast<size_t>(np));
  std::vector<vtkIdType> new_points;
  for (vtkIdType i = 0; i < np; ++i) {
    if (gid) {
      const int64_t key = int64_t(gid->GetComponent(i, 0));
      auto [it, inserted] = global_ids->try_emplace(key, int32_t(m.points.size()));
      mesh_id[size_t(i)] = it->second;
      if (!inserted) continue;
    } else if (!coincident) {
      mesh_id[size_t(i)] = int32_t(m.points.size());
    }
    double p[3];
    g->GetPoint(i, p);
    const Vec3 q{float(p[0]), float(p[1]), float(p[2])};
    if (coincident) {
      PointKey k;
      std::memcpy(k.b, &q.x, 4), std::memcpy(k.b + 1, &q.y, 4), std::memcpy(k.b + 2, &q.z, 4);
      auto [it, inserted] = coincident->try_emplace(k, int32_t(m.points.size()));
      mesh_id[size_t(i)] = it->second;
      if (!inserted) continue;
    }
    m.points.push_back(q);
    new_points.push_back(i);
  }
  pf.append(g->GetPointData(), new_points);
  std::vector<vtkIdType> volume_cells;
  for (vtkIdType c = 0; c < g->GetNumberOfCells(); ++c) {
    vtkIdType n;
    const vtkIdType* ids;
    g->GetCellPoints(c, n, ids);
    auto id = [&](int k) -> int32_t {
      if (k >= n || ids[k] < 0 || ids[k] >= np)
        fail(path, "cell " + std::to_string(c) + " references a point outside the " + std::to_string(np) +
                       " points of its block");
      return mesh_id[size_t(ids[k])];
    };
    switch (g->GetCellType(c)) {
      case VTK_TETRA: m.add_tetrahedron({id(0), id(1), id(2), id(3)}); break;
      case VTK_PYRAMID: m.add_pyramid({id(0), id(1), id(2), id(3), id(4)}); break;
      case VTK_WEDGE: m.add_wedge({id(0), id(1), id(2), id(3), id(4), id(5)}); break;
      case VTK_HEXAHEDRON: m.add_hexahedron({id(0), id(1), id(2), id(3), id(4), id(5), id(6), id(7)}); break;
      case VTK_VOXEL: m.add_hexahedron({id(0), id(1), id(3), id(2), id(4), id(5), id(7), id(6)}); break;
      default: ++skipped; continue;  // no volume: points, lines, surfaces, higher order
    }
    volume_cells.push_back(c);
  }
  cf.append(g->GetCellData(), volume_cells);
}

std::shared_ptr<TetMesh> finish(std::shared_ptr<TetMesh> m, FieldSet& pf, FieldSet& cf, size_t skipped,
                                const std::string& path) {
  if (m->tets.empty())
    fail(path, "no volume cells (tetrahedra, hexahedra, wedges, pyramids) in the mesh" +
                   (skipped ? " (" + std::to_string(skipped) + " other cells skipped)" : std::string()));
  for (auto& [name, vals] : pf.fields) m->fields.push_back({name, false, vals});
  for (auto& [name, vals] : cf.fields) m->fields.push_back({name, true, m->expand_cell_field(vals)});
  m->set_skipped_cells(skipped);
  return m;
}

// Runs a single-grid reader on `path` and converts its output.
template <class Reader>
std::shared_ptr<TetMesh> read_single_grid(vtkSmartPointer<Reader> r, VtkErrorSink& sink, const std::string& path) {
  r->SetFileName(path.c_str());
  r->Update();
  sink.check(path);
  auto m = std::make_shared<TetMesh>(path);
  FieldSet pf, cf;
  size_t skipped = 0;
  append_grid(r->GetOutput(), *m, pf, cf, skipped, nullptr, path);
  return finish(m, pf, cf, skipped, path);
}

std::shared_ptr<TetMesh> read_vtu(const std::string& path) {
  require_readable(path);
  VtkErrorSink sink;
  auto r = vtkSmartPointer<vtkXMLUnstructuredGridReader>::New();
  sink.watch(r);
  if (!r->CanReadFile(path.c_str())) fail(path, "not a VTK XML unstructured grid file");
  return read_single_grid(r, sink, path);
}

bool legacy_is_unstructured(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::string line;
  for (int i = 0; i < 6 && std::getline(f, line); ++i)
    if (line.rfind("DATASET", 0) == 0) return line.find("UNSTRUCTURED_GRID") != std::string::npos;
  return false;
}

std::shared_ptr<TetMesh> read_legacy(const std::string& path) {
  require_readable(path);
  VtkErrorSink sink;
  auto r = vtkSmartPointer<vtkUnstructuredGridReader>::New();
  sink.watch(r);
  r->ReadAllScalarsOn();
  r->ReadAllVectorsOn();
  return read_single_grid(r, sink, path);
}

// Unstructured grids merged into one, their coincident points merged (the
// pieces of a partitioned mesh each keep the points of their common faces:
// merged, the mesh is conforming and walked without internal boundaries).
std::shared_ptr<TetMesh> merged_grids(const std::vector<vtkUnstructuredGrid*>& grids, const std::string& path) {
  if (grids.empty()) fail(path, "holds no unstructured grid");
  auto m = std::make_shared<TetMesh>(path);
  FieldSet pf, cf;
  size_t skipped = 0;
  CoincidentPoints coincident;
  for (vtkUnstructuredGrid* g : grids) append_grid(g, *m, pf, cf, skipped, nullptr, path, &coincident);
  return finish(m, pf, cf, skipped, path);
}

std::shared_ptr<TetMesh> read_pvtu(const std::string& path) {
  VtkErrorSink sink;
  auto r = run_reader<vtkXMLPUnstructuredGridReader>(path, "VTK parallel XML unstructured grid", sink);
  return merged_grids({r->GetOutput()}, path);
}

// A .vtm is a mesh when the files of its leaves are unstructured grids
// (.vtu): told from the multiblock file's own XML, without reading the
// blocks (a .vtm of image pieces is a volume: vtk_image_reader.cpp).
bool vtm_is_mesh(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  bool any = false;
  for (size_t at = text.find("file=\""); at != std::string::npos; at = text.find("file=\"", at + 6)) {
    const size_t end = text.find('"', at + 6);
    if (end == std::string::npos) return false;
    const std::string leaf = text.substr(at + 6, end - at - 6);
    if (!leaf.ends_with(".vtu")) return false;
    any = true;
  }
  return any;
}
std::shared_ptr<TetMesh> read_vtm(const std::string& path) {
  VtkErrorSink sink;
  auto r = run_reader<vtkXMLMultiBlockDataReader>(path, "VTK XML multiblock", sink);
  auto* mb = vtkMultiBlockDataSet::SafeDownCast(r->GetOutputDataObject(0));
  if (!mb) fail(path, "VTK read no multiblock data");
  std::vector<vtkUnstructuredGrid*> grids;
  auto it = vtkSmartPointer<vtkCompositeDataIterator>::Take(mb->NewIterator());
  for (it->InitTraversal(); !it->IsDoneWithTraversal(); it->GoToNextItem()) {
    auto* g = vtkUnstructuredGrid::SafeDownCast(it->GetCurrentDataObject());
    if (!g) fail(path, "holds a block that is not an unstructured grid");
    grids.push_back(g);
  }
  return merged_grids(grids, path);
}

// VTKHDF unstructured grids (image data are volumes: vtk_image_reader.cpp).
bool vtkhdf_is_mesh(const std::string& path) {
  auto r = vtkSmartPointer<vtkHDFReader>::New();
  VtkErrorSink quiet;
  quiet.watch(r);
  if (!r->CanReadFile(path.c_str())) return false;
  r->SetFileName(path.c_str());
  r->UpdateInformation();
  return vtkUnstructuredGrid::SafeDownCast(r->GetOutputDataObject(0)) != nullptr;
}
std::shared_ptr<TetMesh> read_vtkhdf(const std::string& path) {
  VtkErrorSink sink;
  auto r = run_reader<vtkHDFReader>(path, "VTKHDF", sink);
  auto* g = vtkUnstructuredGrid::SafeDownCast(r->GetOutputDataObject(0));
  if (!g) fail(path, "holds no VTKHDF unstructured grid");
  return merged_grids({g}, path);
}

std::shared_ptr<TetMesh> read_exodus(const std::string& path) {
  require_readable(path);
  VtkErrorSink sink;
  auto r = vtkSmartPointer<vtkExodusIIReader>::New();
  sink.watch(r);
  if (!r->CanReadFile(path.c_str())) fail(path, "not an Exodus II file");
  r->SetFileName(path.c_str());
  r->UpdateInformation();
  r->SetAllArrayStatus(vtkExodusIIReader::NODAL, 1);
  r->SetAllArrayStatus(vtkExodusIIReader::ELEM_BLOCK, 1);
  r->SetAllArrayStatus(vtkExodusIIReader::ELEM_BLOCK_ATTRIB, 0);
  r->SetGenerateGlobalNodeIdArray(1);
  r->Update();
  sink.check(path);
  // Element blocks share nodes; the global node ids merge them back into one
  // point set so that the mesh stays conforming across blocks.
  auto m = std::make_shared<TetMesh>(path);
  FieldSet pf, cf;
  size_t skipped = 0;
  std::unordered_map<int64_t, int32_t> global_ids;
  vtkMultiBlockDataSet* mb = r->GetOutput();
  auto it = vtkSmartPointer<vtkCompositeDataIterator>::Take(mb->NewIterator());
  for (it->InitTraversal(); !it->IsDoneWithTraversal(); it->GoToNextItem())
    append_grid(vtkUnstructuredGrid::SafeDownCast(it->GetCurrentDataObject()), *m, pf, cf, skipped, &global_ids, path);
  return finish(m, pf, cf, skipped, path);
}
}  // namespace

void register_vtk_mesh_formats(FormatRegistry& r) {
  r.add(MeshFormat{"vtu", {".vtu"}, "VTK XML unstructured grid (through VTK)", nullptr, read_vtu});
  r.add(MeshFormat{"vtk-legacy-ug",
                   {".vtk"},
                   "legacy VTK UNSTRUCTURED_GRID, ASCII or binary (through VTK)",
                   legacy_is_unstructured,
                   read_legacy});
  r.add(MeshFormat{"exodus", {".ex2", ".exo", ".e"}, "Exodus II (through VTK)", nullptr, read_exodus});
  r.add(MeshFormat{
      "pvtu", {".pvtu"}, "VTK parallel XML unstructured grid, pieces merged (through VTK)", nullptr, read_pvtu});
  r.add(MeshFormat{
      "vtm", {".vtm"}, "VTK XML multiblock of unstructured grids, merged (through VTK)", vtm_is_mesh, read_vtm});
  r.add(
      MeshFormat{"vtkhdf", {".vtkhdf", ".hdf"}, "VTKHDF unstructured grid (through VTK)", vtkhdf_is_mesh, read_vtkhdf});
}

}  // namespace optivol

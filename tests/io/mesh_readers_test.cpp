// Mesh readers on real files (mayavi2's fire_ug.vtu and disk_out_ref.ex2, both
// hexahedral) against references computed by VTK's own filters on the
// original cells (scripts/derive-formats.py).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/util/mapped_file.h"
#include "test_util.h"

namespace optivol {
namespace {

std::string data(const std::string& name) { return test::data_dir() + "/" + name; }

void check_against_reference(const std::string& file, const std::string& ref_file) {
  SCOPED_TRACE(file);
  ASSERT_TRUE(std::ifstream(data(ref_file)).good()) << "run scripts/fetch-data.sh";
  const auto ref = nlohmann::json::parse(read_text_file(data(ref_file)));
  const auto m = read_mesh(data(file));
  const size_t cells = ref["cells"].get<size_t>();
  // All cells are hexahedra: each becomes 6 tets (Dompierre's minimal split,
  // no new points), so disk_out_ref's 7472 become 44,832.
  EXPECT_EQ(m->input_cells(), cells);
  EXPECT_EQ(m->tets.size(), 6 * cells);
  EXPECT_EQ(m->points.size(), ref["points"].get<size_t>());
  // Conforming split: the boundary is exactly the 2 triangles of each outer quad
  // VTK's surface filter finds; any mismatch of diagonals between neighbours
  // would add boundary faces.
  EXPECT_EQ(m->boundary_faces(), ref["boundary_triangles"].get<size_t>());
  EXPECT_EQ(m->quality().degenerate, 0u);
  // The tets fill the cells: total volume within 1e-3 of VTK's cell volumes
  // (the bound covers slightly non-planar hexahedron faces, which the two
  // decompositions cut differently).
  double v = 0;
  for (const auto& t : m->tets)
    v += std::fabs(TetMesh::signed_volume(m->points[t[0]], m->points[t[1]], m->points[t[2]], m->points[t[3]]));
  EXPECT_NEAR(v, ref["volume"].get<double>(), 1e-3 * ref["volume"].get<double>());
  // Every point field with its range.
  for (auto it = ref["ranges"].begin(); it != ref["ranges"].end(); ++it) {
    const MeshField* f = nullptr;
    for (const auto& g : m->fields)
      if (g.name == it.key()) f = &g;
    ASSERT_NE(f, nullptr) << "field " << it.key();
    float lo = 1e30f, hi = -1e30f;
    for (float x : f->values) {
      lo = std::fmin(lo, x);
      hi = std::fmax(hi, x);
    }
    EXPECT_NEAR(lo, it.value()[0].get<double>(), 1e-6 * (1 + std::fabs(it.value()[0].get<double>()))) << it.key();
    EXPECT_NEAR(hi, it.value()[1].get<double>(), 1e-6 * (1 + std::fabs(it.value()[1].get<double>()))) << it.key();
  }
}

TEST(MeshReaders, FireUgVtu) { check_against_reference("fire_ug.vtu", "fire_ug_reference.json"); }

TEST(MeshReaders, DiskOutRefExodus) { check_against_reference("disk_out_ref.ex2", "disk_out_ref_reference.json"); }

TEST(MeshReaders, OpenDxHyper) {
  // dxsamples' hyper.dx, native tetrahedra, against numpy's reading of the same
  // binary arrays and its own count of faces met once.
  ASSERT_TRUE(std::ifstream(data("hyper_reference.json")).good()) << "run scripts/fetch-data.sh";
  const auto ref = nlohmann::json::parse(read_text_file(data("hyper_reference.json")));
  const auto m = read_mesh(data("hyper.dx"));
  EXPECT_EQ(m->points.size(), ref["points"].get<size_t>());
  EXPECT_EQ(m->tets.size(), ref["tets"].get<size_t>());
  EXPECT_EQ(m->boundary_faces(), ref["boundary_faces"].get<size_t>());
  ASSERT_FALSE(m->fields.empty());
  EXPECT_EQ(m->fields[0].name, "function");
  const auto [lo, hi] = std::minmax_element(m->fields[0].values.begin(), m->fields[0].values.end());
  EXPECT_EQ(*lo, ref["function_range"][0].get<float>());
  EXPECT_EQ(*hi, ref["function_range"][1].get<float>());
  // A header that promises more bytes than the file holds.
  std::string bytes = read_text_file(data("hyper.dx"));
  const std::string p = ::testing::TempDir() + "/short.dx";
  std::ofstream(p, std::ios::binary) << bytes.substr(0, bytes.size() - 5000);
  try {
    read_mesh(p);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("short.dx"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("past the end"), std::string::npos) << e.what();
  }
}

TEST(MeshReaders, FormatSniffingAndBadFiles) {
  EXPECT_FALSE(is_mesh_file(data("heart.vtk")));  // legacy image data stays a volume
  EXPECT_TRUE(is_mesh_file(data("fire_ug.vtu")));
  const std::string full = read_text_file(data("fire_ug.vtu"));
  const std::string p = ::testing::TempDir() + "/truncated.vtu";
  std::ofstream(p, std::ios::binary) << full.substr(0, full.size() / 3);
  try {
    read_mesh(p);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated.vtu"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace optivol

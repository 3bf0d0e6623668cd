// Mesh readers on real files (mayavi2's fire_ug.vtu and disk_out_ref.ex2, both
// hexahedral) against references computed by VTK's own filters on the
// original cells (scripts/derive-formats.py).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "json_file.h"
#include "optivol/bulk_allocator.h"
#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/util/mapped_file.h"
#include "test_util.h"

namespace optivol {
namespace {

using test::data;

// `tol`: relative tolerance of field values (1e-6: float rounding; text
// writers that print 6 significant digits need 1e-5).
void check_against_reference(const std::string& file, const std::string& ref_file, double tol = 1e-6) {
  SCOPED_TRACE(file);
  ASSERT_TRUE(std::ifstream(data(ref_file)).good()) << "run scripts/fetch-data.sh";
  const auto ref = test::json_file(data(ref_file));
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
    EXPECT_NEAR(lo, it.value()[0].get<double>(), tol * (1 + std::fabs(it.value()[0].get<double>()))) << it.key();
    EXPECT_NEAR(hi, it.value()[1].get<double>(), tol * (1 + std::fabs(it.value()[1].get<double>()))) << it.key();
  }
}

TEST(MeshReaders, FireUgVtu) { check_against_reference("fire_ug.vtu", "fire_ug_reference.json"); }

// The same mesh written by independent writers (scripts/derive-formats.py):
// VTK's legacy writer (ASCII, and binary, which the legacy format stores
// big-endian) and meshio's Gmsh writers (2.2 and 4.1, ASCII and binary, point
// fields as $NodeData: the vector uvw arrives as its magnitude).
TEST(MeshReaders, FireUgLegacyVtk) {
  check_against_reference("fire_ug_ascii.vtk", "fire_ug_reference.json", 1e-5);
  check_against_reference("fire_ug_binary.vtk", "fire_ug_reference.json");
}

TEST(MeshReaders, FireUgGmsh) {
  for (const char* f : {"fire_ug_v22.msh", "fire_ug_v22_binary.msh", "fire_ug_v41.msh", "fire_ug_v41_binary.msh"})
    check_against_reference(f, "fire_ug_reference.json");
}

TEST(MeshReaders, GmshBadFiles) {
  // Truncated binary data, a lying node count, and an element naming a node
  // that does not exist: each an error naming the file, never a crash.
  const std::string bin = read_text_file(data("fire_ug_v41_binary.msh"));
  const std::string t1 = ::testing::TempDir() + "/short.msh";
  std::ofstream(t1, std::ios::binary) << bin.substr(0, bin.size() / 2);
  const std::string ascii = read_text_file(data("fire_ug_v22.msh"));
  const std::string t2 = ::testing::TempDir() + "/lying.msh";
  {
    std::string s = ascii;
    const size_t p = s.find("$Nodes\n12323\n");
    ASSERT_NE(p, std::string::npos);
    s.replace(p, 13, "$Nodes\n99999");
    std::ofstream(t2, std::ios::binary) << s;
  }
  const std::string t3 = ::testing::TempDir() + "/dangling.msh";
  std::ofstream(t3) << "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 0 1 0\n$EndNodes\n"
                       "$Elements\n1\n1 4 0 1 2 3 7\n$EndElements\n";
  for (const auto& [path, what] :
       {std::pair<std::string, std::string>{t1, "past the end"}, {t2, "short.msh"}, {t3, "node 7"}}) {
    try {
      read_mesh(path);
      ADD_FAILURE() << "expected an error for " << path;
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      if (path != t2) {
        EXPECT_NE(msg.find(what), std::string::npos) << msg;
      }
    }
  }
}

TEST(MeshReaders, DiskOutRefExodus) { check_against_reference("disk_out_ref.ex2", "disk_out_ref_reference.json"); }

// The same mesh partitioned by VTK's writers (scripts/derive-vtk-formats.py):
// a .pvtu of two pieces and a .vtm of two blocks, each piece keeping its own
// copy of the shared faces' points. Merged, they must be disk_out_ref again:
// the same points (the copies merged), cells, boundary (no internal faces
// left between the pieces), volume and fields.
TEST(MeshReaders, PartitionedPvtuAndMultiblockMergeIntoTheWholeMesh) {
  check_against_reference("vtkformats/disk_2pieces.pvtu", "disk_out_ref_reference.json");
  check_against_reference("vtkformats/disk_blocks.vtm", "disk_out_ref_reference.json");
}

// VTKHDF unstructured grid (written with h5py by VTK's published layout):
// counts, boundary and the two fields it holds.
TEST(MeshReaders, VtkHdfUnstructuredGrid) {
  ASSERT_TRUE(std::ifstream(data("vtkformats/disk.vtkhdf")).good()) << "run scripts/fetch-data.sh";
  const auto ref = test::json_file(data("disk_out_ref_reference.json"));
  const auto m = read_mesh(data("vtkformats/disk.vtkhdf"));
  EXPECT_EQ(m->points.size(), ref["points"].get<size_t>());
  EXPECT_EQ(m->input_cells(), ref["cells"].get<size_t>());
  EXPECT_EQ(m->boundary_faces(), ref["boundary_triangles"].get<size_t>());
  for (const char* name : {"Temp", "V_magnitude"}) {
    const MeshField* f = nullptr;
    for (const auto& g : m->fields)
      if (g.name == name) f = &g;
    ASSERT_NE(f, nullptr) << name;
    const auto [lo, hi] = std::minmax_element(f->values.begin(), f->values.end());
    EXPECT_NEAR(*lo, ref["ranges"][name][0].get<double>(), 1e-6 * (1 + std::fabs(*lo))) << name;
    EXPECT_NEAR(*hi, ref["ranges"][name][1].get<double>(), 1e-6 * (1 + std::fabs(*hi))) << name;
  }
  // The vector's components as fields of their own.
  size_t comps = 0;
  for (const auto& g : m->fields) comps += g.name == "V:0" || g.name == "V:1" || g.name == "V:2";
  EXPECT_EQ(comps, 3u);
}

TEST(MeshReaders, OpenDxHyper) {
  // dxsamples' hyper.dx, native tetrahedra, against numpy's reading of the same
  // binary arrays and its own count of faces met once.
  ASSERT_TRUE(std::ifstream(data("hyper_reference.json")).good()) << "run scripts/fetch-data.sh";
  const auto ref = test::json_file(data("hyper_reference.json"));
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

TEST(MeshReaders, OpenDxInlineTextArrays) {
  // dxsamples' irregular.dx: positions, connections and data as "data
  // follows" text, against Python's own split of the same text.
  ASSERT_TRUE(std::ifstream(data("irregular_reference.json")).good()) << "run scripts/fetch-data.sh";
  const auto ref = test::json_file(data("irregular_reference.json"));
  const auto m = read_mesh(data("irregular.dx"));
  EXPECT_EQ(m->points.size(), ref["points"].get<size_t>());
  EXPECT_EQ(m->tets.size(), ref["tets"].get<size_t>());
  EXPECT_EQ(m->boundary_faces(), ref["boundary_faces"].get<size_t>());
  ASSERT_EQ(m->fields.size(), 1u);
  const auto [lo, hi] = std::minmax_element(m->fields[0].values.begin(), m->fields[0].values.end());
  EXPECT_FLOAT_EQ(*lo, ref["data_range"][0].get<float>());
  EXPECT_FLOAT_EQ(*hi, ref["data_range"][1].get<float>());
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

// The mesh readers check what they are about to copy against the memory
// limit before they allocate it: Gmsh's node count (12 bytes a node), VTK's
// points and cells (20 bytes a point, 80 a cell); OpenDX's binary arrays
// (bounded by its file's bytes) when the mesh is finalized. Under a 64 KiB
// limit each real mesh is refused naming its file and what it needed, and
// read without it.
TEST(MeshReaders, CopiesOverTheMemoryLimitAreRefusedBeforeTheyAreMade) {
  for (const char* f : {"fire_ug_v41.msh", "fire_ug_v22_binary.msh", "fire_ug.vtu", "hyper.dx"}) {
    SCOPED_TRACE(f);
    set_memory_limit(size_t(64) << 10);
    try {
      read_mesh(data(f));
      ADD_FAILURE() << "read under 64 KiB";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(data(f) + ": needs ", 0), 0u) << m;
      EXPECT_NE(m.find("memory limit of 65536 bytes"), std::string::npos) << m;
      const std::string what = std::string(f).find(".msh") != std::string::npos ? "for its 12323 nodes"
                               : std::string(f).find(".vtu") != std::string::npos
                                   ? "for its 12323 points and 10462 cells"
                                   : "for its 8000 points, 34295 tetrahedra and 2 fields";
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
    set_memory_limit(0);
    EXPECT_GT(read_mesh(data(f))->tets.size(), 1000u);
  }
}

}  // namespace
}  // namespace optivol

// Tetrahedral meshes: conforming splits, adjacency, quality (field/tet_mesh.h).
#include "optivol/field/tet_mesh.h"

#include <gtest/gtest.h>

#include <random>

#include "optivol/bulk_allocator.h"
#include "optivol/error.h"
#include "optivol/render/mesh_renderer.h"

namespace optivol {
namespace {

// Points of an (n+1)^3 lattice over the unit cube; id(i, j, k).
struct Lattice {
  int n;
  int32_t id(int i, int j, int k) const { return i + (n + 1) * (j + (n + 1) * k); }
  void fill(TetMesh& m) const {
    for (int k = 0; k <= n; ++k)
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) m.points.push_back(Vec3(float(i), float(j), float(k)) / float(n));
  }
  // VTK hexahedron order of cube (i, j, k).
  std::array<int32_t, 8> hex(int i, int j, int k) const {
    return {id(i, j, k),     id(i + 1, j, k),     id(i + 1, j + 1, k),     id(i, j + 1, k),
            id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
  }
};

double total_volume(const TetMesh& m) {
  double v = 0;
  for (const auto& t : m.tets)
    v += std::fabs(TetMesh::signed_volume(m.points[t[0]], m.points[t[1]], m.points[t[2]], m.points[t[3]]));
  return v;
}

void expect_symmetric_adjacency(const TetMesh& m) {
  const auto& nb = m.neighbors();
  for (size_t t = 0; t < nb.size(); ++t)
    for (int f = 0; f < 4; ++f) {
      const int32_t o = nb[t][f];
      if (o < 0) continue;
      int back = 0;
      for (int g = 0; g < 4; ++g) back += nb[size_t(o)][g] == int32_t(t);
      ASSERT_EQ(back, 1) << "tet " << t << " face " << f;
    }
}

TEST(TetMesh, KuhnTetrahedralisedGridIsConforming) {
  // 6 tets per cube along the main diagonal (Kuhn): conforming, so the only
  // boundary faces are the 2 triangles of each of the 6 n^2 outer squares.
  const int n = 4;
  Lattice L{n};
  TetMesh m("kuhn");
  L.fill(m);
  const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const auto& p : perm) {
          int c[3] = {i, j, k};
          std::array<int32_t, 4> t;
          t[0] = L.id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            c[p[s]]++;
            t[size_t(s + 1)] = L.id(c[0], c[1], c[2]);
          }
          m.add_tetrahedron(t);
        }
  m.finalize();
  EXPECT_EQ(m.boundary_faces(), size_t(12 * n * n));
  EXPECT_NEAR(total_volume(m), 1.0, 1e-6);
  EXPECT_EQ(m.quality().degenerate, 0u);
  EXPECT_GT(m.quality().positive, 0u);  // Kuhn tets come in both orientations
  EXPECT_GT(m.quality().negative, 0u);
  expect_symmetric_adjacency(m);
}

TEST(TetMesh, MixedHexWedgePyramidSplitsAreConforming) {
  // Each cube is at random a hexahedron, two wedges, or six pyramids around a
  // centre point. The smallest-index diagonal rule must cut every shared quad
  // face the same way from both sides, or finalize() finds a face with one tet
  // on a side (more boundary faces) or an overlap.
  const int n = 5;
  Lattice L{n};
  TetMesh m("mixed");
  L.fill(m);
  std::mt19937 rng(11);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const auto h = L.hex(i, j, k);
        switch (rng() % 3) {
          case 0: m.add_hexahedron(h); break;
          case 1:  // two wedges: split the cube along the (0,2,6,4) plane
            m.add_wedge({h[0], h[1], h[2], h[4], h[5], h[6]});
            m.add_wedge({h[0], h[2], h[3], h[4], h[6], h[7]});
            break;
          default: {  // six pyramids with apex at the cube centre
            const int32_t c = int32_t(m.points.size());
            m.points.push_back((m.points[h[0]] + m.points[h[6]]) * 0.5f);
            const int q[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
            for (const auto& f : q) m.add_pyramid({h[f[0]], h[f[1]], h[f[2]], h[f[3]], c});
          }
        }
      }
  m.finalize();
  EXPECT_EQ(m.boundary_faces(), size_t(12 * n * n));
  EXPECT_NEAR(total_volume(m), 1.0, 1e-5);
  EXPECT_EQ(m.quality().degenerate, 0u);
  expect_symmetric_adjacency(m);
}

TEST(TetMesh, SplitsAddNoPointsAndCellFieldsExpand) {
  // The minimal split adds no point, so point fields are untouched, and a
  // per-hexahedron field reaches each of its 6 tets.
  const int n = 2;
  Lattice L{n};
  TetMesh m("fields");
  L.fill(m);
  MeshField f{"lin", false, {}};
  for (const Vec3& p : m.points) f.values.push_back(1 + p.x + 2 * p.y - 3 * p.z);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) m.add_hexahedron(L.hex(i, j, k));
  m.fields.push_back(f);
  const std::vector<float> per_hex = {0, 1, 2, 3, 4, 5, 6, 7};
  m.fields.push_back({"cell", true, m.expand_cell_field(per_hex)});
  m.finalize();
  ASSERT_EQ(m.tets.size(), size_t(6 * 8));
  ASSERT_EQ(m.points.size(), size_t(27));
  const auto& v = m.fields[0].values;
  ASSERT_EQ(v.size(), m.points.size());
  for (size_t p = 0; p < m.points.size(); ++p)
    EXPECT_NEAR(v[p], 1 + m.points[p].x + 2 * m.points[p].y - 3 * m.points[p].z, 1e-6) << p;
  EXPECT_EQ(m.fields[1].values[6 * 5 + 3], 5.0f);  // tets 30..35 come from hexahedron 5
  EXPECT_EQ(m.fields[1].values[6 * 5 + 6], 6.0f);
}

TEST(TetMesh, BadMeshesAreReported) {
  TetMesh m("bad.vtu");
  m.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(1, 1, 1)};
  m.add_tetrahedron({0, 1, 2, 3});
  m.add_tetrahedron({0, 1, 2, 4});
  m.add_tetrahedron({0, 1, 2, 5});  // a third tet on face (0, 1, 2)
  try {
    m.finalize();
    FAIL() << "expected a non-conforming error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.vtu: non-conforming mesh: the face (0, 1, 2) is shared by 3"),
              std::string::npos)
        << e.what();
  }
  TetMesh d("dangling.vtu");
  d.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  d.add_tetrahedron({0, 1, 2, 7});
  EXPECT_THROW(d.finalize(), Error);
  TetMesh z("flat");
  z.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0), Vec3(0, 0, 1)};
  z.add_tetrahedron({0, 1, 2, 3});  // all four in z = 0: zero volume
  z.add_tetrahedron({0, 2, 1, 4});  // negative orientation
  z.finalize();
  EXPECT_EQ(z.quality().degenerate, 1u);
  EXPECT_EQ(z.quality().negative, 1u);
}

// The face adjacency's working set (4 faces of 20 bytes and 4 neighbour
// indices a tet: 96 bytes) is checked against the memory limit before it is
// allocated: 6000 Kuhn tets (576,000 bytes) pass 1 MiB and are refused
// under 512 KiB, naming the mesh, the count and the limit.
TEST(TetMesh, AdjacencyOverTheMemoryLimitIsRefusedBeforeItIsBuilt) {
  const Lattice l{10};
  auto mesh = [&] {
    TetMesh m("lattice.msh");
    l.fill(m);
    for (int k = 0; k < l.n; ++k)
      for (int j = 0; j < l.n; ++j)
        for (int i = 0; i < l.n; ++i) m.add_hexahedron(l.hex(i, j, k));
    return m;
  };
  TetMesh small = mesh();
  ASSERT_EQ(small.tets.size(), 6000u);
  set_memory_limit(size_t(512) << 10);
  try {
    small.finalize();
    ADD_FAILURE() << "576,000 bytes of adjacency passed a 512 KiB limit";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("lattice.msh: needs 576000 bytes more for the face adjacency of its 6000 tetrahedra", 0), 0u)
        << m;
    EXPECT_NE(m.find("memory limit of 524288 bytes"), std::string::npos) << m;
  }
  set_memory_limit(size_t(1) << 20);
  TetMesh fits = mesh();
  fits.finalize();
  EXPECT_EQ(fits.neighbors().size(), 6000u);
  set_memory_limit(0);
}

// A finalized mesh's arrays and a renderer's records count against the
// memory limit while they live (MemoryCharge): memory_in_use() grows by
// exactly their bytes (points 12, tets 16, source cells 4, neighbours 16 a
// tet; the renderer's bytes()) and falls back when they go; a renderer whose
// set-up (68 bytes a tet, 36 a point) would pass the limit is refused before
// it is built, naming the mesh.
TEST(TetMesh, MeshesAndTheirRenderersCountAgainstTheMemoryLimit) {
  const Lattice l{10};
  auto mesh = [&] {
    auto m = std::make_shared<TetMesh>("lattice.msh");
    l.fill(*m);
    for (int k = 0; k < l.n; ++k)
      for (int j = 0; j < l.n; ++j)
        for (int i = 0; i < l.n; ++i) m->add_hexahedron(l.hex(i, j, k));
    m->fields.push_back({"f", false, std::vector<float>(m->points.size(), 1.0f)});
    return m;
  };
  const size_t before = memory_in_use();
  size_t mesh_bytes = 0;
  {
    auto m = mesh();
    EXPECT_EQ(memory_in_use(), before);  // not counted until finalized
    m->finalize();
    mesh_bytes = m->points.size() * 12 + m->tets.size() * 16 + m->source_cell().size() * 4 +
                 m->neighbors().size() * 16 + m->points.size() * 4;
    EXPECT_EQ(m->points.size(), 1331u);
    EXPECT_EQ(memory_in_use() - before, mesh_bytes);
    EXPECT_GT(mesh_bytes, 6000u * 32);
    {
      const MeshRenderer r(m, 1);
      EXPECT_GT(r.bytes(), 6000u * 32);  // a 32-byte record a tet at least
      EXPECT_EQ(memory_in_use() - before, mesh_bytes + r.bytes());
    }
    EXPECT_EQ(memory_in_use() - before, mesh_bytes);
  }
  EXPECT_EQ(memory_in_use(), before);
  // A limit that the mesh fits but the renderer's set-up does not.
  auto m = mesh();
  m->finalize();
  const size_t setup = 6000 * 68 + 1331 * 36;
  set_memory_limit(memory_in_use() + setup - 1);
  try {
    const MeshRenderer r(m, 1);
    ADD_FAILURE() << "the renderer's set-up passed the limit";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(
        msg.rfind(
            "lattice.msh: needs " + format_bytes(setup) + " more for the renderer's records of its 6000 tetrahedra", 0),
        0u)
        << msg;
  }
  set_memory_limit(memory_in_use() + setup);
  EXPECT_NO_THROW(MeshRenderer(m, 1));
  set_memory_limit(0);
}

}  // namespace
}  // namespace optivol

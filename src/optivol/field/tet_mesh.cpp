#include "optivol/field/tet_mesh.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "optivol/bulk_allocator.h"
#include "optivol/error.h"

namespace optivol {

namespace {
// The two triangles of quad (a, b, c, d) (cyclic order), cut along the
// diagonal through its smallest point index so that both cells sharing the
// face cut it the same way.
void split_quad(int32_t a, int32_t b, int32_t c, int32_t d, std::vector<std::array<int32_t, 3>>& out) {
  if (std::min(a, c) < std::min(b, d)) {
    out.push_back({a, b, c});
    out.push_back({a, c, d});
  } else {
    out.push_back({a, b, d});
    out.push_back({b, c, d});
  }
}
}  // namespace

double TetMesh::signed_volume(Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
  const double ux = b.x - a.x, uy = b.y - a.y, uz = b.z - a.z;
  const double vx = c.x - a.x, vy = c.y - a.y, vz = c.z - a.z;
  const double wx = d.x - a.x, wy = d.y - a.y, wz = d.z - a.z;
  return (ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx)) / 6.0;
}

void TetMesh::add_cone(const int32_t* v, int n, const std::vector<std::array<int, 4>>& quads,
                       const std::vector<std::array<int, 3>>& tris) {
  for (int i = 0; i < n; ++i)
    if (v[i] < 0 || size_t(v[i]) >= points.size())
      fail(m_source, "cell " + std::to_string(m_cells) + " references point " + std::to_string(v[i]) +
                         ", but the mesh has " + std::to_string(points.size()) + " points");
  // Dompierre et al. (1999): cone from the cell's smallest-index point s over
  // the faces that do not contain it. The faces that do contain s are cut by
  // the diagonal through s (s is their smallest index), so they are unions of
  // the cone's side faces and the split reproduces the cell's boundary
  // triangulation: conforming with neighbours, no Steiner point.
  int32_t s = v[0];
  for (int i = 1; i < n; ++i) s = std::min(s, v[i]);
  std::vector<std::array<int32_t, 3>> far;
  for (const auto& q : quads)
    if (v[q[0]] != s && v[q[1]] != s && v[q[2]] != s && v[q[3]] != s)
      split_quad(v[q[0]], v[q[1]], v[q[2]], v[q[3]], far);
  for (const auto& t : tris)
    if (v[t[0]] != s && v[t[1]] != s && v[t[2]] != s) far.push_back({v[t[0]], v[t[1]], v[t[2]]});
  for (const auto& f : far) {
    tets.push_back({f[0], f[1], f[2], s});
    m_source_cell.push_back(m_cells);
  }
  ++m_cells;
}

void TetMesh::add_pyramid(const std::array<int32_t, 5>& v) {
  // VTK_PYRAMID: base quad 0-3, apex 4.
  add_cone(v.data(), 5, {{0, 1, 2, 3}}, {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}});
}

void TetMesh::add_wedge(const std::array<int32_t, 6>& v) {
  // VTK_WEDGE: triangles (0,1,2), (3,4,5); quads (0,1,4,3), (1,2,5,4), (2,0,3,5).
  add_cone(v.data(), 6, {{0, 1, 4, 3}, {1, 2, 5, 4}, {2, 0, 3, 5}}, {{0, 1, 2}, {3, 4, 5}});
}

void TetMesh::add_hexahedron(const std::array<int32_t, 8>& v) {
  // VTK_HEXAHEDRON: bottom 0-3, top 4-7.
  add_cone(v.data(), 8, {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}}, {});
}

std::vector<float> TetMesh::expand_cell_field(const std::vector<float>& per_input_cell) const {
  if (per_input_cell.size() != size_t(m_cells))
    fail(m_source, "a cell field has " + std::to_string(per_input_cell.size()) + " values for " +
                       std::to_string(m_cells) + " cells");
  std::vector<float> out(tets.size());
  for (size_t t = 0; t < tets.size(); ++t) out[t] = per_input_cell[size_t(m_source_cell[t])];
  return out;
}

void TetMesh::finalize() {
  const auto t0 = std::chrono::steady_clock::now();
  const size_t np = points.size();
  for (size_t t = 0; t < tets.size(); ++t)
    for (int32_t p : tets[t])
      if (p < 0 || size_t(p) >= np)
        fail(m_source, "tet " + std::to_string(t) + " references point " + std::to_string(p) + ", but the mesh has " +
                           std::to_string(np) + " points");
  for (const Vec3& p : points)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) fail(m_source, "a point is not finite");
  for (MeshField& f : fields) {
    if (f.per_cell) {
      if (f.values.size() != tets.size())
        fail(m_source, "cell field '" + f.name + "' has " + std::to_string(f.values.size()) + " values for " +
                           std::to_string(tets.size()) + " tets");
      continue;
    }
    if (f.values.size() != np)
      fail(m_source, "point field '" + f.name + "' has " + std::to_string(f.values.size()) + " values for " +
                         std::to_string(np) + " points");
    for (float v : f.values)
      if (!std::isfinite(v)) fail(m_source, "field '" + f.name + "' holds a NaN or infinite value");
  }

  // The mesh's arrays count against the memory limit from here on (a reader
  // has checked what it was about to read against it, and its file's bytes
  // bound them); then the adjacency, and what is kept of it.
  size_t field_bytes = 0;
  for (const MeshField& f : fields) field_bytes += f.values.size() * sizeof(float);
  const size_t data_bytes = points.size() * sizeof(Vec3) + tets.size() * sizeof(tets[0]) + field_bytes +
                            m_source_cell.size() * sizeof(int32_t);
  m_charge.set(0);  // a mesh finalized again: its old count goes before the new check
  m_charge = MemoryCharge(m_source,
                          "its " + std::to_string(points.size()) + " points, " + std::to_string(tets.size()) +
                              " tetrahedra and " + std::to_string(fields.size()) + " fields",
                          data_bytes);
  // Face adjacency by sorting the 4n faces on their sorted point triples:
  // O(n log n), deterministic. Faces met once are boundary, twice interior.
  struct Face {
    std::array<int32_t, 3> key;
    int32_t tet;
    int8_t local;  // the face opposite vertex `local`
  };
  // Its working set (four faces and four neighbours a tet) is checked
  // against the memory limit before it is allocated.
  check_memory(m_source, "the face adjacency of its " + std::to_string(tets.size()) + " tetrahedra",
               tets.size() * (4 * sizeof(Face) + sizeof(m_neighbors[0])));
  std::vector<Face> faces;
  faces.reserve(tets.size() * 4);
  for (size_t t = 0; t < tets.size(); ++t)
    for (int i = 0; i < 4; ++i) {
      std::array<int32_t, 3> k;
      for (int j = 0, m = 0; j < 4; ++j)
        if (j != i) k[size_t(m++)] = tets[t][size_t(j)];
      std::sort(k.begin(), k.end());
      faces.push_back({k, int32_t(t), int8_t(i)});
    }
  std::sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) { return a.key < b.key; });
  m_neighbors.assign(tets.size(), {-1, -1, -1, -1});
  m_boundary_faces = 0;
  for (size_t i = 0; i < faces.size();) {
    size_t j = i + 1;
    while (j < faces.size() && faces[j].key == faces[i].key) ++j;
    if (j - i == 1) {
      ++m_boundary_faces;
    } else if (j - i == 2) {
      m_neighbors[size_t(faces[i].tet)][size_t(faces[i].local)] = faces[i + 1].tet;
      m_neighbors[size_t(faces[i + 1].tet)][size_t(faces[i + 1].local)] = faces[i].tet;
    } else {
      const auto& k = faces[i].key;
      fail(m_source, "non-conforming mesh: the face (" + std::to_string(k[0]) + ", " + std::to_string(k[1]) + ", " +
                         std::to_string(k[2]) + ") is shared by " + std::to_string(j - i) + " tets");
    }
    i = j;
  }

  m_charge.set(data_bytes + m_neighbors.size() * sizeof(m_neighbors[0]));

  m_quality = {};
  for (const auto& t : tets) {
    const Vec3 a = points[size_t(t[0])], b = points[size_t(t[1])], c = points[size_t(t[2])], d = points[size_t(t[3])];
    const double v = signed_volume(a, b, c, d);
    double l = 0;
    const Vec3 e[6] = {b - a, c - a, d - a, c - b, d - b, d - c};
    for (const Vec3& x : e) l = std::max(l, double(length(x)));
    if (std::fabs(v) <= 1e-9 * l * l * l)
      ++m_quality.degenerate;
    else if (v > 0)
      ++m_quality.positive;
    else
      ++m_quality.negative;
  }
  m_finalize_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace optivol

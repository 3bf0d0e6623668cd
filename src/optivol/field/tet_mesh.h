// Tetrahedral meshes (survey §2.3; issue 3): the host owner. Points, tets
// (four point indices each, either orientation), named point or cell fields,
// and, after finalize(), face adjacency, boundary faces and a quality count.
// Hexahedra, wedges and pyramids are split into tetrahedra as they are added,
// conformingly and without new points: every quadrilateral face is cut along
// the diagonal through its smallest point index, a rule neighbouring cells
// agree on, and the cell is coned from its smallest-index point.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "optivol/bulk_allocator.h"
#include "optivol/core/vec.h"

namespace optivol {

struct MeshField {
  std::string name;
  bool per_cell = false;      // one value per tet (else per point)
  std::vector<float> values;  // per point or per tet
};

struct MeshQuality {
  size_t positive = 0;    // signed volume > 0
  size_t negative = 0;    // < 0 (both orientations occur in real files; both work)
  size_t degenerate = 0;  // |volume| below 1e-9 of the cube of its longest edge
};

class TetMesh {
 public:
  explicit TetMesh(std::string source = "mesh") : m_source(std::move(source)) {}

  std::vector<Vec3> points;
  std::vector<std::array<int32_t, 4>> tets;
  std::vector<MeshField> fields;

  void add_tetrahedron(const std::array<int32_t, 4>& v) {
    tets.push_back(v);
    m_source_cell.push_back(m_cells++);
  }
  // VTK vertex order (VTK_PYRAMID, VTK_WEDGE, VTK_HEXAHEDRON): 2, 3 and 6
  // tets (the minimal split of Dompierre et al. 1999 without Steiner points).
  void add_pyramid(const std::array<int32_t, 5>& v);
  void add_wedge(const std::array<int32_t, 6>& v);
  void add_hexahedron(const std::array<int32_t, 8>& v);
  // The input cell (in order of the add_* calls) each tet came from, and a
  // field given per input cell expanded to one value per tet.
  const std::vector<int32_t>& source_cell() const { return m_source_cell; }
  std::vector<float> expand_cell_field(const std::vector<float>& per_input_cell) const;

  // Checks indices (dangling ones name the tet), builds adjacency and counts
  // quality; throws optivol::Error naming the source for non-conforming faces
  // (a face shared by more than two tets) or bad indices.
  void finalize();

  // neighbor(t)[i]: the tet across the face opposite vertex i, or -1 on the boundary.
  const std::vector<std::array<int32_t, 4>>& neighbors() const { return m_neighbors; }
  size_t boundary_faces() const { return m_boundary_faces; }
  const MeshQuality& quality() const { return m_quality; }
  // Wall time of the last finalize() (adjacency, checks, quality).
  double finalize_seconds() const { return m_finalize_seconds; }
  const std::string& source() const { return m_source; }
  // Input cells without volume (points, lines, surfaces) that a reader skipped.
  size_t skipped_cells() const { return m_skipped; }
  void set_skipped_cells(size_t n) { m_skipped = n; }
  size_t input_cells() const { return size_t(m_cells); }
  static double signed_volume(Vec3 a, Vec3 b, Vec3 c, Vec3 d);

 private:
  // One tet from the smallest-index point of v[0..n) to each boundary triangle
  // of the cell that does not contain it (quads cut by the smallest-index diagonal).
  void add_cone(const int32_t* v, int n, const std::vector<std::array<int, 4>>& quads,
                const std::vector<std::array<int, 3>>& tris);
  std::string m_source;
  std::vector<std::array<int32_t, 4>> m_neighbors;
  std::vector<int32_t> m_source_cell;
  int32_t m_cells = 0;
  size_t m_boundary_faces = 0;
  size_t m_skipped = 0;
  double m_finalize_seconds = 0;
  MeshQuality m_quality;
  MemoryCharge m_charge;  // points, tets, fields and adjacency, counted once finalized
};

}  // namespace optivol

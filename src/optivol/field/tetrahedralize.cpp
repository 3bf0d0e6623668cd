#include "optivol/field/tetrahedralize.h"

#include "optivol/error.h"

namespace optivol {

std::shared_ptr<TetMesh> tetrahedralize(const Volume& v, GridSplit split, const std::string& field_name) {
  const auto& g = v.geometry();
  const int64_t nx = int64_t(g.dims[0]), ny = int64_t(g.dims[1]), nz = int64_t(g.dims[2]);
  if (nx < 2 || ny < 2 || nz < 2) fail(v.source(), "tetrahedralize: the grid needs at least 2 samples per axis");
  const int64_t cells = (nx - 1) * (ny - 1) * (nz - 1);
  if (cells * (split == GridSplit::Kuhn6 ? 6 : 5) > int64_t(INT32_MAX) || nx * ny * nz > int64_t(INT32_MAX))
    fail(v.source(), "tetrahedralize: the grid is too large for 32-bit tet indices");
  auto mesh = std::make_shared<TetMesh>(v.source() + " (tetrahedralized)");
  mesh->points.reserve(size_t(nx * ny * nz));
  const Affine3 place = g.index_to_world();  // rotations, flips and shear included
  MeshField f{field_name, false, {}};
  f.values.reserve(size_t(nx * ny * nz));
  for (int64_t k = 0; k < nz; ++k)
    for (int64_t j = 0; j < ny; ++j)
      for (int64_t i = 0; i < nx; ++i) {
        mesh->points.push_back(g.axis_aligned() ? g.origin + Vec3(float(i), float(j), float(k)) * g.spacing
                                                : place(Vec3(float(i), float(j), float(k))));
        f.values.push_back(v.value_at(size_t(i + nx * (j + ny * k))));
      }
  mesh->fields.push_back(std::move(f));
  auto id = [&](int64_t i, int64_t j, int64_t k) { return int32_t(i + nx * (j + ny * k)); };
  mesh->tets.reserve(size_t(cells) * (split == GridSplit::Kuhn6 ? 6 : 5));
  for (int64_t k = 0; k + 1 < nz; ++k)
    for (int64_t j = 0; j + 1 < ny; ++j)
      for (int64_t i = 0; i + 1 < nx; ++i) {
        // Corner b = dx + 2 dy + 4 dz.
        int32_t c[8];
        for (int b = 0; b < 8; ++b) c[b] = id(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
        if (split == GridSplit::Kuhn6) {
          // Paths 0 -> 7 along the three axes in each order.
          static const int path[6][2] = {{1, 3}, {1, 5}, {2, 3}, {2, 6}, {4, 5}, {4, 6}};
          for (const auto& p : path) mesh->add_tetrahedron({c[0], c[p[0]], c[p[1]], c[7]});
        } else if (((i + j + k) & 1) == 0) {
          mesh->add_tetrahedron({c[1], c[2], c[4], c[7]});
          mesh->add_tetrahedron({c[0], c[1], c[2], c[4]});
          mesh->add_tetrahedron({c[3], c[1], c[2], c[7]});
          mesh->add_tetrahedron({c[5], c[1], c[4], c[7]});
          mesh->add_tetrahedron({c[6], c[2], c[4], c[7]});
        } else {
          mesh->add_tetrahedron({c[0], c[3], c[5], c[6]});
          mesh->add_tetrahedron({c[1], c[0], c[3], c[5]});
          mesh->add_tetrahedron({c[2], c[0], c[3], c[6]});
          mesh->add_tetrahedron({c[4], c[0], c[5], c[6]});
          mesh->add_tetrahedron({c[7], c[3], c[5], c[6]});
        }
      }
  mesh->finalize();
  return mesh;
}

}  // namespace optivol

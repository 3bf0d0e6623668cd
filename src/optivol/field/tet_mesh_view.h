// The flat, GPU-portable view of a tetrahedral mesh that the walks
// (traverse/tet_walk.h), the mesh medium and the mesh shading read: tets with
// their neighbours, points with the rendered field, the boundary faces and
// the BVH over them (traverse/bvh.h builds it), filled by MeshRenderer::view.
#pragma once

#include <cstdint>

namespace optivol {

struct BvhNode;  // traverse/tet_walk.h

struct TetRecord {
  int32_t v[4];   // point ids
  int32_t nb[4];  // nb[i]: the tet across the face opposite v[i], or -1 (boundary)
};

struct MeshPoint {
  float x, y, z;
  float f;  // the rendered point field (unused for cell fields)
};

// A boundary face ordered so that its normal (b - a) x (c - a) points into its tet.
struct BoundaryFace {
  int32_t v[3];
  int32_t tet;
};

struct TetMeshView {
  const TetRecord* tets = nullptr;
  const MeshPoint* points = nullptr;
  const float* cell_scalar = nullptr;  // non-null: one value per tet (constant in the tet)
  const BoundaryFace* faces = nullptr;
  const BvhNode* nodes = nullptr;
  // Empty-space skipping: tets marked here are outside the walked region; the
  // faces toward them are boundary faces of that region, and `faces`/`nodes`
  // hold the region's boundary.
  const uint8_t* inactive = nullptr;
  // A perspective camera inside the mesh: the tet holding the eye (every ray
  // starts there), and its faces ordered to face into it; -1: outside.
  int32_t start_tet = -1;
  BoundaryFace start_faces[4] = {};
  int32_t ntets = 0;
  int32_t max_steps = 0;  // walk guard: a ray visits each tet at most about once
};

}  // namespace optivol

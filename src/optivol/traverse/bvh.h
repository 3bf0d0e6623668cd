// Host build of the BVH over a mesh's boundary faces (traverse/tet_walk.h
// queries it): binned surface-area heuristic, depth-first node order.
#pragma once

#include <vector>

#include "optivol/traverse/tet_walk.h"

namespace optivol {

struct BoundaryBvh {
  std::vector<BvhNode> nodes;
  std::vector<BoundaryFace> faces;  // reordered to the leaves
  int depth = 0;
};

// Sequential: milliseconds for 10^5 faces.
BoundaryBvh build_boundary_bvh(std::vector<BoundaryFace> faces, const std::vector<Vec3>& points);

}  // namespace optivol

// Regular grids cut into conforming tetrahedra, for tests that compare the
// mesh and grid renderers on the same field and for mesh benchmarks:
//  - Kuhn (6 per cell): each cube along its main diagonal, the same in every cell;
//  - alternating (5 per cell): a central tet and four corners, mirrored in
//    cells of odd i + j + k so that the face diagonals of neighbours agree.
// Both reproduce a linear field exactly, since each tet interpolates its four
// grid points linearly.
#pragma once

#include <memory>
#include <string>

#include "optivol/field/tet_mesh.h"
#include "optivol/field/volume.h"

namespace optivol {

enum class GridSplit { Kuhn6, Alternating5 };

// One point per grid sample (same positions), the volume's samples as the
// point field `field_name`; finalized.
std::shared_ptr<TetMesh> tetrahedralize(const Volume& v, GridSplit split, const std::string& field_name = "scalar");

}  // namespace optivol

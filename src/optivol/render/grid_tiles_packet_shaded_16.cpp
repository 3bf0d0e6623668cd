// Kernel instantiations of the grid renderer (render/grid_instances.h).
#include "optivol/render/grid_instances.h"

namespace optivol {
OPTIVOL_GRID_TILES_PACKET_SHADED_16(OPTIVOL_GRID_TILES_DEFINE)
}  // namespace optivol

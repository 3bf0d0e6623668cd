// .vdb files through OpenVDB: the chosen FloatGrid (half-float storage
// included, which OpenVDB widens on reading) converted to a NanoVDB grid
// (NanoVDB's OpenToNanoVDB: the same tree, values and linear transform),
// which the sparse medium walks (io/vdb/vdb_volume.h). Frustum transforms
// are refused: the medium's placement is affine.
#include <nanovdb/util/OpenToNanoVDB.h>
#include <openvdb/openvdb.h>

#include <mutex>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/vdb/vdb_volume.h"

namespace optivol {

namespace {
std::shared_ptr<SparseVolume> read_vdb(const std::string& path, const VolumeReadOptions& o) {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
  SparseInfo info;
  info.source = path;
  info.format = "OpenVDB";
  return library_call(path, "not a readable OpenVDB file: ", [&] {
    openvdb::io::File file(path);
    file.open(false);  // read the grids whole (no delayed loading from a file that may change)
    std::vector<std::pair<std::string, std::string>> grids;
    const openvdb::GridPtrVecPtr metas = file.readAllGridMetadata();
    for (const auto& g : *metas) grids.emplace_back(g->getName(), g->valueType());
    const size_t i = choose_grid(path, grids, o.field, info.grids);
    info.grid = grids[i].first;
    const openvdb::GridBase::Ptr base = file.readGrid(info.grid);
    file.close();
    const openvdb::FloatGrid::Ptr grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
    if (!grid)
      fail(path, "grid '" + info.grid + "' holds " + base->valueType() +
                     " values; optivol renders float grids (its grids: " + info.grids + ")");
    if (!grid->transform().isLinear())
      fail(path, "grid '" + info.grid + "' has a " + grid->transform().mapType() +
                     " transform; the sparse medium places voxels by an affine (linear) map");
    return make_nanovdb_volume(nanovdb::openToNanoVDB(*grid), std::move(info), o);
  });
}
}  // namespace

void register_openvdb_formats(FormatRegistry& r) {
  r.add(SparseFormat{"openvdb", {".vdb"}, "OpenVDB float grids (sparse, converted to NanoVDB)", read_vdb});
}

}  // namespace optivol

// .nvdb files (NanoVDB's own reader; zlib-compressed grids included): the
// chosen float grid read into its buffer, in place (io/vdb/vdb_volume.h).
#include <nanovdb/util/IO.h>

#include <fstream>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/vdb/vdb_volume.h"

namespace optivol {

namespace {
std::shared_ptr<SparseVolume> read_nvdb(const std::string& path, const VolumeReadOptions& o) {
  SparseInfo info;
  info.source = path;
  info.format = "NanoVDB";
  {
    // NanoVDB's reader stops quietly at bytes that are not its format.
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, "cannot be opened");
    uint64_t magic = 0;
    in.read(reinterpret_cast<char*>(&magic), sizeof magic);
    if (!in || magic != NANOVDB_MAGIC_NUMBER) fail(path, "not a NanoVDB file (no NanoVDB magic number at its start)");
  }
  return library_call(path, "not a readable NanoVDB file: ", [&] {
    const std::vector<nanovdb::io::GridMetaData> metas = nanovdb::io::readGridMetaData(path);
    std::vector<std::pair<std::string, std::string>> grids;
    for (const auto& m : metas) grids.emplace_back(m.gridName, nanovdb::toStr(m.gridType));
    const size_t i = choose_grid(path, grids, o.field, info.grids);
    info.grid = grids[i].first;
    return make_nanovdb_volume(nanovdb::io::readGrid<nanovdb::HostBuffer>(path, uint64_t(i)), std::move(info), o);
  });
}
}  // namespace

void register_nanovdb_formats(FormatRegistry& r) {
  r.add(SparseFormat{"nanovdb", {".nvdb"}, "NanoVDB float grids (sparse, read in place)", read_nvdb});
}

}  // namespace optivol

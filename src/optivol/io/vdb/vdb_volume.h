// The NanoVDB adapter's sparse volume (field/sparse_volume.h): a NanoVDB
// float grid held in its own buffer (read from a .nvdb file, or converted
// from an OpenVDB grid), with the value ranges the sparse medium walks
// (medium/vdb_medium.h), built once per volume.
#pragma once

#include <nanovdb/util/GridHandle.h>

#include <memory>
#include <string>
#include <vector>

#include "optivol/field/sparse_volume.h"
#include "optivol/field/volume.h"
#include "optivol/medium/vdb_medium.h"

namespace optivol {

struct VolumeReadOptions;

class NanoVdbVolume final : public SparseVolume {
 public:
  // Takes the grid in `handle` (a float grid, checked by the caller) read
  // from `info.source`; fills the rest of `info`. Throws optivol::Error
  // naming the file when the tree is not laid out as NanoVDB lays it out
  // or holds a non-finite value.
  NanoVdbVolume(nanovdb::GridHandle<nanovdb::HostBuffer> handle, SparseInfo info, WorldFrame world);
  const SparseInfo& info() const override { return m_info; }
  std::unique_ptr<SparseRenderer> renderer(int threads) const override;
  VdbTreeView tree() const;
  Affine3 world_to_index() const { return m_world_to_index; }
  double setup_seconds() const { return m_setup_seconds; }

 private:
  nanovdb::GridHandle<nanovdb::HostBuffer> m_handle;
  const VdbGrid* m_grid = nullptr;
  std::vector<ValueRange> m_leaf_own, m_leaf_reach, m_lower_own, m_upper_own, m_upper_tile_reach;
  SparseInfo m_info;
  Affine3 m_world_to_index;
  Bbox m_box;
  double m_setup_seconds = 0;
};

// The volume over a float grid of `handle`, after NanoVDB's own validation
// (checksum and tree structure); refuses other value types, naming them.
std::shared_ptr<SparseVolume> make_nanovdb_volume(nanovdb::GridHandle<nanovdb::HostBuffer> handle, SparseInfo info,
                                                  const VolumeReadOptions& options);

// The grid to read among a file's (name, value type) pairs: `field` by name,
// else the one named "density", else the only float grid; an Error naming
// the file and listing its grids otherwise. `listing` gets "name (type), ...".
size_t choose_grid(const std::string& path, const std::vector<std::pair<std::string, std::string>>& grids,
                   const std::string& field, std::string& listing);

}  // namespace optivol

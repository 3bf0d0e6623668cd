// A sparse volume (an OpenVDB or NanoVDB float grid: io/vdb/) as the core
// sees it: what it holds (SparseInfo, for `optivol info`, the scene's bounds
// and the TF's rescaling) and a renderer over it. The tree, its medium
// (medium/vdb_medium.h) and the renderer live in the adapter, which the core
// reaches only through this interface, so nothing in the core needs
// NanoVDB's headers (DESIGN.md §4: optional libraries in adapters).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "optivol/core/affine.h"
#include "optivol/core/ray.h"

namespace optivol {

class TransferFunction;
struct Camera;
struct RenderOptions;
struct RenderStats;
struct Image;

struct SparseInfo {
  std::string source;      // the file
  std::string format;      // "OpenVDB" or "NanoVDB"
  std::string grid;        // the grid's name
  std::string grids;       // every grid in the file, "name (type)" comma-separated
  Affine3 index_to_world;  // voxel (i, j, k) at M (i, j, k) + t
  // The active voxels' index box, inclusive; the medium's domain is this box
  // grown by one voxel, where the reconstruction ramps to the background.
  std::array<int32_t, 3> lo{0, 0, 0}, hi{-1, -1, -1};
  uint64_t active_voxels = 0;
  uint64_t leaves = 0, lower_nodes = 0, upper_nodes = 0, root_tiles = 0, tiles = 0;
  float background = 0;
  float value_min = 0, value_max = 0;  // over the stored values (voxels, tiles and the background)
  uint64_t bytes = 0;                  // the tree as held (NanoVDB's buffer) plus the renderer's value ranges
  uint64_t dense_bytes = 0;            // a dense float32 grid over the domain
  bool empty() const { return hi[0] < lo[0]; }
  // The domain's corners in world coordinates.
  Bbox world_bounds() const;
};

class SparseRenderer {
 public:
  virtual ~SparseRenderer() = default;
  virtual void render_into(Image& out, const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
                           RenderStats* stats) const = 0;
  virtual double setup_seconds() const = 0;
};

class SparseVolume : public std::enable_shared_from_this<SparseVolume> {
 public:
  virtual ~SparseVolume() = default;
  virtual const SparseInfo& info() const = 0;
  // A renderer that shares ownership of this volume.
  virtual std::unique_ptr<SparseRenderer> renderer(int threads) const = 0;
};

}  // namespace optivol

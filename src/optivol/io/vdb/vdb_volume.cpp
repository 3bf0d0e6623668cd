#include "optivol/io/vdb/vdb_volume.h"

// clang-format off
#include <iostream>  // (first: GridValidator.h uses std::cerr without including it)
#include <nanovdb/util/GridValidator.h>
// clang-format on

#include <atomic>
#include <chrono>
#include <cmath>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"
#include "optivol/io/formats.h"

namespace optivol {

namespace {
constexpr ValueRange kNone{3.0e38f, -3.0e38f};  // the join's identity

// The node's index in its level's array, or -1 when it lies outside it.
template <class Node>
int64_t node_index(const Node* n, const Node* first, uint64_t count) {
  const int64_t i = n - first;
  return i >= 0 && uint64_t(i) < count ? i : -1;
}

// The range of a node's voxels that touch the faces of the region below it
// on the axes in e (bit a: axis a), i.e. whose local coordinate is 0 there:
// a face (one axis), an edge (two) or a corner (three).
ValueRange face_of(const VdbLeaf& leaf, int e) {
  ValueRange r = kNone;
  const uint32_t n = VdbLeaf::DIM;
  for (uint32_t x = 0; x < (e & 1 ? 1 : n); ++x)
    for (uint32_t y = 0; y < (e & 2 ? 1 : n); ++y)
      for (uint32_t z = 0; z < (e & 4 ? 1 : n); ++z) {
        const float v = leaf.getValue((x << 6) | (y << 3) | z);
        r = r.join({v, v});
      }
  return r;
}
template <class Node>
ValueRange face_of(const Node& node, int e) {
  ValueRange r = kNone;
  constexpr uint32_t n = 1u << Node::LOG2DIM;
  for (uint32_t x = 0; x < (e & 1 ? 1 : n); ++x)
    for (uint32_t y = 0; y < (e & 2 ? 1 : n); ++y)
      for (uint32_t z = 0; z < (e & 4 ? 1 : n); ++z) {
        const uint32_t i = (x << (2 * Node::LOG2DIM)) | (y << Node::LOG2DIM) | z;
        if (node.data()->isChild(i)) {
          r = r.join(face_of(*node.data()->getChild(i), e));
        } else {
          const float v = node.data()->getValue(i);
          r = r.join({v, v});
        }
      }
  return r;
}

// The range of the voxels of the region of dimension `dim` at origin q (or
// the larger tile holding it) that touch the region below it on e's axes.
ValueRange face_at(const VdbTreeView& t, const nanovdb::Coord& q, int32_t dim, int e) {
  return t.descend(
      q, dim,
      [](float v) {
        return ValueRange{v, v};
      },
      [&](const auto* n) { return face_of(*n, e); });
}

// A region's reach from its neighbours' touching voxels (medium/vdb_medium.h).
ValueRange exact_reach(const VdbTreeView& t, const nanovdb::Coord& o, int32_t dim, ValueRange own) {
  for (int e = 1; e < 8; ++e)
    own = own.join(face_at(
        t, nanovdb::Coord(o[0] + (e & 1 ? dim : 0), o[1] + (e & 2 ? dim : 0), o[2] + (e & 4 ? dim : 0)), dim, e));
  return own;
}
}  // namespace

NanoVdbVolume::NanoVdbVolume(nanovdb::GridHandle<nanovdb::HostBuffer> handle, SparseInfo info, WorldFrame world)
    : m_handle(std::move(handle)), m_info(std::move(info)) {
  const auto t_start = std::chrono::steady_clock::now();
  const std::string& src = m_info.source;
  m_grid = m_handle.grid<float>();
  if (!m_grid) fail(src, "grid '" + m_info.grid + "' is not a float grid");
  const auto& tree = m_grid->tree();
  const uint64_t nleaf = tree.nodeCount(0), nlower = tree.nodeCount(1), nupper = tree.nodeCount(2);
  const VdbLeaf* leaf0 = tree.getFirstLeaf();
  const VdbLower* lower0 = tree.getFirstLower();
  const VdbUpper* upper0 = tree.getFirstUpper();
  const VdbRoot& root = tree.root();

  // Every node reached from the root must lie in its level's array (the
  // walk indexes the ranges by position there).
  auto bad_layout = [&] { fail(src, "the NanoVDB tree's nodes are not laid out in one array per level"); };
  for (uint32_t i = 0; i < root.tileCount(); ++i) {
    const auto* tile = root.data()->tile(i);
    if (!tile->isChild()) continue;
    const VdbUpper* up = root.data()->getChild(tile);
    if (node_index(up, upper0, nupper) < 0) bad_layout();
    for (auto it = up->beginChild(); it; ++it) {
      const VdbLower* lo = &*it;
      if (node_index(lo, lower0, nlower) < 0) bad_layout();
      for (auto jt = lo->beginChild(); jt; ++jt)
        if (node_index(&*jt, leaf0, nleaf) < 0) bad_layout();
    }
  }

  // Own ranges: leaves (all 512 values, inactive ones too), then lower and
  // upper nodes (children and tile values).
  std::atomic<bool> finite{true};
  m_leaf_own.assign(nleaf, kNone);
  parallel_for((nleaf + 255) / 256, 0, [&](size_t b) {
    for (size_t i = b * 256; i < std::min<size_t>(nleaf, (b + 1) * 256); ++i) {
      ValueRange r = kNone;
      const VdbLeaf& leaf = leaf0[i];
      for (uint32_t k = 0; k < VdbLeaf::SIZE; ++k) {
        const float v = leaf.getValue(k);
        if (!std::isfinite(v)) finite = false;
        r = r.join({v, v});
      }
      m_leaf_own[i] = r;
    }
  });
  uint64_t tiles = 0;
  auto internal_own = [&](const auto& node, auto child_own, std::vector<ValueRange>& out, size_t i) {
    using Node = std::remove_cvref_t<decltype(node)>;
    ValueRange r = kNone;
    uint64_t active_tiles = 0;
    for (uint32_t n = 0; n < Node::SIZE; ++n) {
      if (node.data()->isChild(n)) {
        r = r.join(child_own(node.data()->getChild(n)));
      } else {
        const float v = node.data()->getValue(n);
        if (!std::isfinite(v)) finite = false;
        r = r.join({v, v});
        active_tiles += node.data()->isActive(n) ? 1 : 0;
      }
    }
    out[i] = r;
    return active_tiles;
  };
  m_lower_own.assign(nlower, kNone);
  std::vector<uint64_t> lower_tiles(nlower, 0);
  parallel_for(nlower, 0, [&](size_t i) {
    lower_tiles[i] = internal_own(
        lower0[i], [&](const VdbLeaf* l) { return m_leaf_own[size_t(l - leaf0)]; }, m_lower_own, i);
  });
  for (uint64_t t : lower_tiles) tiles += t;
  m_upper_own.assign(nupper, kNone);
  for (size_t i = 0; i < nupper; ++i)
    tiles += internal_own(
        upper0[i], [&](const VdbLower* l) { return m_lower_own[size_t(l - lower0)]; }, m_upper_own, i);
  ValueRange all{root.background(), root.background()};
  if (!std::isfinite(root.background())) finite = false;
  uint32_t root_values = 0;
  for (uint32_t i = 0; i < root.tileCount(); ++i) {
    const auto* tile = root.data()->tile(i);
    if (tile->isChild()) {
      all = all.join(m_upper_own[size_t(root.data()->getChild(tile) - upper0)]);
    } else {
      ++root_values;
      tiles += tile->isActive() ? 1 : 0;
      if (!std::isfinite(tile->value)) finite = false;
      all = all.join({tile->value, tile->value});
    }
  }
  if (!finite) fail(src, "grid '" + m_info.grid + "' holds a NaN or infinite value");

  // The domain: the active voxels' box grown by one voxel.
  const auto& ib = m_grid->indexBBox();
  const bool empty = m_grid->activeVoxelCount() == 0 || ib.min()[0] > ib.max()[0];
  for (int a = 0; a < 3; ++a) {
    m_info.lo[size_t(a)] = empty ? 0 : ib.min()[a];
    m_info.hi[size_t(a)] = empty ? -1 : ib.max()[a];
    if (!empty && (ib.min()[a] < -(1 << 30) || ib.max()[a] > (1 << 30)))
      fail(src, "grid '" + m_info.grid + "': its active voxels reach index " + std::to_string(ib.min()[a]) + " .. " +
                    std::to_string(ib.max()[a]) + ", beyond what float coordinates resolve");
  }
  m_box = empty ? Bbox{Vec3(1, 1, 1), Vec3(0, 0, 0)}
                : Bbox{Vec3(float(ib.min()[0] - 1), float(ib.min()[1] - 1), float(ib.min()[2] - 1)),
                       Vec3(float(ib.max()[0] + 1), float(ib.max()[1] + 1), float(ib.max()[2] + 1))};

  // Reach ranges of the leaves' regions (medium/vdb_medium.h).
  m_leaf_reach.assign(nleaf, kNone);
  m_upper_tile_reach.assign(nupper * VdbUpper::SIZE, kNone);
  const VdbTreeView view = this->tree();  // (the own ranges are built)
  parallel_for((nleaf + 255) / 256, 0, [&](size_t b) {
    for (size_t i = b * 256; i < std::min<size_t>(nleaf, (b + 1) * 256); ++i)
      m_leaf_reach[i] = exact_reach(view, leaf0[i].origin(), int32_t(VdbLeaf::DIM), m_leaf_own[i]);
  });
  parallel_for(nupper * (VdbUpper::SIZE / 1024), 0, [&](size_t b) {
    const VdbUpper& up = upper0[b / (VdbUpper::SIZE / 1024)];
    const uint32_t n0 = uint32_t(b % (VdbUpper::SIZE / 1024)) * 1024;
    for (uint32_t n = n0; n < n0 + 1024; ++n) {
      if (up.data()->isChild(n)) continue;
      const float v = up.data()->getValue(n);
      m_upper_tile_reach[size_t(&up - upper0) * VdbUpper::SIZE + n] =
          exact_reach(view, up.offsetToGlobalCoord(n), int32_t(VdbLower::DIM), {v, v});
    }
  });

  // The placement: NanoVDB's map, or the index itself.
  Affine3 a;
  if (world != WorldFrame::Index) {
    const nanovdb::Vec3d o = m_grid->indexToWorld(nanovdb::Vec3d(0, 0, 0));
    double M[9], t[3] = {o[0], o[1], o[2]};
    for (int c = 0; c < 3; ++c) {
      nanovdb::Vec3d e(0, 0, 0);
      e[c] = 1;
      const nanovdb::Vec3d w = m_grid->indexToWorld(e);
      for (int r = 0; r < 3; ++r) M[3 * r + c] = w[r] - o[r];
    }
    for (int k = 0; k < 9; ++k) {
      if (!std::isfinite(M[k])) fail(src, "grid '" + m_info.grid + "': its index-to-world map is not finite");
      a.m[k] = float(M[k]);
    }
    for (int r = 0; r < 3; ++r) a.t[r] = float(t[r]);
  }
  bool ok = false;
  m_world_to_index = a.inverse(&ok);
  if (!ok) fail(src, "grid '" + m_info.grid + "': its index-to-world map is singular");
  m_info.index_to_world = a;

  m_info.active_voxels = m_grid->activeVoxelCount();
  m_info.leaves = nleaf;
  m_info.lower_nodes = nlower;
  m_info.upper_nodes = nupper;
  m_info.root_tiles = root_values;
  m_info.tiles = tiles;
  m_info.background = root.background();
  m_info.value_min = all.lo;
  m_info.value_max = all.hi;
  m_info.bytes = m_handle.size() + sizeof(ValueRange) * (2 * nleaf + nlower + nupper + m_upper_tile_reach.size());
  m_info.dense_bytes = 4;
  for (int a3 = 0; a3 < 3; ++a3) m_info.dense_bytes *= empty ? 0 : uint64_t(m_info.hi[a3] - m_info.lo[a3] + 3);
  m_setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
}

VdbTreeView NanoVdbVolume::tree() const {
  VdbTreeView v;
  const auto& tree = m_grid->tree();
  v.grid = m_grid;
  v.leaf0 = tree.getFirstLeaf();
  v.lower0 = tree.getFirstLower();
  v.upper0 = tree.getFirstUpper();
  v.leaf_own = m_leaf_own.data();
  v.leaf_reach = m_leaf_reach.data();
  v.lower_own = m_lower_own.data();
  v.upper_own = m_upper_own.data();
  v.upper_tile_reach = m_upper_tile_reach.data();
  v.box = m_box;
  v.background = tree.root().background();
  return v;
}

std::shared_ptr<SparseVolume> make_nanovdb_volume(nanovdb::GridHandle<nanovdb::HostBuffer> handle, SparseInfo info,
                                                  const VolumeReadOptions& options) {
  const nanovdb::GridMetaData* meta = handle.gridMetaData();
  if (!meta) fail(info.source, "holds no grid");
  if (meta->gridType() != nanovdb::GridType::Float)
    fail(info.source, "grid '" + info.grid + "' holds " + nanovdb::toStr(meta->gridType()) +
                          " values; optivol renders float grids (a Float NanoVDB grid, an OpenVDB FloatGrid)");
  const VdbGrid* g = handle.grid<float>();
  if (!g || !nanovdb::isValid(*g, true, false))
    fail(info.source, "grid '" + info.grid + "' fails NanoVDB's validation (checksum or tree structure)");
  return std::make_shared<NanoVdbVolume>(std::move(handle), std::move(info), options.world);
}

size_t choose_grid(const std::string& path, const std::vector<std::pair<std::string, std::string>>& grids,
                   const std::string& field, std::string& listing) {
  listing.clear();
  for (const auto& [name, type] : grids) listing += (listing.empty() ? "" : ", ") + ("'" + name + "' (" + type + ")");
  if (grids.empty()) fail(path, "holds no grids");
  auto find = [&](const std::string& name) {
    for (size_t i = 0; i < grids.size(); ++i)
      if (grids[i].first == name) return i;
    return grids.size();
  };
  if (!field.empty()) {
    const size_t i = find(field);
    if (i == grids.size()) fail(path, "has no grid '" + field + "' (its grids: " + listing + ")");
    return i;
  }
  if (const size_t i = find("density"); i < grids.size()) return i;
  size_t pick = grids.size(), floats = 0;
  for (size_t i = 0; i < grids.size(); ++i)
    if (grids[i].second == "float") pick = i, ++floats;
  if (floats != 1)
    fail(path, std::string(floats ? "holds several float grids" : "holds no float grid") +
                   " and none named 'density': choose one with --field NAME (its grids: " + listing + ")");
  return pick;
}

}  // namespace optivol

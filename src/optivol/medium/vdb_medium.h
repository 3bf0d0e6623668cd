// The sparse grid medium (DESIGN.md §2, Medium; issue 14 part 3): a NanoVDB
// float tree (OpenVDB files are converted to it on reading: io/vdb/), read in
// place, never densified. NanoVDB's tree is the empty-space and majorant
// structure: a ray walks the tree's regions, each the leaf (8^3 voxels) or
// the value tile (8^3, 128^3 or 4096^3 voxels of one value; space no root
// tile covers is background) that holds a voxel, with a hierarchical DDA, so
// that empty space costs a step per tile, not per voxel.
//
// A region R = [o, o + D)^3 in continuous index space (the points whose cell
// floor(p) lies in R) reads, under trilinear (or nearest) reconstruction, the
// voxels of [o, o + D]^3: its own and the first layer of its seven
// neighbours on the + sides. Its value range [lo, hi] (its reach) is
// therefore R's own range joined with those neighbours' voxels on the faces,
// edges and corner R touches. Own ranges are over every stored value
// (inactive voxels too, which a leaf stores and the reconstruction reads):
// per leaf, per internal node (its children and tiles) and per tile (its
// value). The host builds, once per volume (io/vdb/vdb_volume.cpp), the
// reach of every leaf and of every upper node's 128^3 tile from the exact
// face voxels; the rarer regions (a lower node's 8^3 tiles, root tiles and
// the background) join their neighbours' whole own ranges on the way, a
// bound a little wider.
//
// From [lo, hi] the TF gives tau's bounds over the region
// (TransferFunctionView::bounds): the majorant and minorant of the
// scattering estimators, the emptiness of the emission estimator's march
// (tau = C = 0 over [lo, hi]: skipping it leaves the image unchanged, as on
// dense grids: traverse/grid_march.h) and the projections' skip test.
//
// The domain is the active voxels' index box grown by one voxel (where the
// reconstruction ramps to the background), as a dense grid's box is its
// samples'. Rays are mapped into index space once (o' = A^-1 (o - t), d' =
// A^-1 d, not renormalised, so the ray parameter stays world distance), as
// on the dense grid medium (medium/grid_medium.h).
#pragma once

#include <nanovdb/NanoVDB.h>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "optivol/core/affine.h"
#include "optivol/core/clip.h"
#include "optivol/core/ray.h"
#include "optivol/field/grid.h"
#include "optivol/medium/value_pieces.h"
#include "optivol/optics/optical_properties.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/optics/transfer_function_2d.h"
#include "optivol/traverse/grid_march.h"

namespace optivol {

using VdbGrid = nanovdb::NanoGrid<float>;
using VdbRoot = nanovdb::NanoRoot<float>;
using VdbUpper = nanovdb::NanoUpper<float>;
using VdbLower = nanovdb::NanoLower<float>;
using VdbLeaf = nanovdb::NanoLeaf<float>;

struct ValueRange {
  float lo, hi;
  OPTIVOL_HD ValueRange join(ValueRange o) const { return {o.lo < lo ? o.lo : lo, o.hi > hi ? o.hi : hi}; }
};

// One region of the walk: dim^3 voxels from origin, its own and reach
// ranges (above), and its leaf (null for a tile).
struct VdbRegion {
  int32_t dim = 0;
  nanovdb::Coord origin;
  ValueRange own{0, 0}, range{0, 0};
  const VdbLeaf* leaf = nullptr;
};

// The tree with the host's ranges (plain data: pointers into the volume's
// buffers).
struct VdbTreeView {
  const VdbGrid* grid = nullptr;
  const VdbLeaf* leaf0 = nullptr;  // the tree's nodes of each level lie in one array
  const VdbLower* lower0 = nullptr;
  const VdbUpper* upper0 = nullptr;
  const ValueRange* leaf_own = nullptr;    // per leaf: its 512 values
  const ValueRange* leaf_reach = nullptr;  // per leaf: what its region reads (above)
  const ValueRange* lower_own = nullptr;   // per lower node: its leaves and tiles
  const ValueRange* upper_own = nullptr;
  // Per upper node entry (32^3 each), for its tiles: the reach of the tile's
  // 128^3 region, from its neighbours' face voxels (host-built).
  const ValueRange* upper_tile_reach = nullptr;
  Bbox box;  // the domain in index space
  float background = 0;

  OPTIVOL_HD const VdbRoot& root() const { return grid->tree().root(); }

  // The node or tile of dimension >= dim that holds voxel q: value(v) for a
  // tile (or the background), node(n) for the upper, lower or leaf node n.
  template <class Value, class Node>
  OPTIVOL_HD auto descend(const nanovdb::Coord& q, int32_t dim, Value&& value, Node&& node) const {
    const auto* tile = root().probeTile(q);
    if (!tile) return value(background);
    if (tile->isValue()) return value(tile->value);
    const VdbUpper* up = root().data()->getChild(tile);
    if (dim >= int32_t(VdbUpper::DIM)) return node(up);
    const uint32_t n = VdbUpper::CoordToOffset(q);
    if (!up->data()->isChild(n)) return value(up->data()->getValue(n));
    const VdbLower* lo = up->data()->getChild(n);
    if (dim >= int32_t(VdbLower::DIM)) return node(lo);
    const uint32_t m = VdbLower::CoordToOffset(q);
    if (!lo->data()->isChild(m)) return value(lo->data()->getValue(m));
    return node(lo->data()->getChild(m));
  }

  // The own range of the node or tile of dimension >= dim that holds voxel q.
  OPTIVOL_HD ValueRange own_at(const nanovdb::Coord& q, int32_t dim) const {
    return descend(
        q, dim,
        [](float v) {
          return ValueRange{v, v};
        },
        [&](const auto* n) {
          using N = std::remove_cvref_t<decltype(*n)>;
          if constexpr (std::is_same_v<N, VdbUpper>)
            return upper_own[n - upper0];
          else if constexpr (std::is_same_v<N, VdbLower>)
            return lower_own[n - lower0];
          else
            return leaf_own[n - leaf0];
        });
  }

  // A region's reach: its own range and its + neighbours' at its dimension.
  OPTIVOL_HD ValueRange reach(const nanovdb::Coord& o, int32_t dim, ValueRange own) const {
    for (int e = 1; e < 8; ++e)
      own = own.join(
          own_at(nanovdb::Coord(o[0] + (e & 1 ? dim : 0), o[1] + (e & 2 ? dim : 0), o[2] + (e & 4 ? dim : 0)), dim));
    return own;
  }

  // The region that holds voxel q.
  OPTIVOL_HD VdbRegion region(const nanovdb::Coord& q) const {
    VdbRegion r;
    const auto* tile = root().probeTile(q);
    auto tile_region = [&](int32_t dim, float v) {
      r.dim = dim;
      r.origin = q & ~(dim - 1);
      r.own = {v, v};
      r.range = reach(r.origin, dim, r.own);
      return r;
    };
    if (!tile) return tile_region(int32_t(VdbUpper::DIM), background);
    if (tile->isValue()) return tile_region(int32_t(VdbUpper::DIM), tile->value);
    const VdbUpper* up = root().data()->getChild(tile);
    const uint32_t n = VdbUpper::CoordToOffset(q);
    if (!up->data()->isChild(n)) {
      const float v = up->data()->getValue(n);
      r.dim = int32_t(VdbLower::DIM);
      r.origin = q & ~(r.dim - 1);
      r.own = {v, v};
      r.range = upper_tile_reach[size_t(up - upper0) * VdbUpper::SIZE + n];
      return r;
    }
    const VdbLower* lo = up->data()->getChild(n);
    const uint32_t m = VdbLower::CoordToOffset(q);
    if (!lo->data()->isChild(m)) return tile_region(int32_t(VdbLeaf::DIM), lo->data()->getValue(m));
    r.leaf = lo->data()->getChild(m);
    r.dim = int32_t(VdbLeaf::DIM);
    r.origin = r.leaf->origin();
    r.own = leaf_own[r.leaf - leaf0];
    r.range = leaf_reach[r.leaf - leaf0];
    return r;
  }

  // Calls fn(ta, tb, region, range) -> bool (false stops) for the regions
  // met by p(t) = o + d t, t in [t0, t1] (inside the domain), in order,
  // `range` bounding the reconstruction on [ta, tb]. A hierarchical DDA:
  // from the region holding the current cell to the one across the face the
  // ray leaves it by (the next cell is that region's neighbour across the
  // face, found from the exit point clamped to the face, so rounding can
  // neither skip a region nor step back); regions the ray only grazes come
  // as zero-length intervals and are not handed on. A region's interior
  // cells, [o, o + dim - 1)^3, read its own voxels only: the ray's part in
  // that box comes with the own range, the parts in the shell of cells
  // along the + faces with the reach (a 128^3 tile of one value beside a
  // denser node is then empty but for its last cell layer).
  template <class Fn>
  OPTIVOL_HD void walk(Vec3 o, Vec3 d, float t0, float t1, Fn&& fn) const {
    if (!(t0 < t1)) return;
    // Cells of the domain: floor(p) in [box.lo, box.hi - 1].
    int32_t clo[3], chi[3], q[3];
    const Vec3 p = o + d * t0;
    int64_t guard = 16;
    for (int a = 0; a < 3; ++a) {
      clo[a] = int32_t(box.lo[a]);
      chi[a] = int32_t(box.hi[a]) - 1;
      guard += int64_t(chi[a]) - int64_t(clo[a]) + 2;
      float f = std::floor(p[a]);
      if (d[a] < 0.0f && f == p[a]) f -= 1.0f;  // on a face, moving down: the cell below
      const int32_t c = int32_t(f);
      q[a] = c < clo[a] ? clo[a] : (c > chi[a] ? chi[a] : c);
    }
    float t = t0;
    for (; guard > 0; --guard) {
      const VdbRegion r = region(nanovdb::Coord(q[0], q[1], q[2]));
      float te = 3.0e38f;
      int axis = 0;
      for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0f) continue;
        const float plane = float(d[a] > 0.0f ? r.origin[a] + r.dim : r.origin[a]);
        const float ta = (plane - o[a]) / d[a];
        if (ta < te) te = ta, axis = a;
      }
      const float tb = te < t1 ? te : t1;
      if (tb > t) {
        float ia, ib;
        const Vec3 lo(float(r.origin[0]), float(r.origin[1]), float(r.origin[2]));
        const Bbox inner{lo, lo + Vec3(float(r.dim - 1), float(r.dim - 1), float(r.dim - 1))};
        if (intersect(inner, Ray{o, d}, ia, ib)) {
          ia = ia > t ? ia : t;
          ib = ib < tb ? ib : tb;
        } else {
          ia = ib = tb;
        }
        if (!(ia < ib)) ia = ib = tb;
        if (ia > t && !fn(t, ia, r, r.range)) return;
        if (ib > ia && !fn(ia, ib, r, r.own)) return;
        if (tb > ib && !fn(ib, tb, r, r.range)) return;
        t = tb;
      }
      if (!(te < t1)) return;
      for (int a = 0; a < 3; ++a) {
        if (a == axis) {
          q[a] = d[a] > 0.0f ? r.origin[a] + r.dim : r.origin[a] - 1;
          if (q[a] < clo[a] || q[a] > chi[a]) return;
        } else {
          const int32_t c = int32_t(std::floor(o[a] + d[a] * te));
          const int32_t lo = r.origin[a] > clo[a] ? r.origin[a] : clo[a];
          const int32_t hi = r.origin[a] + r.dim - 1 < chi[a] ? r.origin[a] + r.dim - 1 : chi[a];
          q[a] = c < lo ? lo : (c > hi ? hi : c);
        }
      }
    }
  }

  using Accessor = nanovdb::DefaultReadAccessor<float>;
  OPTIVOL_HD Accessor accessor() const { return grid->getAccessor(); }

  // The reconstruction at index-space point u (trilinear: the 8 voxels of
  // the cell, blended as on dense grids; nearest: the closest voxel),
  // through an accessor, which caches the path to the last node it met (one
  // per ray: consecutive samples mostly share a leaf). A cell inside a leaf
  // (7^3 of its 8^3 cells) reads the leaf's values directly.
  template <Interpolation I>
  OPTIVOL_HD OPTIVOL_INLINE float sample(Vec3 u, const Accessor& acc) const {
    if constexpr (I == Interpolation::Nearest) {
      return acc.getValue(nanovdb::Coord(int32_t(std::floor(u.x + 0.5f)), int32_t(std::floor(u.y + 0.5f)),
                                         int32_t(std::floor(u.z + 0.5f))));
    } else {
      static_assert(I == Interpolation::Trilinear, "the sparse medium reconstructs trilinear or nearest");
      const float fx0 = std::floor(u.x), fy0 = std::floor(u.y), fz0 = std::floor(u.z);
      const int32_t i = int32_t(fx0), j = int32_t(fy0), k = int32_t(fz0);
      const float fx = u.x - fx0, fy = u.y - fy0, fz = u.z - fz0;
      const uint32_t li = uint32_t(i) & 7u, lj = uint32_t(j) & 7u, lk = uint32_t(k) & 7u;
      if ((li < 7u) & (lj < 7u) & (lk < 7u)) {
        if (const VdbLeaf* leaf = acc.probeLeaf(nanovdb::Coord(i, j, k))) {
          const uint32_t n = (li << 6) | (lj << 3) | lk;
          auto v = [&](uint32_t off) { return leaf->getValue(n + off); };
          return trilinear_blend(v(0), v(64), v(8), v(72), v(1), v(65), v(9), v(73), fx, fy, fz);
        }
      }
      auto v = [&](int32_t a, int32_t b, int32_t c) { return acc.getValue(nanovdb::Coord(i + a, j + b, k + c)); };
      return trilinear_blend(v(0, 0, 0), v(1, 0, 0), v(0, 1, 0), v(1, 1, 0), v(0, 0, 1), v(1, 0, 1), v(0, 1, 1),
                             v(1, 1, 1), fx, fy, fz);
    }
  }
  template <Interpolation I>
  OPTIVOL_HD OPTIVOL_INLINE float sample(Vec3 u) const {
    return sample<I>(u, accessor());
  }
};

// A tree with its own accessor: the `grid` of the classifiers below, copied
// per ray (render/chromatic_ea.h reads grid.sample<I>(u)).
struct VdbSampler {
  VdbTreeView tree;
  mutable VdbTreeView::Accessor acc;
  explicit VdbSampler(const VdbTreeView& t) : tree(t), acc(t.accessor()) {}
  VdbSampler(const VdbSampler& o) : tree(o.tree), acc(o.tree.accessor()) {}  // a fresh cache
  VdbSampler& operator=(const VdbSampler&) = delete;
  template <Interpolation I>
  OPTIVOL_HD OPTIVOL_INLINE float sample(Vec3 u) const {
    return tree.template sample<I>(u, acc);
  }
};

// The emission estimators' segments (the role GridLattice plays on dense
// grids): the same sample lattice over the domain (t_in + (k + u) dt and the
// box's ends: traverse/grid_march.h), its ranges cut to the runs of regions
// that the TF does not leave empty (TransferFunctionView::zero_over on their
// ranges). render/emission_absorption.h and render/chromatic_ea.h take it as
// they take GridLattice.
struct VdbLattice {
  VdbTreeView tree;
  Affine3 world_to_index;
  TransferFunctionView empty_tf;  // the TF whose zeros are empty space
  // A 2D TF replacing the 1D TF (use_tf2d): its zeros over a value range
  // for every gradient are empty space.
  bool use_tf2d = false;
  TransferFunction2DView empty_tf2d;
  OPTIVOL_HD bool empty(ValueRange r) const {
    return use_tf2d ? empty_tf2d.zero_over(r.lo, r.hi) : empty_tf.zero_over(r.lo, r.hi);
  }

  // run(a, b) for each run of non-empty regions over [ta, tb] of the
  // index-space ray (o, d), in marching order (lattice_walk's walker).
  template <bool FrontToBack, class Run>
  OPTIVOL_HD void runs(Vec3 o, Vec3 d, float ta, float tb, Run&& run) const {
    bool in = false, go = true;
    float ra = 0, rb = 0;
    auto region = [&](float a, float b, const VdbRegion&, ValueRange range) {
      if (!empty(range)) {
        if (!in) ra = a;
        rb = b;
        in = true;
        return true;
      }
      if (in) {
        in = false;
        go = FrontToBack ? run(ra, rb) : run(tb - rb, tb - ra);
      }
      return go;
    };
    if (FrontToBack)
      tree.walk(o, d, ta, tb, region);
    else
      tree.walk(o + d * tb, -d, 0.0f, tb - ta, region);  // the reversed ray: parameter tb - t
    if (in && go) FrontToBack ? run(ra, rb) : run(tb - rb, tb - ra);
  }

  template <bool FrontToBack, class Range>
  OPTIVOL_HD void for_each_range(const Ray& ray, float jitter, const MarchSetup& s, Range&& range) const {
    MarchStart st;
    RayLattice& lat = st.lat;
    const Vec3 o = world_to_index(ray.o), d = world_to_index.linear(ray.d);
    if (!intersect(tree.box, Ray{o, d}, lat.t_in, lat.t_out)) return;
    if (s.clip && !clip_ray(*s.clip, ray, lat.t_in, lat.t_out)) return;
    lattice_samples(lat, s.dt, jitter);
    lat.u0 = o;
    lat.du = d;
    st.mode = s.skip_empty ? MarchStart::Walk : MarchStart::Whole;
    st.ta = lat.t_in;
    st.tb = lat.t_out;
    st.margin = lattice_margin(lat);
    lattice_walk<FrontToBack>(
        st, [&](auto&& run) { runs<FrontToBack>(o, d, st.ta, st.tb, run); }, range);
  }

  template <bool FrontToBack, class Cls, class Visit>
  OPTIVOL_HD uint64_t for_each_segment(const Cls& cls, const Ray& ray, float jitter, const MarchSetup& s,
                                       Visit&& visit) const {
    return lattice_segments<FrontToBack>(
        cls, [&](auto&& range) { for_each_range<FrontToBack>(ray, jitter, s, range); }, visit);
  }
};

// Post-classification on the tree (the role PostClassifier plays on dense
// grids; render/chromatic_ea.h reads `grid` and `tf`); copy it per ray (its
// sampler's accessor is the ray's).
template <Interpolation I>
struct VdbClassifier {
  static constexpr Interpolation interpolation = I;
  VdbSampler grid;
  TransferFunctionView tf;
  OPTIVOL_HD OPTIVOL_INLINE void eval(Vec3 u, float& f, Optical& o) const {
    f = grid.template sample<I>(u);
    o = tf(f);
  }
};

// The medium of the scattering estimators and the projections
// (render/scattering.h, render/projection.h), as GridMedium on dense grids.
template <Interpolation I = Interpolation::Trilinear>
struct VdbMedium {
  VdbTreeView tree;
  Affine3 world_to_index;
  ScatteringTfView optics;
  bool minorants = true;     // tau's least value bounds sigma_t below (grey TFs; per-channel tau: no)
  bool skip_values = false;  // the projections skip regions by their value ranges
  ClipRegion clip;           // world coordinates (core/clip.h): no medium outside it

  struct Segment {
    float t0, t1, sigma_maj;
    Vec3 o, d;            // the ray in index space
    float sigma_min = 0;  // a lower bound of sigma_t on the interval (residual ratio tracking's control)
  };
  struct Hint {};  // the tree locates points itself

  OPTIVOL_HD Hint hint(const Segment&, float) const { return {}; }
  OPTIVOL_HD Hint camera_hint() const { return {}; }

  OPTIVOL_HD OPTIVOL_INLINE OpticalProperties<RgbSpectrum> at(const Segment& s, float t) const {
    return optics(tree.template sample<I>(s.o + s.d * t));
  }

  // The ray in index space and its part [t0, t1] in the domain and the clip region.
  OPTIVOL_HD bool extent(const Ray& ray, Vec3& o, Vec3& d, float& t0, float& t1) const {
    o = world_to_index(ray.o);
    d = world_to_index.linear(ray.d);
    if (!intersect(tree.box, Ray{o, d}, t0, t1)) return false;
    if (clip.active() && !clip_ray(clip, ray, t0, t1)) return false;
    return t0 < t1;
  }

  // fn(segment) -> bool (false stops) for the majorant intervals of [0, tmax]
  // along `ray` (world space, |d| = 1), in order: one per region.
  template <class Fn>
  OPTIVOL_HD void for_each_majorant(const Ray& ray, float tmax, Hint, Fn&& fn) const {
    Vec3 o, d;
    float t0, t1;
    if (!extent(ray, o, d, t0, t1)) return;
    t1 = t1 < tmax ? t1 : tmax;
    tree.walk(o, d, t0, t1, [&](float ta, float tb, const VdbRegion&, ValueRange range) {
      float lo, hi, c;
      optics.tf.bounds(range.lo, range.hi, lo, hi, c);
      return fn(Segment{ta, tb, hi, o, d, minorants ? lo : 0.0f});
    });
  }

  // The scalar along `ray` as linear pieces (medium/value_pieces.h); with
  // skip_values, the samples of each region for which skip(lo, hi) holds are
  // not taken.
  template <class Fn, class Skip>
  OPTIVOL_HD void for_each_value_piece(const Ray& ray, float dt, float jitter, Fn&& fn, Skip&& skip) const {
    Vec3 o, d;
    float t0, t1;
    if (!extent(ray, o, d, t0, t1)) return;
    const auto acc = tree.accessor();
    auto sample = [&](float t) { return tree.template sample<I>(o + d * t, acc); };
    auto cells = [&](auto&& visit) {
      tree.walk(o, d, t0, t1, [&](float ta, float tb, const VdbRegion&, ValueRange range) {
        return visit(ta, tb, range.lo, range.hi);
      });
    };
    value_pieces(t0, t1, dt, jitter, sample, skip_values, cells, fn, skip);
  }
  template <class Fn>
  OPTIVOL_HD void for_each_value_piece(const Ray& ray, float dt, float jitter, Fn&& fn) const {
    for_each_value_piece(ray, dt, jitter, fn, [](float, float) { return false; });
  }
};

}  // namespace optivol

// The grid medium (DESIGN.md §2, Medium): what the scattering estimators see
// of a regular grid. Its placement is a full index-to-world affine, so nothing
// downstream assumes an axis-aligned grid: a ray is mapped into index space
// once (o' = A^-1 (o - t), d' = A^-1 d, not renormalised, so the ray
// parameter stays world distance), and every query runs there.
//
// Majorants: the grid is covered by macrocells of kMacro^3 cells
// (traverse/macrocell.h); the trilinear (or nearest) reconstruction inside a
// macrocell stays within the range [lo, hi] of its vertices, so
// sigma_maj = max tau over [lo, hi] bounds sigma_t there exactly (the TF's
// maximum over a range: TransferFunction::max_tau), and min tau over it
// bounds it from below (TransferFunction::min_tau; grey TFs). A 3D DDA over the
// macrocells yields the majorant intervals (t0, t1, sigma_maj) in ray order.
#pragma once

#include <cfloat>
#include <cmath>
#include <cstdint>

#include "optivol/core/affine.h"
#include "optivol/field/grid.h"
#include "optivol/medium/value_pieces.h"
#include "optivol/optics/optical_properties.h"
#include "optivol/traverse/grid_march.h"
#include "optivol/traverse/macrocell.h"

namespace optivol {

// The grid medium's segments for the deterministic schemes (DESIGN.md §2:
// "the segments along a ray"): the ray's sample lattice over the grid's box,
// cut to the macrocells that the current TF (or the isovalues) does not
// leave empty (traverse/grid_march.h), in the frame where the grid is
// axis-aligned (render/grid_placement.h maps a rotated grid's frame there).
// The emission estimators take their segments from it: per sample through a
// classifier (the TF binding), or as lattice ranges that the packet kernel
// integrates (render/grid_tiles.h).
struct GridLattice {
  MacrocellView empty;       // the empty mask and the occupied box (voxel space)
  Bbox box;                  // the grid's box (frame coordinates)
  Vec3 origin, inv_spacing;  // frame -> voxel coordinates
  // frame -> voxel coordinates, as a value the march keeps in registers.
  OPTIVOL_HD OPTIVOL_INLINE VoxelMap to_voxel() const { return {origin, inv_spacing}; }
  // range(lattice, ka, kb) -> bool for the ranges of samples to integrate;
  // `span` bounds where the ray can meet the medium (the tile loop's culling).
  template <bool FrontToBack, class Range>
  OPTIVOL_HD OPTIVOL_INLINE void for_each_range(const Ray& ray, float jitter, const MarchSetup& s, Range&& range,
                                                RaySpan span = {}) const {
    march_ranges<FrontToBack>(empty, box, to_voxel(), ray, jitter, s, range, span);
  }
  // A ray's set-up alone (march_start), for the packet kernel's own walk
  // (render/packet_grid.h, integrate_walk_packets).
  OPTIVOL_HD OPTIVOL_INLINE MarchStart start(const Ray& ray, float jitter, const MarchSetup& s,
                                             RaySpan span = {}) const {
    return march_start(empty, box, to_voxel(), ray, jitter, s, span);
  }
  // visit(Segment) -> bool for each segment, its ends classified by cls;
  // returns the field samples taken.
  template <bool FrontToBack, class Cls, class Visit>
  OPTIVOL_HD OPTIVOL_INLINE uint64_t for_each_segment(const Cls& cls, const Ray& ray, float jitter, const MarchSetup& s,
                                                      Visit&& visit) const {
    return march_grid<FrontToBack>(cls, empty, box, to_voxel(), ray, jitter, s, visit);
  }
};

// The same lattice where the grid's placement is any affine (a sheared
// grid, whose frame is not rigid): each ray mapped into index space once
// (o' = A^-1 (o - t), d' = A^-1 d, not renormalised, so t stays world
// distance), where the grid is axis-aligned with unit spacing, so the
// lattice, the empty mask and the clip region (given in index coordinates:
// ClipRegion::in_frame(A)) apply as in GridLattice.
struct IndexLattice {
  MacrocellView empty;
  Bbox box;  // [0, n - 1] per axis
  Affine3 world_to_index;
  template <bool FrontToBack, class Cls, class Visit>
  OPTIVOL_HD OPTIVOL_INLINE uint64_t for_each_segment(const Cls& cls, const Ray& ray, float jitter, const MarchSetup& s,
                                                      Visit&& visit) const {
    const Ray r{world_to_index(ray.o), world_to_index.linear(ray.d)};
    return march_grid<FrontToBack>(cls, empty, box, VoxelMap{Vec3(0, 0, 0), Vec3(1, 1, 1)}, r, jitter, s, visit);
  }
};

template <class T, Interpolation I = Interpolation::Trilinear>
struct GridMedium {
  GridView<T> grid;                 // samples; its origin and spacing are not used (the affine places it)
  Affine3 world_to_index;           // A^-1
  const float* majorant = nullptr;  // per macrocell, mx * my * mz
  const float* minorant = nullptr;  // per macrocell: the least sigma_t there (null: 0, no control)
  int32_t mx = 0, my = 0, mz = 0;
  ScatteringTfView optics;
  ClipRegion clip;  // world coordinates (core/clip.h): no medium outside it
  // The reconstruction's value range per macrocell (the projections' skip
  // test: render/projection.h); none: no skipping.
  RangeView values;

  struct Segment {
    float t0, t1, sigma_maj;
    Vec3 o, d;            // the ray in index space
    float sigma_min = 0;  // a lower bound of sigma_t on the interval (residual ratio tracking's control)
  };
  struct Hint {};  // a grid locates points by arithmetic

  OPTIVOL_HD Hint hint(const Segment&, float) const { return {}; }
  OPTIVOL_HD Hint camera_hint() const { return {}; }

  OPTIVOL_HD OPTIVOL_INLINE OpticalProperties<RgbSpectrum> at(const Segment& s, float t) const {
    return optics(grid.template sample<I>(s.o + s.d * t));
  }

  // The scalar along `ray` (world space, |d| = 1) as linear pieces
  // fn(t0, t1, f0, f1) -> bool (medium/value_pieces.h); with the value
  // ranges, the samples of each macrocell for which skip(lo, hi) holds are
  // not taken.
  template <class Fn, class Skip>
  OPTIVOL_HD void for_each_value_piece(const Ray& ray, float dt, float jitter, Fn&& fn, Skip&& skip) const {
    const Vec3 o = world_to_index(ray.o), d = world_to_index.linear(ray.d);
    const Bbox box{Vec3(0, 0, 0), Vec3(float(grid.nx - 1), float(grid.ny - 1), float(grid.nz - 1))};
    float t0, t1;
    if (!intersect(box, Ray{o, d}, t0, t1)) return;
    if (clip.active() && !clip_ray(clip, ray, t0, t1)) return;
    auto sample = [&](float t) { return grid.template sample<I>(o + d * t); };
    auto cells = [&](auto&& visit) {
      for_each_majorant(ray, FLT_MAX, Hint{}, [&](const Segment& seg) {
        const Vec3 p = o + d * (0.5f * (seg.t0 + seg.t1));
        int32_t c[3];
        const int32_t m[3] = {mx, my, mz};
        for (int a = 0; a < 3; ++a) {
          int32_t ca = int32_t(std::floor(p[a])) >> kMacroShift;
          c[a] = ca < 0 ? 0 : (ca >= m[a] ? m[a] - 1 : ca);
        }
        const size_t mi = size_t(c[0]) + size_t(mx) * (size_t(c[1]) + size_t(my) * size_t(c[2]));
        return visit(seg.t0, seg.t1, values.lo(mi), values.hi(mi));
      });
    };
    value_pieces(t0, t1, dt, jitter, sample, values.valid(), cells, fn, skip);
  }
  template <class Fn>
  OPTIVOL_HD void for_each_value_piece(const Ray& ray, float dt, float jitter, Fn&& fn) const {
    for_each_value_piece(ray, dt, jitter, fn, [](float, float) { return false; });
  }

  // Calls fn(segment) -> bool (false stops) for the majorant intervals of
  // [0, tmax] along `ray` (world space, |d| = 1), in order.
  template <class Fn>
  OPTIVOL_HD void for_each_majorant(const Ray& ray, float tmax, Hint, Fn&& fn) const {
    const Vec3 o = world_to_index(ray.o), d = world_to_index.linear(ray.d);
    const Bbox box{Vec3(0, 0, 0), Vec3(float(grid.nx - 1), float(grid.ny - 1), float(grid.nz - 1))};
    float t0, t1;
    if (!intersect(box, Ray{o, d}, t0, t1)) return;
    if (clip.active() && !clip_ray(clip, ray, t0, t1)) return;
    t1 = t1 < tmax ? t1 : tmax;
    if (!(t0 < t1)) return;
    const int32_t m[3] = {mx, my, mz};
    int32_t c[3], step[3];
    float next[3], delta[3];
    const Vec3 p = o + d * t0;
    for (int a = 0; a < 3; ++a) {
      int32_t ca = int32_t(std::floor(p[a])) >> kMacroShift;
      ca = ca < 0 ? 0 : (ca >= m[a] ? m[a] - 1 : ca);
      c[a] = ca;
      if (d[a] > 0.0f) {
        step[a] = 1;
        next[a] = (float((ca + 1) * kMacro) - o[a]) / d[a];
        delta[a] = float(kMacro) / d[a];
      } else if (d[a] < 0.0f) {
        step[a] = -1;
        next[a] = (float(ca * kMacro) - o[a]) / d[a];
        delta[a] = -float(kMacro) / d[a];
      } else {
        step[a] = 0;
        next[a] = FLT_MAX;
        delta[a] = FLT_MAX;
      }
    }
    float t = t0;
    for (;;) {
      const int a = next[0] < next[1] ? (next[0] < next[2] ? 0 : 2) : (next[1] < next[2] ? 1 : 2);
      float te = next[a] < t1 ? next[a] : t1;
      te = te > t ? te : t;
      const size_t mi = size_t(c[0]) + size_t(mx) * (size_t(c[1]) + size_t(my) * size_t(c[2]));
      if (te > t && !fn(Segment{t, te, majorant[mi], o, d, minorant ? minorant[mi] : 0.0f})) return;
      if (te >= t1) return;
      t = te;
      c[a] += step[a];
      if (c[a] < 0 || c[a] >= m[a]) return;
      next[a] += delta[a];
    }
  }
};

}  // namespace optivol

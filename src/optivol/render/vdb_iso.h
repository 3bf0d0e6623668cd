// Exact isosurfaces of a sparse grid's trilinear reconstruction (survey §2.5
// and §3.1; issue 14, part 3), as render/grid_iso.h finds them on dense
// grids: per cell the cubic along the ray, its first root bisected in
// double (iso_crossings_in), the cells read through the tree's accessor and
// met in the tree's regions (medium/vdb_medium.h: a leaf or a value tile,
// with the value range of its reconstruction) whose range holds an
// isovalue, so empty and constant space costs a step per region. Rays are
// mapped into index space once (the parameter stays world distance), the
// clip region cuts them in world. Shading as on dense grids
// (light/shade.h), on the central-difference gradient of the reconstruction
// one voxel apart per index axis (the on-the-fly central gradient of a
// dense grid: light/affine_shade.h), mapped to world by A^-T.
#pragma once

#include <nanovdb/NanoVDB.h>

#include "optivol/core/affine.h"
#include "optivol/core/clip.h"
#include "optivol/light/shade.h"
#include "optivol/medium/vdb_medium.h"
#include "optivol/render/composite.h"
#include "optivol/render/emission_absorption.h"
#include "optivol/render/grid_iso.h"

namespace optivol {

struct VdbIsoTracer {
  VdbTreeView tree;
  Affine3 world_to_index;
  Affine3 normal_map;  // A^-T: index-space gradients to world
  ClipRegion clip;     // world (none: n = 0)
  TransferFunctionView tf;
  const float* iso = nullptr;
  int32_t niso = 0;
  float opacity = 1;
  bool shaded = false;
  ShadingSetup shading;
  float ert_threshold = 0;

  // The samples at integer index points, through the ray's accessor.
  struct Corners {
    const VdbTreeView::Accessor* acc;
    OPTIVOL_HD OPTIVOL_INLINE float at(int i, int j, int k) const { return acc->getValue(nanovdb::Coord(i, j, k)); }
  };

  OPTIVOL_HD bool holds_iso(ValueRange r) const {
    for (int32_t q = 0; q < niso; ++q)
      if (iso[q] >= r.lo && iso[q] <= r.hi) return true;
    return false;
  }

  // job: the frame's background (job.ea.background).
  template <class Job>
  OPTIVOL_HD inline RayRadiance trace(const Job& job, const Ray& ray) const {
    RayRadiance out;
    Accum acc;
    const Vec3 u0 = world_to_index(ray.o), du = world_to_index.linear(ray.d);
    float t0, t1;
    if (intersect(tree.box, Ray{u0, du}, t0, t1) && (!clip.active() || clip_ray(clip, ray, t0, t1)) && t0 < t1) {
      const VdbTreeView::Accessor a = tree.accessor();
      const Corners corners{&a};
      int lo[3], hi[3];
      for (int ax = 0; ax < 3; ++ax) {
        lo[ax] = int(tree.box.lo[ax]);
        hi[ax] = int(tree.box.hi[ax]) - 1;
      }
      // The regions that may hold a crossing, consecutive ones joined.
      auto runs = [&](Vec3 o, Vec3 d, float ta, float tb, auto&& fn) {
        float ra = 0, rb = 0;
        bool open = false, go = true;
        tree.walk(o, d, ta, tb, [&](float a0, float b0, const VdbRegion&, ValueRange r) {
          if (!holds_iso(r)) return true;
          if (open && a0 <= rb) {
            rb = b0;
            return true;
          }
          if (open && !fn(ra, rb)) return go = false;
          ra = a0;
          rb = b0;
          open = true;
          return true;
        });
        if (go && open) fn(ra, rb);
      };
      iso_crossings_in(corners, lo, hi, runs, iso, niso, u0, du, t0, t1, [&](double t, int32_t q, const int*) {
        ++out.samples;
        const Vec3 u = u0 + du * float(t);
        auto gradient = [&] {
          auto s = [&](Vec3 x) { return tree.sample<Interpolation::Trilinear>(x, a); };
          return normal_map.linear(Vec3(s(u + Vec3(1, 0, 0)) - s(u - Vec3(1, 0, 0)),
                                        s(u + Vec3(0, 1, 0)) - s(u - Vec3(0, 1, 0)),
                                        s(u + Vec3(0, 0, 1)) - s(u - Vec3(0, 0, 1))) *
                                   0.5f);
        };
        return composite_iso_hit(acc, tf.color(iso[q]), opacity, shaded, shading, ray.o + ray.d * float(t), -ray.d,
                                 gradient, ert_threshold);
      });
    }
    out.L = acc.L + job.ea.background * acc.T;
    out.T = acc.T;
    return out;
  }
};

}  // namespace optivol

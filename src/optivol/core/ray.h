#pragma once

#include "optivol/core/lanes.h"
#include "optivol/core/vec.h"

namespace optivol {

// A ray x(t) = o + t d with |d| = 1, so that t is distance in world units
// (the survey's s).
struct Ray {
  Vec3 o;
  Vec3 d;
  OPTIVOL_HD constexpr Vec3 at(float t) const { return o + d * t; }
};

// The part [t0, t1] of a ray outside which it cannot meet the medium (the
// tile loop's culling: render/camera.h, PixelCoverage).
struct RaySpan {
  float t0 = 0.0f, t1 = 3.0e38f;
};

// Axis-aligned box.
struct Bbox {
  Vec3 lo;
  Vec3 hi;
};

// Slab test on one ray or on lanes of rays (Lanes<F>: render/packet_grid.h
// runs it on 16), origin o and direction d per axis: [t0, t1] clipped to
// t >= 0, and whether it is not empty. The same operations for every F.
template <class F>
OPTIVOL_HD OPTIVOL_INLINE typename Lanes<F>::M intersect_slabs(const Bbox& b, const F o[3], const F d[3], F& t0,
                                                               F& t1) {
  using L = Lanes<F>;
  F tn = L::splat(0.0f), tf = L::splat(3.0e38f);
  for (int a = 0; a < 3; ++a) {
    const F inv = L::splat(1.0f) / d[a];
    const F ta = (L::splat(b.lo[a]) - o[a]) * inv, tb = (L::splat(b.hi[a]) - o[a]) * inv;
    const auto swap = ta > tb;
    const F lo = L::select(swap, tb, ta), hi = L::select(swap, ta, tb);
    // NaN (0 * inf, ray in the slab's plane) compares false and keeps the old bound.
    tn = L::select(lo > tn, lo, tn);
    tf = L::select(hi < tf, hi, tf);
  }
  t0 = tn;
  t1 = tf;
  return tn < tf;
}

// Slab test; returns false when the ray misses. [t0, t1] is clipped to t >= 0.
OPTIVOL_HD inline bool intersect(const Bbox& b, const Ray& r, float& t0, float& t1) {
  const float o[3] = {r.o.x, r.o.y, r.o.z}, d[3] = {r.d.x, r.d.y, r.d.z};
  return intersect_slabs(b, o, d, t0, t1);
}

}  // namespace optivol

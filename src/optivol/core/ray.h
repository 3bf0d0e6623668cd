#pragma once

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

// Slab test; returns false when the ray misses. [t0, t1] is clipped to t >= 0.
OPTIVOL_HD inline bool intersect(const Bbox& b, const Ray& r, float& t0, float& t1) {
  float tn = 0.0f, tf = 3.0e38f;
  for (int a = 0; a < 3; ++a) {
    const float inv = 1.0f / r.d[a];
    float ta = (b.lo[a] - r.o[a]) * inv;
    float tb = (b.hi[a] - r.o[a]) * inv;
    if (ta > tb) {
      const float s = ta;
      ta = tb;
      tb = s;
    }
    // NaN (0 * inf, ray in the slab's plane) compares false and keeps the old bound.
    if (ta > tn) tn = ta;
    if (tb < tf) tf = tb;
  }
  t0 = tn;
  t1 = tf;
  return tn < tf;
}

}  // namespace optivol

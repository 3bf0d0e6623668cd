// A convex clip region (issue 14, part 4: --crop and --clip-plane): the
// intersection of up to kMaxClipPlanes half-spaces n . x + d >= 0 (a crop
// box is six of them). A ray meets a convex region in one interval of t,
// so clipping is one more slab-like test where a ray meets the data: the
// medium outside the region is not there (every estimator integrates only
// inside it, and on meshes the cut is exact: the linear segments are cut
// at the plane and their end values interpolated).
#pragma once

#include <cstdint>

#include "optivol/core/affine.h"
#include "optivol/core/lanes.h"
#include "optivol/core/ray.h"
#include "optivol/core/vec.h"

namespace optivol {

constexpr int kMaxClipPlanes = 16;

struct ClipRegion {
  int32_t n = 0;
  Vec3 normal[kMaxClipPlanes];
  float d[kMaxClipPlanes] = {};

  OPTIVOL_HD bool active() const { return n > 0; }
  // Adds n . x + d >= 0; false when the region already has kMaxClipPlanes.
  bool add(Vec3 nrm, float dd) {
    if (n >= kMaxClipPlanes) return false;
    normal[n] = nrm;
    d[n] = dd;
    ++n;
    return true;
  }
  // The region in a frame y with x = A y (A: the frame's map to this
  // region's coordinates): n . (M y + b) + d = (M^T n) . y + (n . b + d).
  ClipRegion in_frame(const Affine3& A) const {
    ClipRegion r;
    r.n = n;
    for (int32_t i = 0; i < n; ++i) {
      const Vec3 c = normal[i];
      r.normal[i] = Vec3(A.m[0] * c.x + A.m[3] * c.y + A.m[6] * c.z, A.m[1] * c.x + A.m[4] * c.y + A.m[7] * c.z,
                         A.m[2] * c.x + A.m[5] * c.y + A.m[8] * c.z);
      r.d[i] = d[i] + dot(c, A.t);
    }
    return r;
  }
};

// Narrows [t0, t1] to where o + t d lies in the region, on one ray or on
// lanes of rays (the same operations for every F, as intersect_slabs);
// returns whether the interval is not empty. A ray parallel to a plane is
// kept or dropped whole by its side.
template <class F>
OPTIVOL_HD OPTIVOL_INLINE typename Lanes<F>::M clip_interval(const ClipRegion& c, const F o[3], const F d[3], F& t0,
                                                             F& t1) {
  using L = Lanes<F>;
  auto keep = t0 < t1;
  for (int32_t i = 0; i < c.n; ++i) {
    const Vec3 nrm = c.normal[i];
    const F nd = d[0] * nrm.x + d[1] * nrm.y + d[2] * nrm.z;
    const F nv = o[0] * nrm.x + o[1] * nrm.y + o[2] * nrm.z + L::splat(c.d[i]);
    const F t = -nv / nd;
    // Entering (nd > 0) raises t0, leaving (nd < 0) lowers t1; parallel
    // (nd == 0) keeps the ray where nv >= 0.
    t0 = L::select((nd > L::splat(0.0f)) & (t > t0), t, t0);
    t1 = L::select((nd < L::splat(0.0f)) & (t < t1), t, t1);
    keep = keep & !((nd == L::splat(0.0f)) & (nv < L::splat(0.0f)));
  }
  return keep & (t0 < t1);
}

OPTIVOL_HD inline bool clip_ray(const ClipRegion& c, const Ray& r, float& t0, float& t1) {
  const float o[3] = {r.o.x, r.o.y, r.o.z}, d[3] = {r.d.x, r.d.y, r.d.z};
  return clip_interval(c, o, d, t0, t1);
}

}  // namespace optivol

// Ray marching through a regular grid (survey §2.2): the ray's part inside the
// grid box [t_in, t_out] is cut at samples t_k = t_in + (k + u) dt, k = 0..K-1,
// with u in (0, 1] (u = 1 - jitter), plus the box boundaries themselves, so the
// first and last partial steps are integrated rather than dropped. Each
// consecutive pair of samples is one Segment handed to `visit`, front to back
// or back to front. Empty macrocells are jumped over (their segments are
// exactly E = 0, T = 1, see macrocell.h).
#pragma once

#include <cstdint>

#include "optivol/core/ray.h"
#include "optivol/integrate/segment.h"
#include "optivol/traverse/macrocell.h"

namespace optivol {

struct MarchSetup {
  float dt = 0.01f;        // step in world units
  bool skip_empty = true;  // use the macrocell mask
};

// Walks the segments of `ray` inside `box`. `cls.eval(u, f, optical)` classifies
// voxel-space point u; `to_voxel` maps world to voxel coordinates (affine).
// `visit(const Segment&)` returns false to stop (early ray termination).
// Returns the number of field samples taken.
template <bool FrontToBack, class Cls, class ToVoxel, class Visit>
OPTIVOL_HD OPTIVOL_INLINE uint64_t march_grid(const Cls& cls, const MacrocellView& mc, const Bbox& box,
                                              ToVoxel to_voxel, const Ray& ray, float jitter, const MarchSetup& setup,
                                              Visit&& visit) {
  float t_in, t_out;
  if (!intersect(box, ray, t_in, t_out)) return 0;
  const float dt = setup.dt;
  const float u = 1.0f - jitter;
  const float span = (t_out - t_in) / dt - u;  // interior k satisfy k < span
  const int64_t K = span > 0.0f ? int64_t(span) + (float(int64_t(span)) < span ? 1 : 0) : 0;
  auto t_of = [&](int64_t k) {
    if (k < 0) return t_in;
    if (k >= K) return t_out;
    const float t = t_in + (float(k) + u) * dt;
    return t < t_out ? t : t_out;
  };
  const Vec3 u0 = to_voxel(ray.o);
  const Vec3 du = to_voxel(ray.o + ray.d) - u0;  // voxel-space velocity per unit t
  auto voxel_at = [&](float t) { return u0 + du * t; };

  uint64_t samples = 0;
  Segment seg;
  // Current "near" sample, in marching order: k in [-1, K].
  int64_t k = FrontToBack ? -1 : K;
  float t = t_of(k), f;
  Optical o;
  cls.eval(voxel_at(t), f, o);
  ++samples;
  // Samples before (front to back) or after (back to front) this parameter lie
  // in a macrocell already known to be non-empty and need no check.
  float t_known = FrontToBack ? -3.0e38f : 3.0e38f;
  for (;;) {
    if (FrontToBack ? k >= K : k < 0) break;
    if (setup.skip_empty && (FrontToBack ? t >= t_known : t <= t_known)) {
      int32_t cx, cy, cz;
      const Vec3 uk = voxel_at(t);
      if (!mc.is_empty(uk, cx, cy, cz)) {
        t_known = mc.boundary_t(u0, du, cx, cy, cz, FrontToBack);
      } else {
        const float tb = mc.boundary_t(u0, du, cx, cy, cz, FrontToBack);
        int64_t k2;
        if (FrontToBack) {
          // Last sample at or before the macrocell's exit.
          const float x = (tb - t_in) / dt - u;
          k2 = tb >= t_out ? K : (x < 0.0f ? -1 : int64_t(x));
          if (k2 > K) k2 = K;
          if (k2 > k) {
            k = k2;
            t = t_of(k);
            cls.eval(voxel_at(t), f, o);
            ++samples;
            if (k >= K) break;
          }
        } else {
          // First sample at or after the macrocell's entry.
          const float x = (tb - t_in) / dt - u;
          k2 = tb <= t_in ? -1 : (x <= 0.0f ? 0 : int64_t(x) + (float(int64_t(x)) < x ? 1 : 0));
          if (k2 < -1) k2 = -1;
          if (k2 < k) {
            k = k2;
            t = t_of(k);
            cls.eval(voxel_at(t), f, o);
            ++samples;
            if (k < 0) break;
          }
        }
      }
    }
    const int64_t kn = FrontToBack ? k + 1 : k - 1;
    const float tn = t_of(kn);
    float fn;
    Optical on;
    cls.eval(voxel_at(tn), fn, on);
    ++samples;
    if (FrontToBack) {
      seg.ds = tn - t;
      seg.f_front = f;
      seg.f_back = fn;
      seg.front = o;
      seg.back = on;
    } else {
      seg.ds = t - tn;
      seg.f_front = fn;
      seg.f_back = f;
      seg.front = on;
      seg.back = o;
    }
    if (seg.ds < 0.0f) seg.ds = 0.0f;
    k = kn;
    t = tn;
    f = fn;
    o = on;
    if (!visit(seg)) break;
  }
  return samples;
}

}  // namespace optivol

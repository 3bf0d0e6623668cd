// Affine maps x -> M x + t (row-major M), e.g. a grid's index-to-world
// placement: rotations, flips, anisotropic spacing and shear included.
#pragma once

#include <cmath>

#include "optivol/core/ray.h"
#include "optivol/core/vec.h"

namespace optivol {

struct Affine3 {
  float m[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  Vec3 t;

  OPTIVOL_HD constexpr Vec3 linear(Vec3 v) const {
    return {m[0] * v.x + m[1] * v.y + m[2] * v.z, m[3] * v.x + m[4] * v.y + m[5] * v.z,
            m[6] * v.x + m[7] * v.y + m[8] * v.z};
  }
  OPTIVOL_HD constexpr Vec3 operator()(Vec3 p) const { return linear(p) + t; }
  // The column of M for index axis a (the world step of one index along a).
  OPTIVOL_HD constexpr Vec3 column(int a) const { return {m[a], m[3 + a], m[6 + a]}; }

  // The linear part's transpose, t zero: called on a placement's inverse it
  // is A^-T, the map of index-space gradients (normals) to world.
  OPTIVOL_HD constexpr Affine3 linear_transpose() const {
    Affine3 r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r.m[3 * i + j] = m[3 * j + i];
    return r;
  }

  static constexpr Affine3 scale_translate(Vec3 s, Vec3 o) {
    Affine3 a;
    a.m[0] = s.x;
    a.m[4] = s.y;
    a.m[8] = s.z;
    a.t = o;
    return a;
  }
  // The inverse map (computed in double); `ok` false when M is singular.
  Affine3 inverse(bool* ok = nullptr) const {
    const double a = m[0], b = m[1], c = m[2], d = m[3], e = m[4], f = m[5], g = m[6], h = m[7], i = m[8];
    const double A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
    const double det = a * A + b * B + c * C;
    Affine3 r;
    if (ok) *ok = std::fabs(det) > 0 && std::isfinite(det);
    if (!(std::fabs(det) > 0)) return r;
    const double inv = 1.0 / det;
    const double v[9] = {A * inv, -(b * i - c * h) * inv, (b * f - c * e) * inv,
                         B * inv, (a * i - c * g) * inv,  -(a * f - c * d) * inv,
                         C * inv, -(a * h - b * g) * inv, (a * e - b * d) * inv};
    for (int k = 0; k < 9; ++k) r.m[k] = float(v[k]);
    const Vec3 ti = r.linear(t);
    r.t = -ti;
    return r;
  }
};

// The world box of a box's 8 corners under `a`.
inline Bbox transformed_bounds(const Affine3& a, const Bbox& b) {
  Vec3 lo(INFINITY), hi(-INFINITY);
  for (int c = 0; c < 8; ++c) {
    const Vec3 p = a(Vec3(c & 1 ? b.hi.x : b.lo.x, c & 2 ? b.hi.y : b.lo.y, c & 4 ? b.hi.z : b.lo.z));
    lo = vmin(lo, p);
    hi = vmax(hi, p);
  }
  return {lo, hi};
}

}  // namespace optivol

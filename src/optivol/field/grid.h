// Regular grids (survey §2.2): the View read by kernels, and the host Owner.
//
// Convention (issue 2): sample (i,j,k) sits at origin + (i,j,k)*spacing
// (vertex-centred, as VTK point data), samples are stored x fastest, and the
// medium fills exactly [origin, origin + (dims-1)*spacing]; outside it is empty.
#pragma once

#include <cstddef>
#include <cstdint>

#include "optivol/core/ray.h"
#include "optivol/core/vec.h"
#include "optivol/modes.h"

namespace optivol {

enum class DType : uint8_t { U8, I16, U16, F32 };

// Calls fn(T{}) with the sample type of t: the one dispatch from a runtime
// dtype to the templates over it.
template <class Fn>
void with_dtype(DType t, Fn&& fn) {
  switch (t) {
    case DType::U8: fn(uint8_t{}); break;
    case DType::I16: fn(int16_t{}); break;
    case DType::U16: fn(uint16_t{}); break;
    case DType::F32: fn(float{}); break;
  }
}

// Reconstruction of the scalar between samples (survey §3.1, with the
// gradient estimators in field/gradient.h):
//  - trilinear: the 8 samples of the cell; C0, exact for trilinear fields;
//  - nearest: the closest sample;
//  - bspline: the tricubic B-spline filter on the 4^3 samples around the cell
//    (approximating, C2, weights in [0, 1]: no overshoot; reproduces linear
//    fields, and quadratics up to the constant f''/6 per axis h^2);
//  - catmull-rom: the tricubic Catmull–Rom spline (interpolating, C1,
//    reproduces quadratics; overshoots by up to 47.7% of the local range).
// Outside the grid the cubic filters repeat the boundary sample.
// Interpolation: optivol/modes.h (a RenderOptions mode).

// Weights of the 4 samples i-1..i+2 at fraction t of cell i for the cubic
// filters, and the B-spline's derivative weights (d/dt).
template <Interpolation I>
OPTIVOL_HD OPTIVOL_INLINE void cubic_weights(float t, float w[4]) {
  const float t2 = t * t, t3 = t2 * t;
  if constexpr (I == Interpolation::BSpline) {
    const float s = 1.0f - t;
    w[0] = s * s * s * (1.0f / 6.0f);
    w[1] = (3.0f * t3 - 6.0f * t2 + 4.0f) * (1.0f / 6.0f);
    w[2] = (-3.0f * t3 + 3.0f * t2 + 3.0f * t + 1.0f) * (1.0f / 6.0f);
    w[3] = t3 * (1.0f / 6.0f);
  } else {
    w[0] = 0.5f * (-t3 + 2.0f * t2 - t);
    w[1] = 0.5f * (3.0f * t3 - 5.0f * t2 + 2.0f);
    w[2] = 0.5f * (-3.0f * t3 + 4.0f * t2 + t);
    w[3] = 0.5f * (t3 - t2);
  }
}
OPTIVOL_HD OPTIVOL_INLINE void bspline_derivative_weights(float t, float w[4]) {
  const float s = 1.0f - t;
  w[0] = -0.5f * s * s;
  w[1] = 1.5f * t * t - 2.0f * t;
  w[2] = -1.5f * t * t + t + 0.5f;
  w[3] = 0.5f * t * t;
}
// A bound on how far a reconstruction leaves the range [lo, hi] of the
// samples it reads: within [lo - k (hi - lo), hi + k (hi - lo)], k the
// negative weight mass; it reads samples up to `halo` beyond its cell.
// Catmull–Rom: per axis the negative weights sum to t (1 - t) / 2 <= 1/8,
// so the absolute weights of the tensor product sum to at most 1.25^3 and
// its negative ones to (1.25^3 - 1) / 2.
OPTIVOL_HD constexpr float overshoot(Interpolation i) {
  return i == Interpolation::CatmullRom ? (1.953125f - 1.0f) * 0.5f : 0.0f;
}
OPTIVOL_HD constexpr int halo(Interpolation i) {
  return i == Interpolation::BSpline || i == Interpolation::CatmullRom ? 1 : 0;
}

// The trilinear blend of a cell's 8 samples c_xyz at fractions (fx, fy, fz),
// x first (every reconstruction of a trilinear field rounds the same).
OPTIVOL_HD OPTIVOL_INLINE float trilinear_blend(float c000, float c100, float c010, float c110, float c001, float c101,
                                                float c011, float c111, float fx, float fy, float fz) {
  const float c00 = c000 + fx * (c100 - c000), c10 = c010 + fx * (c110 - c010);
  const float c01 = c001 + fx * (c101 - c001), c11 = c011 + fx * (c111 - c011);
  const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
  return c0 + fz * (c1 - c0);
}

// Plain-data view of a grid of T (trivially copyable; pointers + sizes).
template <class T>
struct GridView {
  const T* data = nullptr;
  int32_t nx = 0, ny = 0, nz = 0;
  Vec3 origin;
  Vec3 spacing{1, 1, 1};
  Vec3 inv_spacing{1, 1, 1};

  OPTIVOL_HD Bbox bounds() const {
    return {origin, origin + Vec3(float(nx - 1), float(ny - 1), float(nz - 1)) * spacing};
  }
  OPTIVOL_HD size_t index(int i, int j, int k) const {
    return size_t(i) + size_t(nx) * (size_t(j) + size_t(ny) * size_t(k));
  }
  OPTIVOL_HD float at(int i, int j, int k) const { return float(data[index(i, j, k)]); }

  // Continuous voxel coordinates of a world point.
  OPTIVOL_HD Vec3 to_voxel(Vec3 p) const { return (p - origin) * inv_spacing; }

  // Trilinear reconstruction at voxel coordinates u. Callers sample inside the
  // grid box; the cell index is clamped so that points a rounding error outside
  // reuse the boundary cell (extrapolating by that rounding error).
  OPTIVOL_HD OPTIVOL_INLINE float trilinear(Vec3 u) const {
    float fx, fy, fz;
    const size_t sy = size_t(nx), sz = size_t(nx) * size_t(ny);
    const T* p = data + cell_index(u, nx, ny, nz, fx, fy, fz);
    const float c000 = float(p[0]), c100 = float(p[1]);
    const float c010 = float(p[sy]), c110 = float(p[sy + 1]);
    const float c001 = float(p[sz]), c101 = float(p[sz + 1]);
    const float c011 = float(p[sz + sy]), c111 = float(p[sz + sy + 1]);
    return trilinear_blend(c000, c100, c010, c110, c001, c101, c011, c111, fx, fy, fz);
  }

  // Nearest-sample reconstruction at voxel coordinates u.
  OPTIVOL_HD OPTIVOL_INLINE float nearest(Vec3 u) const {
    return at(round_clamp(u.x, nx), round_clamp(u.y, ny), round_clamp(u.z, nz));
  }

  // The 4 sample indices around u's cell along one axis (clamped to the
  // grid: the boundary sample repeats) and u's fraction in the cell.
  OPTIVOL_HD static OPTIVOL_INLINE void cubic_taps(float u, int n, int idx[4], float& f) {
    int i;
    cell(u, n, i, f);
    for (int a = 0; a < 4; ++a) {
      const int c = i - 1 + a;
      idx[a] = c < 0 ? 0 : (c > n - 1 ? n - 1 : c);
    }
  }

  // Tricubic reconstruction (B-spline or Catmull–Rom) at voxel coordinates u.
  template <Interpolation I>
  OPTIVOL_HD OPTIVOL_INLINE float tricubic(Vec3 u) const {
    int ix[4], iy[4], iz[4];
    float fx, fy, fz, wx[4], wy[4], wz[4];
    cubic_taps(u.x, nx, ix, fx);
    cubic_taps(u.y, ny, iy, fy);
    cubic_taps(u.z, nz, iz, fz);
    cubic_weights<I>(fx, wx);
    cubic_weights<I>(fy, wy);
    cubic_weights<I>(fz, wz);
    float acc = 0.0f;
    for (int c = 0; c < 4; ++c) {
      float ay = 0.0f;
      for (int b = 0; b < 4; ++b) {
        const T* row = data + size_t(nx) * (size_t(iy[b]) + size_t(ny) * size_t(iz[c]));
        const float ax = wx[0] * float(row[ix[0]]) + wx[1] * float(row[ix[1]]) + wx[2] * float(row[ix[2]]) +
                         wx[3] * float(row[ix[3]]);
        ay += wy[b] * ax;
      }
      acc += wz[c] * ay;
    }
    return acc;
  }

  // The gradient of the tricubic B-spline reconstruction at u, in index units
  // (the analytic derivative of the filter: survey §3.1, Bentum et al.).
  OPTIVOL_HD OPTIVOL_INLINE Vec3 bspline_gradient(Vec3 u) const {
    int ix[4], iy[4], iz[4];
    float fx, fy, fz, wx[4], wy[4], wz[4], dx[4], dy[4], dz[4];
    cubic_taps(u.x, nx, ix, fx);
    cubic_taps(u.y, ny, iy, fy);
    cubic_taps(u.z, nz, iz, fz);
    cubic_weights<Interpolation::BSpline>(fx, wx);
    cubic_weights<Interpolation::BSpline>(fy, wy);
    cubic_weights<Interpolation::BSpline>(fz, wz);
    bspline_derivative_weights(fx, dx);
    bspline_derivative_weights(fy, dy);
    bspline_derivative_weights(fz, dz);
    float gx = 0.0f, gy = 0.0f, gz = 0.0f;
    for (int c = 0; c < 4; ++c)
      for (int b = 0; b < 4; ++b) {
        const T* row = data + size_t(nx) * (size_t(iy[b]) + size_t(ny) * size_t(iz[c]));
        float sx = 0.0f, sdx = 0.0f;
        for (int a = 0; a < 4; ++a) {
          const float v = float(row[ix[a]]);
          sx += wx[a] * v;
          sdx += dx[a] * v;
        }
        gx += wz[c] * wy[b] * sdx;
        gy += wz[c] * dy[b] * sx;
        gz += dz[c] * wy[b] * sx;
      }
    return {gx, gy, gz};
  }

  template <Interpolation I>
  OPTIVOL_HD OPTIVOL_INLINE float sample(Vec3 u) const {
    if constexpr (I == Interpolation::Trilinear)
      return trilinear(u);
    else if constexpr (I == Interpolation::Nearest)
      return nearest(u);
    else
      return tricubic<I>(u);
  }

  // Cell index i in [0, n-2] and fraction f in [0, 1] of coordinate u (clamped).
  OPTIVOL_HD static OPTIVOL_INLINE void cell(float u, int n, int& i, float& f) {
    int ii = int(u);  // truncation; u > -1 inside the box
    ii = ii < 0 ? 0 : (ii > n - 2 ? n - 2 : ii);
    i = ii;
    f = u - float(ii);
  }
  // The cell of voxel coordinates u in an nx x ny x nz grid (cell() on each
  // axis): the linear index of its first corner, and u's fractions in it.
  OPTIVOL_HD static OPTIVOL_INLINE size_t cell_index(Vec3 u, int nx, int ny, int nz, float& fx, float& fy, float& fz) {
    int i, j, k;
    cell(u.x, nx, i, fx);
    cell(u.y, ny, j, fy);
    cell(u.z, nz, k, fz);
    return size_t(i) + size_t(nx) * (size_t(j) + size_t(ny) * size_t(k));
  }
  OPTIVOL_HD static OPTIVOL_INLINE int round_clamp(float u, int n) {
    int i = int(u + 0.5f);
    return i < 0 ? 0 : (i > n - 1 ? n - 1 : i);
  }
};

}  // namespace optivol

// Gradient estimators on regular grids (survey §3.1; Möller et al. 1997):
// the gradient at grid points by a finite-difference operator, and between
// them the trilinear interpolation of those (so every estimator is continuous
// and exact for linear fields). Results are in world units: d f / d x per
// world unit, anisotropic spacing included.
//  - central: (f[i+1] - f[i-1]) / 2h, one-sided at the faces; second order,
//    exact for quadratics at grid points;
//  - forward: (f[i+1] - f[i]) / h (backward at the last sample); first order;
//  - sobel: the 3x3x3 Sobel operator, central differences smoothed by
//    (1, 2, 1) in the two other axes;
//  - zucker-hummel: the 3x3x3 Zucker–Hummel operator, each of the 26
//    neighbours weighted by its direction cosine along the axis.
//  - regression: Neumann et al.'s 4D linear regression, the hyperplane
//    f ~ w + g . d fitted by weighted least squares to the 3x3x3
//    neighbourhood (weights 1/|d|, the centre 1); neighbours outside the grid
//    are left out, not clamped, so it stays exact for linear fields at the
//    faces too (in the interior its gradient coincides with Zucker–Hummel's,
//    as Neumann et al. note; its offset w is a smoothed value);
//  - bspline: the analytic derivative of the tricubic B-spline reconstruction
//    (field/grid.h), evaluated at the sample itself rather than at grid
//    points: continuous (C1), exact for quadratics everywhere inside;
//  - cell: the analytic derivative of the trilinear reconstruction itself in
//    the sample's cell (cell_gradient), from the cell's 8 samples alone: the
//    gradient of the field that is rendered, exact for trilinear fields
//    (a + bx + cy + dz + exy + fyz + gxz + hxyz) everywhere, first order
//    otherwise (f = x^2: the cell's chord slope, off by h |1 - 2 fx| f''/2),
//    and discontinuous across the cells' faces (the survey's "first
//    derivative of the interpolation function" with the linear filter; the
//    meshes' `cell` gradient is the same for linear tetrahedra).
// The 3D operators are normalized to be exact for linear fields; being
// symmetric, they are exact for quadratics at interior grid points too.
#pragma once

#include <cmath>
#include <cstdint>

#include "optivol/core/half.h"
#include "optivol/core/lanes.h"
#include "optivol/field/grid.h"

namespace optivol {

enum class GradientEstimator : uint8_t { Central, Forward, Sobel, ZuckerHummel, Regression, BSpline, Cell };

// The derivative of trilinear_blend (field/grid.h) in its cell, index units,
// on one lane or many (core/lanes.h: the packet kernel takes it from the
// corners it has loaded for the value): the corners' differences along each
// axis blended at the two other fractions, in trilinear_blend's order (x,
// then y, then z) where the blend's own partial sums serve.
template <class F>
OPTIVOL_HD OPTIVOL_INLINE void trilinear_derivative(F c000, F c100, F c010, F c110, F c001, F c101, F c011, F c111,
                                                    F fx, F fy, F fz, F& gx, F& gy, F& gz) {
  const F x00 = c100 - c000, x10 = c110 - c010, x01 = c101 - c001, x11 = c111 - c011;
  const F x0 = x00 + fy * (x10 - x00), x1 = x01 + fy * (x11 - x01);
  gx = x0 + fz * (x1 - x0);
  const F c00 = c000 + fx * x00, c10 = c010 + fx * x10, c01 = c001 + fx * x01, c11 = c011 + fx * x11;
  const F y0 = c10 - c00, y1 = c11 - c01;
  gy = y0 + fz * (y1 - y0);
  gz = (c01 + fy * (c11 - c01)) - (c00 + fy * (c10 - c00));
}

// The gradient of the trilinear reconstruction (GridView::trilinear, the
// same cell and fractions) at voxel coordinates u, index units.
template <class T>
OPTIVOL_HD inline Vec3 cell_gradient(const GridView<T>& g, Vec3 u) {
  float fx, fy, fz;
  const size_t sy = size_t(g.nx), sz = size_t(g.nx) * size_t(g.ny);
  const T* p = g.data + GridView<T>::cell_index(u, g.nx, g.ny, g.nz, fx, fy, fz);
  Vec3 r;
  trilinear_derivative<float>(float(p[0]), float(p[1]), float(p[sy]), float(p[sy + 1]), float(p[sz]), float(p[sz + 1]),
                              float(p[sz + sy]), float(p[sz + sy + 1]), fx, fy, fz, r.x, r.y, r.z);
  return r;
}

namespace detail {
template <class T>
OPTIVOL_HD inline float at_clamped(const GridView<T>& g, int i, int j, int k) {
  i = i < 0 ? 0 : (i > g.nx - 1 ? g.nx - 1 : i);
  j = j < 0 ? 0 : (j > g.ny - 1 ? g.ny - 1 : j);
  k = k < 0 ? 0 : (k > g.nz - 1 ? g.nz - 1 : k);
  return g.at(i, j, k);
}

// d/dx in index units by central differences, one-sided at the faces.
template <class T>
OPTIVOL_HD inline float central_1d(const GridView<T>& g, int i, int j, int k, int axis) {
  const int n = axis == 0 ? g.nx : (axis == 1 ? g.ny : g.nz);
  const int c = axis == 0 ? i : (axis == 1 ? j : k);
  auto f = [&](int d) { return g.at(axis == 0 ? i + d : i, axis == 1 ? j + d : j, axis == 2 ? k + d : k); };
  if (c == 0) return f(1) - f(0);
  if (c == n - 1) return f(0) - f(-1);
  return 0.5f * (f(1) - f(-1));
}
}  // namespace detail

// Gradient at grid point (i, j, k) in index units (per sample step).
template <class T>
OPTIVOL_HD inline Vec3 grid_gradient(const GridView<T>& g, int i, int j, int k, GradientEstimator e) {
  Vec3 r;
  switch (e) {
    case GradientEstimator::Central:
      for (int a = 0; a < 3; ++a) r[a] = detail::central_1d(g, i, j, k, a);
      break;
    case GradientEstimator::Forward: {
      const int n[3] = {g.nx, g.ny, g.nz}, c[3] = {i, j, k};
      for (int a = 0; a < 3; ++a) {
        const int d[3] = {a == 0, a == 1, a == 2};
        r[a] = c[a] + 1 < n[a] ? g.at(i + d[0], j + d[1], k + d[2]) - g.at(i, j, k)
                               : g.at(i, j, k) - g.at(i - d[0], j - d[1], k - d[2]);
      }
      break;
    }
    case GradientEstimator::Sobel:
    case GradientEstimator::ZuckerHummel: {
      // Sum over the 26 neighbours of w(d) f(p + d) per axis, normalized by
      // sum w(d) d_axis so that f = x gives exactly 1. Near faces the clamped
      // neighbours make it one-sided (and no longer exact).
      float s[3] = {0, 0, 0}, norm[3] = {0, 0, 0};
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int d[3] = {dx, dy, dz};
            const float v = detail::at_clamped(g, i + dx, j + dy, k + dz);
            const float len = std::sqrt(float(dx * dx + dy * dy + dz * dz));
            for (int a = 0; a < 3; ++a) {
              if (d[a] == 0) continue;
              float w;
              if (e == GradientEstimator::Sobel) {
                const int o1 = d[(a + 1) % 3], o2 = d[(a + 2) % 3];
                w = float(d[a]) * float(2 - o1 * o1) * float(2 - o2 * o2);
              } else {
                w = float(d[a]) / len;
              }
              s[a] += w * v;
              norm[a] += w * float(d[a]);
            }
          }
      for (int a = 0; a < 3; ++a) r[a] = s[a] / norm[a];
      break;
    }
    case GradientEstimator::Regression: {
      // Normal equations M (g, w) = b of the weighted fit, M = sum w_k x_k
      // x_k^T with x_k = (d, 1); symmetric positive definite (4+ points not
      // coplanar), solved by Gaussian elimination in double.
      double M[4][5] = {};
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int p[3] = {i + dx, j + dy, k + dz};
            if (p[0] < 0 || p[1] < 0 || p[2] < 0 || p[0] >= g.nx || p[1] >= g.ny || p[2] >= g.nz) continue;
            const int d2 = dx * dx + dy * dy + dz * dz;
            const double w = d2 == 0 ? 1.0 : 1.0 / std::sqrt(double(d2));
            const double x[4] = {double(dx), double(dy), double(dz), 1.0};
            const double v = g.at(p[0], p[1], p[2]);
            for (int a = 0; a < 4; ++a) {
              for (int b = 0; b < 4; ++b) M[a][b] += w * x[a] * x[b];
              M[a][4] += w * x[a] * v;
            }
          }
      for (int c = 0; c < 4; ++c)
        for (int a = c + 1; a < 4; ++a) {
          const double m = M[a][c] / M[c][c];
          for (int b = c; b < 5; ++b) M[a][b] -= m * M[c][b];
        }
      double x[4];
      for (int a = 3; a >= 0; --a) {
        double t = M[a][4];
        for (int b = a + 1; b < 4; ++b) t -= M[a][b] * x[b];
        x[a] = t / M[a][a];
      }
      r = Vec3(float(x[0]), float(x[1]), float(x[2]));
      break;
    }
    case GradientEstimator::BSpline:
      // Continuous: at a grid point it is the filter's derivative there.
      r = g.bspline_gradient(Vec3(float(i), float(j), float(k)));
      break;
    case GradientEstimator::Cell:
      // Discontinuous at grid points: the derivative in the cell that
      // GridView::cell assigns the point to.
      r = cell_gradient(g, Vec3(float(i), float(j), float(k)));
      break;
  }
  return r;
}

// A gradient volume: one world-unit gradient per grid point, trilinearly
// interpolated at voxel coordinates u, stored in 4 bytes per grid point as a
// unit normal and a magnitude:
//  - the normal in octahedral coordinates (Meyer et al. 2010; Cigolle et al.
//    2014, "A survey of efficient representations for independent unit
//    vectors"), 11 bits each: n maps to p = (n_x, n_y) / |n|_1, the lower
//    hemisphere folded over the diamond's edges, and each coordinate of p in
//    [-1, 1] is rounded to a multiple of 2/2047;
//  - the magnitude m as a 10-bit float relative to S = scale (1 + 2^-8), just
//    above the volume's largest magnitude `scale`: 3 exponent bits and 7
//    mantissa bits, r = m/S = 2^(e-8) (1 + f/128) for e = 1..7, and
//    r = f 2^-14 for e = 0 (gradual underflow below 2^-7).
// The magnitude's bits matter as much as the normal's: a trilinearly
// interpolated gradient mixes its corners' directions by their magnitudes
// (on ch2better's tissue boundaries, 11 + 11 + 10 bits gave interpolated
// normals within 1.2e-3 rad at the 99th percentile, 12 + 12 + 8 with a
// square-root magnitude 4.3e-3).
// Error bounds (Gradient.QuantizedGradientsWithinTheirBounds):
//  - normal: rounding moves p by at most |dp| = sqrt(2)/2047; the decode
//    p -> (p_x, p_y, 1 - |p_x| - |p_y|) / |.| stretches by at most 3 (the
//    unnormalized vector moves by at most sqrt(3)|dp| and has length >= 1/sqrt(3);
//    the fold is an isometry), so the normal is within kGradientNormalError
//    = 3 sqrt(2)/2047 = 2.07e-3 rad of the estimator's;
//  - magnitude: half a step, |m' - m| <= 2^-8 m + 2^-15 S;
//  - hence |g' - g| <= gradient_code_error(m, scale) = the magnitude bound +
//    m kGradientNormalError at each grid point, and the interpolated gradient
//    (a convex combination) within the largest of its 8 corners' bounds.
// A shading normal n = g/|g| then errs by at most 2|g' - g|/|g| (Lambert's
// n.l by as much).
constexpr float kGradientNormalError = 2.0727e-3f;            // 3 sqrt(2) / 2047, rad
constexpr float kGradientScaleMargin = 1.0f + 1.0f / 256.0f;  // S / scale
// Half the magnitude code's smallest step, 2^-15 S.
OPTIVOL_HD inline float gradient_code_resolution(float scale) {
  return scale * kGradientScaleMargin * (1.0f / 32768.0f);
}
OPTIVOL_HD inline float gradient_magnitude_error(float m, float scale) {
  return m * (1.0f / 256.0f) + gradient_code_resolution(scale);
}
OPTIVOL_HD inline float gradient_code_error(float m, float scale) {
  return gradient_magnitude_error(m, scale) + m * kGradientNormalError;
}

// The 4-byte code of gradient (x, y, z), with inv_scale = 1 / the volume's
// largest magnitude (0 for a zero gradient: it decodes to exactly 0), on one
// lane or many (core/lanes.h: the volume's build encodes 16 at a time).
// Rounding to nearest throughout (ties up), by the float's bits.
template <class F>
OPTIVOL_HD OPTIVOL_INLINE typename Lanes<F>::I encode_gradient_lanes(F x, F y, F z, float inv_scale) {
  using L = Lanes<F>;
  using I = typename L::I;
  const F zero = L::splat(0.0f), one = L::splat(1.0f);
  auto abs = [&](F a) { return L::select(a < 0.0f, -a, a); };
  const F m2 = x * x + y * y + z * z;
  // (A zero gradient divides by 1, so every lane stays finite.)
  const F l1 = L::select(m2 > zero, abs(x) + abs(y) + abs(z), one);
  F u = x / l1, v = y / l1;
  // The lower hemisphere folded over the diamond's edges.
  const F fu = (1.0f - abs(v)) * L::select(u >= 0.0f, one, -one);
  const F fv = (1.0f - abs(u)) * L::select(v >= 0.0f, one, -one);
  const auto lower = z < 0.0f;
  u = L::select(lower, fu, u);
  v = L::select(lower, fv, v);
  auto q11 = [&](F a) {
    const I q = L::trunc((a * 0.5f + 0.5f) * 2047.0f + 0.5f);
    return L::select_i(q < 0, L::splat_i(0), L::select_i(q > 2047, L::splat_i(2047), q));
  };
  // The magnitude's 10-bit float: r = 1.m 2^x from the bits, e = x + 8 and
  // the mantissa's top 7 bits rounded (a carry moves to the next exponent);
  // below 2^-7, f = round(r 2^14).
  const F r = L::min(L::sqrt(m2) * inv_scale / kGradientScaleMargin, one);
  const I bits = L::bits(r);
  const I ex = ((bits >> 23) & 0xff) - 127;
  // Normal: e = x + 8, f rounded; a carry (f = 128) moves to e + 1; e = 7 at most.
  I fn = ((bits & 0x7fffff) + 0x8000) >> 16;
  I en = ex + 8;
  const auto carry = fn == 128;
  fn = L::select_i(carry, L::splat_i(0), fn);
  en = L::select_i(carry, en + 1, en);
  const auto top = en > 7;
  fn = L::select_i(top, L::splat_i(127), fn);
  en = L::select_i(top, L::splat_i(7), en);
  // Gradual underflow: e = 0, f = round(r 2^14); f = 128 is e = 1, f = 0.
  const I fs = L::trunc(r * 16384.0f + 0.5f);
  const auto up = fs == 128;
  const I es = L::select_i(up, L::splat_i(1), L::splat_i(0));
  const I fsub = L::select_i(up, L::splat_i(0), fs);
  const auto normal = ex >= -7;
  const I e = L::select_i(normal, en, es), f = L::select_i(normal, fn, fsub);
  const I code = q11(u) | (q11(v) << 11) | (((e << 7) | f) << 22);
  return L::select_i(m2 > zero, code, L::splat_i(0));
}
inline uint32_t encode_gradient(Vec3 g, float inv_scale) {
  return uint32_t(encode_gradient_lanes<float>(g.x, g.y, g.z, inv_scale));
}

// The gradient of code w times S, on one lane or many (core/lanes.h): the
// octahedral decode with the fold as n_xy += (n_xy >= 0 ? -t : t),
// t = max(-n_z, 0), normalized, times the magnitude, whose 10-bit float is
// built as a float's bits (exponent e - 8 + 127, the mantissa's top 7 bits)
// or, for e = 0, as f 2^-14.
template <class F, class I>
OPTIVOL_HD OPTIVOL_INLINE void decode_gradient(I w, float scale, F& x, F& y, F& z) {
  using L = Lanes<F>;
  constexpr float k11 = 2.0f / 2047.0f;
  const F u = L::to_float(w & 0x7ff) * k11 - 1.0f;
  const F v = L::to_float((w >> 11) & 0x7ff) * k11 - 1.0f;
  const I e = (w >> 29) & 7, f = (w >> 22) & 127;
  const F normal = L::from_bits(((e + 119) << 23) | (f << 16));
  const F r = L::select(e == 0, L::to_float(f) * (1.0f / 16384.0f), normal);
  const F au = L::select(u < 0.0f, -u, u), av = L::select(v < 0.0f, -v, v);
  const F nz = 1.0f - au - av;
  const F t = L::max(-nz, L::splat(0.0f));
  const F nx = u + L::select(u >= 0.0f, -t, t), ny = v + L::select(v >= 0.0f, -t, t);
  const F k = r * (scale * kGradientScaleMargin) / L::sqrt(nx * nx + ny * ny + nz * nz);
  x = nx * k;
  y = ny * k;
  z = nz * k;
}

// The precomputed volume's encoding: 8-byte halves (x y z 0 per grid point,
// as g / scale with scale the largest component, so each lies in [-1, 1]:
// 11 significant bits, normals within about 5e-4 rad) or the 4-byte codes
// above. Auto takes halves up to kHalfGradientMaxSamples (128 MiB of
// gradients) and codes beyond, where memory matters more than the last bits.
enum class GradientEncoding : uint8_t { Auto, Half, Compact };
constexpr size_t kHalfGradientMaxSamples = size_t(1) << 24;

struct GradientView {
  // compact: one code per grid point; half: two words per grid point (x y z 0 halves)
  const uint32_t* data = nullptr;
  int32_t nx = 0, ny = 0, nz = 0;
  float scale = 1;  // compact: the largest magnitude; half: the largest component
  bool compact = true;
  // The halves at grid point i, unscaled.
  OPTIVOL_HD OPTIVOL_INLINE Vec3 halves(size_t i) const {
    const uint16_t* q = reinterpret_cast<const uint16_t*>(data) + 4 * i;
    return Vec3(half_to_float(q[0]), half_to_float(q[1]), half_to_float(q[2]));
  }
  // The world-unit gradient at grid point i.
  OPTIVOL_HD OPTIVOL_INLINE Vec3 point(size_t i) const {
    if (!compact) return halves(i) * scale;
    Vec3 g;
    decode_gradient<float>(int32_t(data[i]), scale, g.x, g.y, g.z);
    return g;
  }
  OPTIVOL_HD OPTIVOL_INLINE Vec3 at(Vec3 u) const {
    float fx, fy, fz;
    const size_t b = GridView<float>::cell_index(u, nx, ny, nz, fx, fy, fz);
    return at_cell(b, fx, fy, fz);
  }
  // The interpolation in the cell whose first corner is grid point b (the
  // halves interpolated unscaled, then scaled).
  OPTIVOL_HD OPTIVOL_INLINE Vec3 at_cell(size_t b, float fx, float fy, float fz) const {
    const size_t sy = size_t(nx), sz = size_t(nx) * size_t(ny);
    auto lerp3 = [](Vec3 a, Vec3 c, float w) { return a + (c - a) * w; };
    auto cell = [&](auto&& p) {
      const Vec3 c00 = lerp3(p(b), p(b + 1), fx), c10 = lerp3(p(b + sy), p(b + sy + 1), fx);
      const Vec3 c01 = lerp3(p(b + sz), p(b + sz + 1), fx);
      const Vec3 c11 = lerp3(p(b + sz + sy), p(b + sz + sy + 1), fx);
      return lerp3(lerp3(c00, c10, fy), lerp3(c01, c11, fy), fz);
    };
    if (!compact) return cell([&](size_t i) { return halves(i); }) * scale;
    const Vec3 g = cell([&](size_t i) { return point(i); });
    return dot(g, g) < resolution2() ? Vec3() : g;
  }
  // Compact codes: interpolants shorter than half the code's smallest
  // magnitude step, 2^-15 S, are zero: they are what is left of corners that
  // cancel, and their direction is rounding noise (a face sample with weight
  // 1 on a zero corner gives 0 or 1e-9 depending on the order of the
  // operations, and the shading normal of the one is glow, of the other a
  // lit surface).
  OPTIVOL_HD OPTIVOL_INLINE float resolution2() const {
    const float r = gradient_code_resolution(scale);
    return r * r;
  }
};

// Where a shaded sample's gradient comes from (world units), chosen per
// frame: the precomputed gradient volume (8-byte halves or 4-byte codes),
// the same estimator computed on the fly at the cell's 8 grid points and
// interpolated (no memory, float precision), or the B-spline or trilinear
// (cell) derivative at the sample.
struct GradientSource {
  enum class Mode : uint8_t { Stored, OnTheFly, BSpline, Cell };
  Mode mode = Mode::Stored;
  GradientView stored;
  GridView<float> grid;
  GradientEstimator estimator = GradientEstimator::Central;

  OPTIVOL_HD OPTIVOL_INLINE Vec3 at(Vec3 u) const {
    if (mode == Mode::Stored) return stored.at(u);
    if (mode == Mode::BSpline) return grid.bspline_gradient(u) * grid.inv_spacing;
    if (mode == Mode::Cell) return cell_gradient(grid, u) * grid.inv_spacing;
    int i, j, k;
    float fx, fy, fz;
    GridView<float>::cell(u.x, grid.nx, i, fx);
    GridView<float>::cell(u.y, grid.ny, j, fy);
    GridView<float>::cell(u.z, grid.nz, k, fz);
    Vec3 c[8];
    for (int n = 0; n < 8; ++n)
      c[n] = grid_gradient(grid, i + (n & 1), j + ((n >> 1) & 1), k + (n >> 2), estimator) * grid.inv_spacing;
    auto lerp3 = [](Vec3 a, Vec3 b, float w) { return a + (b - a) * w; };
    const Vec3 c0 = lerp3(lerp3(c[0], c[1], fx), lerp3(c[2], c[3], fx), fy);
    const Vec3 c1 = lerp3(lerp3(c[4], c[5], fx), lerp3(c[6], c[7], fx), fy);
    return lerp3(c0, c1, fz);
  }
};

}  // namespace optivol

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
//    points: continuous (C1), exact for quadratics everywhere inside.
// The 3D operators are normalized to be exact for linear fields; being
// symmetric, they are exact for quadratics at interior grid points too.
#pragma once

#include <cmath>

#include "optivol/core/half.h"
#include "optivol/field/grid.h"

namespace optivol {

enum class GradientEstimator : uint8_t { Central, Forward, Sobel, ZuckerHummel, Regression, BSpline };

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
  }
  return r;
}

// A gradient volume: one world-unit gradient per grid point, trilinearly
// interpolated at voxel coordinates u. Stored in half precision, 8 bytes per
// grid point (x, y, z and a zero, so that a point is one aligned 64-bit word
// for the packet kernel's gathers), as g / scale with scale the largest
// component magnitude, so every stored value lies in [-1, 1]: each component
// is rounded to 11 significant bits (relative 2^-11 = 4.9e-4; normals within
// about 5e-4 rad), far below the estimators' own error on real data.
struct GradientView {
  const uint16_t* data = nullptr;  // 4 halves per grid point
  int32_t nx = 0, ny = 0, nz = 0;
  float scale = 1;
  OPTIVOL_HD OPTIVOL_INLINE Vec3 point(size_t i) const {
    const uint16_t* q = data + 4 * i;
    return Vec3(half_to_float(q[0]), half_to_float(q[1]), half_to_float(q[2]));
  }
  OPTIVOL_HD OPTIVOL_INLINE Vec3 at(Vec3 u) const {
    int i, j, k;
    float fx, fy, fz;
    GridView<float>::cell(u.x, nx, i, fx);
    GridView<float>::cell(u.y, ny, j, fy);
    GridView<float>::cell(u.z, nz, k, fz);
    return at_cell(size_t(i) + size_t(nx) * (size_t(j) + size_t(ny) * size_t(k)), fx, fy, fz);
  }
  // The interpolation in the cell whose first corner is grid point b.
  OPTIVOL_HD OPTIVOL_INLINE Vec3 at_cell(size_t b, float fx, float fy, float fz) const {
    const size_t sy = size_t(nx), sz = size_t(nx) * size_t(ny);
    auto lerp3 = [](Vec3 a, Vec3 c, float w) { return a + (c - a) * w; };
    const Vec3 c00 = lerp3(point(b), point(b + 1), fx), c10 = lerp3(point(b + sy), point(b + sy + 1), fx);
    const Vec3 c01 = lerp3(point(b + sz), point(b + sz + 1), fx);
    const Vec3 c11 = lerp3(point(b + sz + sy), point(b + sz + sy + 1), fx);
    return lerp3(lerp3(c00, c10, fy), lerp3(c01, c11, fy), fz) * scale;
  }
};

// Where a shaded sample's gradient comes from (world units), chosen per
// frame: the precomputed gradient volume (8 bytes per sample, half
// precision), the same estimator computed on the fly at the cell's 8 grid
// points and interpolated (no memory, float precision), or the B-spline
// derivative at the sample.
struct GradientSource {
  enum class Mode : uint8_t { Stored, OnTheFly, BSpline };
  Mode mode = Mode::Stored;
  GradientView stored;
  GridView<float> grid;
  GradientEstimator estimator = GradientEstimator::Central;

  OPTIVOL_HD OPTIVOL_INLINE Vec3 at(Vec3 u) const {
    if (mode == Mode::Stored) return stored.at(u);
    if (mode == Mode::BSpline) return grid.bspline_gradient(u) * grid.inv_spacing;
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

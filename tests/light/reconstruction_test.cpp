// Reconstruction and gradient filters (issue 4 §1, survey §3.1): the cubic
// filters against the polynomials they reproduce, the B-spline and trilinear
// (cell) derivatives and 4D linear regression against analytic gradients, the error and
// convergence order of every estimator on the Marschner–Lobb signal, and
// on-the-fly gradients against the precomputed volume.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "optivol/backend/cpu/simd.h"
#include "optivol/error.h"
#include "optivol/field/gradient.h"
#include "optivol/field/synthetic.h"
#include "optivol/render/grid_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

std::shared_ptr<Volume> grid_of(int n, Vec3 h, const std::function<double(double, double, double)>& f) {
  GridGeometry g;
  g.dims = {n, n, n};
  g.spacing = h;
  auto s = std::make_shared<std::vector<float>>(size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        (*s)[size_t(i) + size_t(n) * (size_t(j) + size_t(n) * k)] = float(f(i * h.x, j * h.y, k * h.z));
  return make_float_volume(g, s, "test grid");
}

// A quadratic with every second-order term, and its derivatives (world units).
double quad(double x, double y, double z) {
  return 1 + 2 * x - y + 0.5 * z + x * x + 0.5 * x * y - y * z + 0.75 * z * z - 0.5 * y * y;
}
Vec3 quad_gradient(double x, double y, double z) {
  return Vec3(float(2 + 2 * x + 0.5 * y), float(-1 + 0.5 * x - z - y), float(0.5 - y + 1.5 * z));
}

// Random voxel coordinates whose 4^3 cubic taps lie inside an n^3 grid.
std::vector<Vec3> interior_points(int n, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(1.0f, float(n - 2) - 1e-3f);
  std::vector<Vec3> p(static_cast<size_t>(count), Vec3());
  for (Vec3& q : p) q = Vec3(u(rng), u(rng), u(rng));
  return p;
}

TEST(Reconstruction, CatmullRomReproducesQuadraticsAndBSplineOffsetsThemByTheLaplacian) {
  // Per axis the Catmull–Rom weights reproduce 1, i and i^2; the B-spline's
  // reproduce 1 and i, and sum_i B(x - i) i^2 = x^2 + 1/3, so on a quadratic
  // it returns f + (h_x^2 f_xx + h_y^2 f_yy + h_z^2 f_zz) / 6 (cross terms
  // factor per axis and are reproduced). Anisotropic spacing; the bound is
  // float rounding of values of order 10 through 64 weighted taps.
  const Vec3 h(0.5f, 0.25f, 1.0f);
  const auto v = grid_of(9, h, quad);
  const GridView<float> g = v->view<float>();
  const double lap6 = (h.x * h.x * 2 + h.y * h.y * (-1) + h.z * h.z * 1.5) / 6;
  for (const Vec3& u : interior_points(9, 500, 1)) {
    const double x = u.x * h.x, y = u.y * h.y, z = u.z * h.z;
    EXPECT_NEAR(g.tricubic<Interpolation::CatmullRom>(u), quad(x, y, z), 2e-5 * 20);
    EXPECT_NEAR(g.tricubic<Interpolation::BSpline>(u), quad(x, y, z) + lap6, 2e-5 * 20);
  }
  // Catmull–Rom interpolates: at grid points it is the sample.
  for (int k = 1; k < 7; ++k)
    EXPECT_FLOAT_EQ(g.tricubic<Interpolation::CatmullRom>(Vec3(3, 4, float(k))), g.at(3, 4, k));
}

TEST(Gradient, BSplineDerivativeIsExactForQuadraticsEverywhereInside) {
  // The B-spline reproduces a quadratic up to a constant, so its analytic
  // derivative is the quadratic's gradient at every point, not only at grid
  // points (unlike the grid-point operators, whose trilinear interpolation
  // of gradients is exact only for linear gradients... which a quadratic
  // has: so they are compared at cell centres below, where they are exact
  // too, and the B-spline at random points).
  const Vec3 h(0.5f, 0.25f, 1.0f);
  const auto v = grid_of(9, h, quad);
  GradientSource src;
  src.mode = GradientSource::Mode::BSpline;
  src.grid = v->view<float>();
  for (const Vec3& u : interior_points(9, 500, 2)) {
    const Vec3 e = quad_gradient(u.x * h.x, u.y * h.y, u.z * h.z), gb = src.at(u);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(gb[a], e[a], 2e-4f) << a;
  }
}

TEST(Gradient, CellIsTheTrilinearReconstructionsDerivative) {
  // The cell gradient differentiates the trilinear reconstruction itself.
  // A trilinear field (every product of distinct axes) is its own trilinear
  // interpolant in every cell, so its gradient is exact everywhere, faces
  // and the grid's boundary cells included. The bound is float rounding:
  // corner values up to about 20, differenced and divided by the smallest
  // spacing 0.25, a few ulps of 20 / 0.25, under 1e-4.
  const Vec3 h(0.5f, 0.25f, 1.0f);
  auto tri = [](double x, double y, double z) {
    return 1 + 2 * x - y + 0.5 * z + 0.5 * x * y - y * z + 0.25 * x * z + 0.3 * x * y * z;
  };
  const auto v = grid_of(9, h, tri);
  GradientSource src;
  src.mode = GradientSource::Mode::Cell;
  src.grid = v->view<float>();
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 8.0f);
  for (int p = 0; p < 500; ++p) {
    // Every fourth point on a grid plane in x (a face between two cells).
    const Vec3 q(p % 4 == 0 ? std::round(u(rng)) : u(rng), u(rng), u(rng));
    const double x = q.x * h.x, y = q.y * h.y, z = q.z * h.z;
    const Vec3 e(float(2 + 0.5 * y + 0.25 * z + 0.3 * y * z), float(-1 + 0.5 * x - z + 0.3 * x * z),
                 float(0.5 - y + 0.25 * x + 0.3 * x * y));
    const Vec3 g = src.at(q);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(g[a], e[a], 1e-4f) << a << " at " << q.x << "," << q.y << "," << q.z;
  }
  // f = x^2 is not trilinear: in cell i the reconstruction is the chord from
  // x_i^2 to x_(i+1)^2, whose slope 2 x_i + h is the true 2 x off by
  // h (1 - 2 fx) f''/2 = h (1 - 2 fx): first order, largest at the cell's
  // faces, zero at its centre; the other components are exactly 0.
  const auto sq = grid_of(9, h, [](double x, double, double) { return x * x; });
  src.grid = sq->view<float>();
  for (int p = 0; p < 200; ++p) {
    const Vec3 q(u(rng), u(rng), u(rng));
    const float i = std::min(std::floor(q.x), 7.0f), fx = q.x - i;
    const Vec3 g = src.at(q);
    EXPECT_NEAR(g.x, 2 * q.x * h.x + h.x * (1 - 2 * fx), 2e-5f) << q.x;
    EXPECT_EQ(g.y, 0.0f);
    EXPECT_EQ(g.z, 0.0f);
  }
}

TEST(Gradient, RegressionIsExactForLinearFieldsUpToTheFaces) {
  // Neighbours outside the grid are left out of the fit, not clamped, so
  // regression reproduces a linear field's gradient at every grid point,
  // corners included; central differences do too (one-sided at faces), but
  // Sobel, whose clamped taps bias the face values, does not.
  const Vec3 h(0.5f, 0.25f, 1.0f);
  auto lin = [](double x, double y, double z) { return 1 + 2 * x - y + 0.5 * z; };
  const auto v = grid_of(6, h, lin);
  const GridView<float> g = v->view<float>();
  const Vec3 inv(1 / h.x, 1 / h.y, 1 / h.z);
  double sobel_worst = 0;
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i) {
        const Vec3 r = grid_gradient(g, i, j, k, GradientEstimator::Regression) * inv;
        EXPECT_NEAR(r.x, 2.0f, 1e-4f);
        EXPECT_NEAR(r.y, -1.0f, 1e-4f);
        EXPECT_NEAR(r.z, 0.5f, 1e-4f);
        const Vec3 s = grid_gradient(g, i, j, k, GradientEstimator::Sobel) * inv;
        sobel_worst = std::max(sobel_worst, double(length(s - Vec3(2, -1, 0.5f))));
      }
  EXPECT_GT(sobel_worst, 0.1);  // the contrast that makes the test meaningful
  // In the interior it is symmetric, hence exact for quadratics too.
  const auto q = grid_of(7, h, quad);
  for (int k = 1; k < 6; ++k)
    for (int j = 1; j < 6; ++j)
      for (int i = 1; i < 6; ++i) {
        const Vec3 r = grid_gradient(q->view<float>(), i, j, k, GradientEstimator::Regression) * inv;
        const Vec3 e = quad_gradient(i * h.x, j * h.y, k * h.z);
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(r[a], e[a], 1e-4f);
      }
}

TEST(Gradient, OnTheFlyEqualsPrecomputed) {
  // The same estimator at the same 8 grid points, interpolated with the same
  // operations. The 8-byte volume stores them in half precision relative to
  // the largest component s, each rounded by at most 2^-12 s: interpolation
  // is a convex combination, so the two agree within sqrt(3) 2^-12 s plus
  // float rounding (a few ulps of values of order 1). The 4-byte codes are
  // within gradient_code_error(|g|, S) of the estimator's at each corner
  // (field/gradient.h), so the interpolant is within that of the largest
  // magnitude S.
  const auto v = test::unit_volume(17, test::blobs);
  const GridRenderer r(v);
  for (GradientEncoding enc : {GradientEncoding::Half, GradientEncoding::Compact})
    for (GradientEstimator e : {GradientEstimator::Central, GradientEstimator::Sobel, GradientEstimator::Regression}) {
      GradientSource stored, fly;
      stored.stored = r.gradients(e, nullptr, enc);
      ASSERT_EQ(stored.stored.compact, enc == GradientEncoding::Compact);
      const float s = stored.stored.scale;
      fly.mode = GradientSource::Mode::OnTheFly;
      fly.grid = v->view<float>();
      fly.estimator = e;
      double worst = 0;
      for (const Vec3& u : interior_points(17, 300, 3)) {
        const Vec3 a = stored.at(u), b = fly.at(u);
        const float bound = enc == GradientEncoding::Half
                                ? std::sqrt(3.0f) * std::ldexp(s, -12) + 1e-5f * std::max(1.0f, length(a))
                                : gradient_code_error(s, s) + 1e-5f * s;
        EXPECT_LE(length(a - b), bound) << int(e) << " " << int(enc);
        worst = std::max(worst, double(length(a - b)));
      }
      EXPECT_GT(worst, 0.0) << "the stored gradients are rounded";
    }
}

// The 4-byte codes against the bounds derived in field/gradient.h, at every
// grid point of two fields with gradients in all directions and over three
// decades of magnitude (Marschner–Lobb at 41^3, and a ramp times a radial
// field), for each estimator: the decoded normal within kGradientNormalError
// of the estimator's, the magnitude within its square-root code's step, the
// vector within gradient_code_error. The normal bound is also nearly
// attained (the worst case is > 1/4 of it): it is the bound of this code,
// not a loose one. (Below 1e-3 of the largest magnitude the normal is not
// checked: the estimator's own direction there is rounding noise.)
TEST(Gradient, QuantizedGradientsWithinTheirBounds) {
  const std::shared_ptr<Volume> ml = marschner_lobb_volume(41);
  const std::shared_ptr<Volume> radial = test::unit_volume(33, [](float x, float y, float z) {
    const float r2 = (x - 0.5f) * (x - 0.5f) + (y - 0.4f) * (y - 0.4f) + (z - 0.6f) * (z - 0.6f);
    return (0.01f + x * x * x) * std::exp(-4 * r2);
  });
  double worst_angle = 0;
  int checked = 0;
  for (const std::shared_ptr<Volume>& vol : {ml, radial}) {
    const GridRenderer r(vol);
    const GridView<float> g = vol->view<float>();
    const Vec3 inv = g.inv_spacing;
    for (GradientEstimator e : {GradientEstimator::Central, GradientEstimator::Sobel, GradientEstimator::Forward}) {
      const GradientView q = r.gradients(e, nullptr, GradientEncoding::Compact);
      const float s = q.scale;
      float largest = 0;
      for (int k = 0; k < g.nz; ++k)
        for (int j = 0; j < g.ny; ++j)
          for (int i = 0; i < g.nx; ++i) {
            const Vec3 exact = grid_gradient(g, i, j, k, e) * inv;
            const Vec3 got = q.point(g.index(i, j, k));
            const float m = length(exact), mq = length(got);
            largest = std::max(largest, m);
            ASSERT_LE(length(got - exact), gradient_code_error(m, s) * (1 + 1e-4f) + 1e-6f * s);
            ASSERT_LE(std::fabs(mq - m), gradient_magnitude_error(m, s) * (1 + 1e-4f) + 1e-6f * s);
            if (mq > 0 && m > 1e-3f * s) {
              // The angle in double as atan2(|a x b|, a . b): exact for nearby vectors.
              const double ax = got.x, ay = got.y, az = got.z, bx = exact.x, by = exact.y, bz = exact.z;
              const double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
              const double angle = std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz);
              ASSERT_LE(angle, kGradientNormalError + 1e-5);  // + the decode's float rounding
              if (m > 0.1f * s) worst_angle = std::max(worst_angle, angle);
              ++checked;
            }
          }
      EXPECT_FLOAT_EQ(s, largest) << "scale is the largest magnitude";
    }
  }
  EXPECT_GT(checked, 100000);
  // Auto: halves for volumes up to kHalfGradientMaxSamples, codes above.
  EXPECT_FALSE(GridRenderer(ml).gradients(GradientEstimator::Central).compact);
  EXPECT_GT(worst_angle, 0.25 * kGradientNormalError);
  EXPECT_LE(worst_angle, kGradientNormalError);
}

// The gradient volume's build encodes 16 lanes at a time (grid_fields.cpp):
// the lanes give exactly the scalar codes, on gradients in every octant over
// 40 binades of magnitude, at the code's rounding edges (magnitudes just
// around the 10-bit float's steps, the subnormal boundary 2^-7 and its carry,
// and the largest), and zero.
TEST(Gradient, LaneEncodingEqualsTheScalarOne) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> dir(-1, 1), expo(-30, 10);
  std::vector<Vec3> gs = {Vec3(), Vec3(0, 0, -1), Vec3(1, 0, 0), Vec3(0, -1, 0)};
  const float inv_scale = 1.0f / 37.5f, S = 37.5f * kGradientScaleMargin;
  for (int n = 0; n < 4000; ++n) {
    const Vec3 d = normalize(Vec3(dir(rng), dir(rng), dir(rng)));
    gs.push_back(d * std::exp2(expo(rng)));
    // Magnitudes at the code's steps: r = 2^(e-8) (1 + (f + 1/2)/128) and just around, and 2^-7 r = f 2^-14.
    const int e = n % 8, f = (n / 8) % 128;
    const float r = e == 0 ? (float(f) + 0.5f) / 16384.0f : std::exp2(float(e - 8)) * (1 + (float(f) + 0.5f) / 128);
    for (float nudge : {1 - 1e-7f, 1.0f, 1 + 1e-7f}) gs.push_back(d * (r * S * nudge));
  }
  gs.push_back(Vec3(0, 0, 37.5f));
  gs.push_back(Vec3(0, 0, 1e30f));
  using PL = Lanes<V16f>;
  int mismatches = 0;
  for (size_t i = 0; i + PL::width <= gs.size(); i += PL::width) {
    V16f x, y, z;
    for (int l = 0; l < PL::width; ++l) x[l] = gs[i + l].x, y[l] = gs[i + l].y, z[l] = gs[i + l].z;
    const V16i w = encode_gradient_lanes<V16f>(x, y, z, inv_scale);
    for (int l = 0; l < PL::width; ++l) mismatches += uint32_t(w[l]) != encode_gradient(gs[i + l], inv_scale);
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_EQ(encode_gradient(Vec3(), inv_scale), 0u);
  // The largest magnitude codes as e = 7, f = 127 (r = 1 / (1 + 2^-8), the top code).
  EXPECT_EQ(encode_gradient(Vec3(0, 0, 37.5f), inv_scale) >> 22, (7u << 7) | 127u);
}

TEST(Gradient, MarschnerLobbErrorAndConvergencePerEstimator) {
  // Möller et al.'s comparison on the Marschner–Lobb signal: the gradient
  // at 2000 random points of [-0.7, 0.7]^3 (away from the faces' one-sided
  // stencils) from 41^3, 81^3 and 161^3 samplings, against the analytic
  // gradient; RMS error relative to the RMS gradient. Each estimator is used
  // as a renderer would (grid-point operators interpolated trilinearly; the
  // B-spline derivative at the point). All are second order except forward
  // differences and the cell gradient (first: the trilinear reconstruction's
  // own derivative is the cell's chord slope): from 81^3 to 161^3 (h halves,
  // 6.7 then 13 samples per period of the radial wave, nearly asymptotic)
  // the error falls by 4 (margin to 3) and by 2 (margin 1.6 to 2.6)
  // respectively.
  const GradientEstimator all[] = {GradientEstimator::Central,    GradientEstimator::Forward,
                                   GradientEstimator::Sobel,      GradientEstimator::ZuckerHummel,
                                   GradientEstimator::Regression, GradientEstimator::BSpline,
                                   GradientEstimator::Cell};
  const char* names[] = {"central", "forward", "sobel", "zucker-hummel", "regression", "bspline", "cell"};
  constexpr int kEstimators = 7;
  const MarschnerLobb ml;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.7, 0.7);
  std::vector<std::array<double, 3>> pts(2000);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  const int ns[3] = {41, 81, 161};
  double err[kEstimators][3];
  for (int r = 0; r < 3; ++r) {
    const auto v = marschner_lobb_volume(ns[r]);
    const GridView<float> g = v->view<float>();
    for (int e = 0; e < kEstimators; ++e) {
      GradientSource src;
      src.grid = g;
      src.estimator = all[e];
      src.mode = all[e] == GradientEstimator::BSpline ? GradientSource::Mode::BSpline
                 : all[e] == GradientEstimator::Cell  ? GradientSource::Mode::Cell
                                                      : GradientSource::Mode::OnTheFly;
      double se = 0, sg = 0;
      for (const auto& p : pts) {
        double ex[3];
        ml.gradient(p[0], p[1], p[2], ex);
        const Vec3 got = src.at(g.to_voxel(Vec3(float(p[0]), float(p[1]), float(p[2]))));
        for (int a = 0; a < 3; ++a) {
          se += (got[a] - ex[a]) * (got[a] - ex[a]);
          sg += ex[a] * ex[a];
        }
      }
      err[e][r] = std::sqrt(se / sg);
    }
  }
  for (int e = 0; e < kEstimators; ++e) {
    std::printf("  %-14s relative RMS error 41^3 %.4f  81^3 %.4f  161^3 %.5f  ratio %.2f\n", names[e], err[e][0],
                err[e][1], err[e][2], err[e][1] / err[e][2]);
    const double ratio = err[e][1] / err[e][2];
    if (all[e] == GradientEstimator::Forward || all[e] == GradientEstimator::Cell) {
      EXPECT_GT(ratio, 1.6) << names[e];
      EXPECT_LT(ratio, 2.6) << names[e];
    } else {
      EXPECT_GT(ratio, 3.0) << names[e];
      EXPECT_LT(ratio, 5.0) << names[e];
    }
    EXPECT_LT(err[e][2], err[e][1]) << names[e];
  }
}

TEST(Reconstruction, CubicRendersAreExactForLinearFieldsAndSkippingStaysConservative) {
  // Every filter reproduces a linear field away from the faces (there the
  // cubic filters repeat the boundary sample, as clamp-to-edge textures do),
  // so the cubic renders equal the trilinear render where rays meet the
  // medium in interior cells only: rays along z over [0.2, 0.8]^2, a TF
  // nonzero for f in [0.3, 0.9], f = z + (x + y) / 10, so z in [0.14, 0.86].
  // Float rounding of the 64-tap sums: 1e-5 of pixel values of order 1.
  const auto lin = test::unit_volume(17, [](float x, float y, float z) { return z + 0.1f * (x + y); });
  const GridRenderer rl(lin);
  RenderOptions o = test::exact_options(24, 24);
  const TransferFunction tf({{0.0f, 1, 0.5f, 0.2f, 0},
                             {0.3f, 1, 0.5f, 0.2f, 0},
                             {0.31f, 1, 0.5f, 0.2f, 2},
                             {0.89f, 0.2f, 0.5f, 1, 4},
                             {0.9f, 0.2f, 0.5f, 1, 0},
                             {3.0f, 0.2f, 0.5f, 1, 0}},
                            false);
  Camera along_z = test::axis_camera();
  along_z.parallel_scale = 0.3f;
  const Image tri = rl.render(tf, along_z, o);
  EXPECT_GT(tri.pixel(12, 12)[3], 0.5f);
  for (const char* i : {"bspline", "catmull-rom"}) {
    o.interpolation = i;
    EXPECT_LT(test::max_abs_diff(rl.render(tf, along_z, o), tri), 1e-5) << i;
  }
  // The cubic filters read beyond the cell and Catmull–Rom overshoots, so
  // the macrocells must be dilated and widened for empty-space skipping to
  // leave the image unchanged. The field jumps from 0 to 0.5 between samples
  // 15 and 16 of 33, and the macrocell of vertices 16..20 has only 0.5 at its
  // own vertices: there the B-spline, reading sample 15, falls to 0.5 (1 -
  // 1/6), and Catmull–Rom rings up to 0.5 (1 + 2/27) = 0.537. The TF sees
  // only (0.44, 0.49) and values above 0.52.
  const auto step = test::unit_volume(33, [](float x, float, float) { return x < 0.49f ? 0.0f : 0.5f; });
  const GridRenderer rs(step);
  const TransferFunction ring({{0.0f, 1, 1, 1, 0},
                               {0.44f, 1, 1, 1, 0},
                               {0.45f, 1, 1, 1, 50},
                               {0.48f, 1, 1, 1, 50},
                               {0.49f, 1, 1, 1, 0},
                               {0.52f, 1, 1, 1, 0},
                               {0.525f, 1, 1, 1, 50},
                               {1.0f, 1, 1, 1, 50}},
                              false);
  for (const char* i : {"bspline", "catmull-rom"}) {
    o.interpolation = i;
    o.empty_space_skipping = true;
    const Image skip = rs.render(ring, test::oblique_camera(), o);
    o.empty_space_skipping = false;
    const Image full = rs.render(ring, test::oblique_camera(), o);
    EXPECT_LT(test::max_abs_diff(skip, full), 1e-6) << i;
    double peak = 0;  // the halo is visible, so skipping had something to lose
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x) peak = std::max(peak, double(full.pixel(x, y)[3]));
    EXPECT_GT(peak, 0.01) << i;
  }
  // The halo's range [0, 0.5] alone would let a TF zero up to 0.52 skip
  // Catmull–Rom's ringing: its range is widened by the overshoot bound.
  const TransferFunction hot({{0.0f, 1, 1, 1, 0}, {0.52f, 1, 1, 1, 0}, {0.525f, 1, 1, 1, 50}, {1.0f, 1, 1, 1, 50}},
                             false);
  o.interpolation = "catmull-rom";
  o.empty_space_skipping = true;
  const Image skip = rs.render(hot, test::oblique_camera(), o);
  o.empty_space_skipping = false;
  const Image full = rs.render(hot, test::oblique_camera(), o);
  EXPECT_LT(test::max_abs_diff(skip, full), 1e-6);
  EXPECT_GT(full.pixel(12, 12)[3] + full.pixel(8, 12)[3] + full.pixel(16, 12)[3], 0.01f);
  o.interpolation = "bspline";
  o.classify = "pre";
  EXPECT_THROW(rs.render(ring, test::oblique_camera(), o), Error);
}

}  // namespace
}  // namespace optivol

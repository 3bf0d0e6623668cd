// The Williams–Max closed form (integrate/linear.h) and its special functions
// against long-double quadrature: an independent computation that shares no
// code or formula with the closed form beyond the integrand itself.
#include "optivol/integrate/linear.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <random>

namespace optivol {
namespace {

// Composite 8-point Gauss–Legendre in long double: on smooth integrands with
// `panels` panels across which the integrand changes by a bounded factor,
// the error is far below double rounding.
template <class F>
long double quad(F f, long double lo, long double hi, int panels) {
  static const long double x[4] = {0.1834346424956498049394761L, 0.5255324099163289858177390L,
                                   0.7966664774136267395915539L, 0.9602898564975362316835609L};
  static const long double w[4] = {0.3626837833783619829651504L, 0.3137066458778872873379622L,
                                   0.2223810344533744705443560L, 0.1012285362903762591525314L};
  long double s = 0, h = (hi - lo) / panels;
  for (int p = 0; p < panels; ++p) {
    const long double c = lo + (p + 0.5L) * h;
    for (int i = 0; i < 4; ++i) s += w[i] * (f(c + 0.5L * h * x[i]) + f(c - 0.5L * h * x[i]));
  }
  return s * 0.5L * h;
}

TEST(SpecialFunctions, DawsonAgainstQuadrature) {
  // F(x) = exp(-x^2) int_0^x exp(t^2) dt. The implementation claims 1e-15
  // relative; the bound allows 4 ulp-scale roundings in its sums.
  for (double x : {0.01, 0.1, 0.199, 0.2, 0.21, 0.5, 0.92, 1.0, 2.0, 3.7, 5.0, 7.5, 10.0, 20.0, 49.9, 50.1, 80.0}) {
    const long double ref =
        expl(-(long double)x * x) * quad([](long double t) { return expl(t * t); }, 0.0L, (long double)x, 4000);
    EXPECT_NEAR(dawson(x), double(ref), 4e-15 * double(ref)) << x;
  }
  EXPECT_EQ(dawson(0.0), 0.0);
}

TEST(SpecialFunctions, ScaledErfcAgainstLongDouble) {
  // Direct branch: exp(x^2) carries the rounding of x^2 (relative x^2 eps,
  // 6e-14 at x = 25); asymptotic branch: series truncation below 1e-15.
  for (double x : {0.0, 0.5, 3.0, 10.0, 24.9, 25.1, 60.0, 100.0}) {
    const long double ref = 0.88622692545275801364908374167057L * expl((long double)x * x) * erfcl(x);
    EXPECT_NEAR(half_sqrt_pi_erfcx(x), double(ref), (1e-15 + 1e-16 * x * x) * double(ref)) << x;
  }
}

TEST(WilliamsMax, MomentsAgainstQuadratureOverAWideRange) {
  // tau D at the two ends from 0 to 1e3, across all three regimes and their
  // borders (1/4 and |Delta| = 1e-3). The near-constant series is truncated at
  // (Delta/2)^3/3! < 2e-11; everything else is double rounding amplified by
  // at most 1/(1 - T) < 10: 1e-11 relative to J0 bounds both J0 and J1.
  const double vals[] = {0, 1e-6, 1e-3, 0.1, 0.25, 0.2505, 0.26, 0.9995, 1, 1.0005, 2, 10, 100, 1000};
  for (double a : vals)
    for (double b : vals) {
      const long double A = a, Dl = (long double)b - A;
      const long double r0 = quad([&](long double x) { return expl(-(A * x + Dl * x * x / 2)); }, 0.0L, 1.0L, 3000);
      const long double r1 = quad([&](long double x) { return x * expl(-(A * x + Dl * x * x / 2)); }, 0.0L, 1.0L, 3000);
      const LinearMoments m = linear_moments(a, b);
      EXPECT_NEAR(m.J0, double(r0), 1e-11 * double(r0)) << a << " " << b;
      EXPECT_NEAR(m.J1, double(r1), 1e-11 * double(r0)) << a << " " << b;
      EXPECT_NEAR(m.T, std::exp(-(a + b) / 2), 1e-15);
    }
}

TEST(WilliamsMax, SegmentRadianceAgainstQuadrature) {
  // E = int_0^D C(s) exp(-int_0^s tau) ds with tau and the colour linear; both
  // colour conventions; tau D from 1e-6 to 1e3 and equal end values.
  const double D = 0.7;
  const float cf[3] = {0.9f, 0.2f, 0.0f}, cb[3] = {0.1f, 0.6f, 1.0f};
  for (double tf : {0.0, 1e-6, 1e-3, 0.3, 2.0, 50.0, 1400.0})
    for (double tb : {0.0, 1e-6, 0.3, 2.0, 50.0, 1400.0})
      for (bool pre : {false, true}) {
        const LinearSegmentResult r = williams_max(D, tf, tb, cf, cb, pre);
        for (int c = 0; c < 3; ++c) {
          const long double TF = tf, TB = tb, LD = D;
          auto tau = [&](long double s) { return TF + (TB - TF) * s / LD; };
          auto col = [&](long double s) { return (long double)cf[c] + ((long double)cb[c] - cf[c]) * s / LD; };
          auto integrand = [&](long double s) {
            const long double depth = TF * s + (TB - TF) * s * s / (2 * LD);
            return (pre ? col(s) : tau(s) * col(s)) * expl(-depth);
          };
          const long double ref = quad(integrand, 0.0L, LD, 6000);
          // Absolute: the particle form's three terms are O(c) each, so its
          // rounding is O(eps c); 1e-12 leaves room for the J0, J1 bound.
          EXPECT_NEAR(r.E[c], double(ref), 1e-11 * (1 + double(ref))) << tf << " " << tb << " " << pre << " " << c;
        }
      }
}

}  // namespace
}  // namespace optivol

namespace optivol {
namespace {

// The float form for thin segments (williams_max_thin) against the double
// closed form, over a, b = tau D from 1e-7 to 1/8 (log-uniform, and 0), both
// colour conventions: E within 1e-6 of its scale (premultiplied D (|C_f| +
// |C_b|), particle (|c_f| + |c_b|)(1 - T): the particle terms are O(a), so
// this is relative and checks that no cancellation is left) and T within
// 3e-7 (a few float roundings). The derivation (linear.h) gives truncation below 1e-8 and
// a few float roundings (6e-8 each) of terms at most the scale; the bound
// leaves room for about 15 of them. Above 1/8 the form declines.
TEST(WilliamsMax, ThinFloatFormAgainstDouble) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> lg(-7, std::log10(0.125)), u(0, 1);
  double worst_e = 0, worst_t = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const float D = float(0.01 + 3 * u(rng));
    const float a = trial % 50 == 0 ? 0.0f : float(std::pow(10.0, lg(rng)));
    const float b = trial % 70 == 0 ? 0.0f : float(std::pow(10.0, lg(rng)));
    const float tf = a / D, tb = b / D;
    const float cf[3] = {float(u(rng)), float(u(rng)), float(2 * u(rng))};
    const float cb[3] = {float(u(rng)), float(3 * u(rng)), float(u(rng))};
    for (bool pre : {true, false}) {
      Vec3 E;
      float T;
      ASSERT_TRUE(williams_max_thin(D, tf, tb, Vec3(cf[0], cf[1], cf[2]), Vec3(cb[0], cb[1], cb[2]), pre, E, T))
          << a << " " << b;
      const LinearSegmentResult r = williams_max(D, tf, tb, cf, cb, pre);
      for (int c = 0; c < 3; ++c) {
        const double scale =
            pre ? D * (std::fabs(cf[c]) + std::fabs(cb[c])) : (std::fabs(cf[c]) + std::fabs(cb[c])) * (1 - r.T) + 1e-30;
        const double e = std::fabs(E[c] - r.E[c]) / scale;
        worst_e = std::max(worst_e, e);
        ASSERT_LE(e, 1e-6) << "a " << a << " b " << b << " pre " << pre << " channel " << c;
      }
      const double et = std::fabs(T - r.T) / r.T;
      worst_t = std::max(worst_t, et);
      ASSERT_LE(et, 3e-7) << a << " " << b;
    }
  }
  EXPECT_GT(worst_e, 1e-9) << "the float form is not the double one";
  Vec3 E;
  float T;
  const Vec3 c(1, 1, 1);
  EXPECT_FALSE(williams_max_thin(1.0f, 0.13f, 0.01f, c, c, true, E, T));
  EXPECT_FALSE(williams_max_thin(1.0f, 0.01f, 0.126f, c, c, false, E, T));
  std::printf("thin float Williams-Max: worst E error %.2e of its scale, T %.2e relative\n", worst_e, worst_t);
}

}  // namespace
}  // namespace optivol

// The Williams–Max closed form (integrate/linear.h) and its special functions
// against long-double quadrature: an independent computation that shares no
// code or formula with the closed form beyond the integrand itself.
#include "optivol/integrate/linear.h"

#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>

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

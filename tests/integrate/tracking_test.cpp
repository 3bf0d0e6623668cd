// Transmittance estimators of integrate/tracking.h on a medium with a closed
// form: ratio tracking and residual ratio tracking are unbiased, and the
// residual form, with its control, has less variance.
#include "optivol/integrate/tracking.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "optivol/optics/optical_properties.h"

namespace optivol {
namespace {

// A medium along the ray's parameter: sigma_t(t) = a + b t on [0, 3), three
// unit majorant intervals, each with the exact maximum and minimum of
// sigma_t as majorant and minorant (or no minorant).
struct LinearMedium {
  float a = 0.5f, b = 0.5f;
  bool control = true;
  struct Segment {
    float t0, t1, sigma_maj;
    float sigma_min = 0;
  };
  struct Hint {};
  template <class Fn>
  void for_each_majorant(const Ray&, float tmax, Hint, Fn&& fn) const {
    for (int i = 0; i < 3; ++i) {
      const float t0 = float(i), t1 = std::fmin(float(i + 1), tmax);
      if (!(t0 < t1)) return;
      if (!fn(Segment{t0, t1, a + b * t1, control ? a + b * t0 : 0.0f})) return;
    }
  }
  OpticalProperties<RgbSpectrum> at(const Segment&, float t) const {
    OpticalProperties<RgbSpectrum> o;
    o.sigma_t = RgbSpectrum(a + b * t);
    return o;
  }
};

struct Stats {
  double mean = 0, var = 0;
};
template <class Estimate>
Stats sample(int n, Estimate&& est) {
  double s = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    Sampler smp(uint64_t(i), 0, 7);
    const double x = est(smp);
    s += x;
    s2 += x * x;
  }
  Stats r;
  r.mean = s / n;
  r.var = (s2 / n - r.mean * r.mean) * n / (n - 1);
  return r;
}

// T = exp(-int_0^3 (a + b t) dt) = exp(-(3a + 4.5 b)) = e^{-3.75} = 0.0235.
// Both estimators are unbiased: their means over 2e5 independent estimates
// lie within 4 standard errors (estimated from the same samples) of T. The
// residual form tracks only sigma_t - sigma_c, at most b = 0.5 per unit
// against a majorant of up to 2: its variance is far lower (measured 15.7x);
// at least 3x is asserted. With b = 0 (homogeneous) the control is exact
// and the estimate is T itself, with no variance.
TEST(Tracking, ResidualRatioTrackingIsUnbiasedWithLessVariance) {
  const double T = std::exp(-3.75);
  const int n = 200000;
  const Ray ray{Vec3(0, 0, 0), Vec3(0, 0, 1)};
  LinearMedium m;
  const Stats ratio = sample(n, [&](Sampler& s) { return double(ratio_tracking(m, ray, 3.0f, {}, s).T[0]); });
  const Stats residual = sample(n, [&](Sampler& s) { return double(residual_ratio_tracking(m, ray, 3.0f, {}, s)[0]); });
  EXPECT_NEAR(ratio.mean, T, 4 * std::sqrt(ratio.var / n));
  EXPECT_NEAR(residual.mean, T, 4 * std::sqrt(residual.var / n));
  EXPECT_LT(residual.var * 3, ratio.var) << residual.var << " vs " << ratio.var;
  // Without a control it is ratio tracking: unbiased, the same variance
  // within the estimate's spread (20 %: the variance's own relative error at
  // n = 2e5 is under 1 % for these light tails, Russian roulette included).
  LinearMedium plain;
  plain.control = false;
  const Stats none = sample(n, [&](Sampler& s) { return double(residual_ratio_tracking(plain, ray, 3.0f, {}, s)[0]); });
  EXPECT_NEAR(none.mean, T, 4 * std::sqrt(none.var / n));
  EXPECT_NEAR(none.var / ratio.var, 1.0, 0.2);
  // Homogeneous: exact.
  LinearMedium flat;
  flat.a = 1.2f;
  flat.b = 0;
  Sampler s(1, 2, 3);
  EXPECT_NEAR(residual_ratio_tracking(flat, ray, 3.0f, {}, s)[0], std::exp(-3.6), 1e-6);
  // Stopping short of the medium's end: T over [0, 1.5].
  const double T15 = std::exp(-(0.5 * 1.5 + 0.25 * 1.5 * 1.5));
  const Stats part = sample(n, [&](Sampler& s) { return double(residual_ratio_tracking(m, ray, 1.5f, {}, s)[0]); });
  EXPECT_NEAR(part.mean, T15, 4 * std::sqrt(part.var / n));
}

}  // namespace
}  // namespace optivol

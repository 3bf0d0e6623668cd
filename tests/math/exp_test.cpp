// The inline exponentials against libm in double precision.
#include "optivol/math/exp.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>

#include "optivol/backend/cpu/simd.h"
#include "optivol/core/half.h"
#include "optivol/integrate/segment.h"

namespace optivol {
namespace {

TEST(Exp, ExpNegRelativeErrorBelow3e7) {
  // Bound: polynomial truncation 5e-9 plus ~4 float roundings (4 * 6e-8).
  double worst = 0;
  for (double x = 0; x < 80; x += 1.0 / 4096) {
    const double ref = std::exp(-double(float(x)));
    worst = std::fmax(worst, std::fabs(exp_neg(float(x)) - ref) / ref);
  }
  EXPECT_LT(worst, 3e-7);
  EXPECT_EQ(exp_neg(90.0f), 0.0f);
  EXPECT_EQ(exp_neg(0.0f), 1.0f);
}

TEST(Exp, OneMinusExpNegHasNoCancellation) {
  // Relative error stays at float level for tiny x, where 1 - exp(-x) in float
  // would lose every digit.
  double worst = 0;
  for (double x = 1e-12; x < 60; x *= 1.001) {
    const float xf = float(x);
    const double ref = -std::expm1(-double(xf));
    worst = std::fmax(worst, std::fabs(one_minus_exp_neg(xf) - ref) / ref);
  }
  EXPECT_LT(worst, 4e-7);
}

TEST(Exp, LogAndUnitPowerAgainstLibm) {
  // log_pos: series truncation 7e-10 plus a few float roundings; measured as
  // an absolute error (ln x crosses 0 at x = 1, where relative error has no
  // meaning) scaled by max(1, |ln x|).
  double worst = 0;
  for (double x = 1e-30; x < 1e30; x *= 1.0007) {
    const float xf = float(x);
    const double ref = std::log(double(xf));
    worst = std::fmax(worst, std::fabs(log_pos(xf) - ref) / std::fmax(1.0, std::fabs(ref)));
  }
  EXPECT_LT(worst, 2e-7);
  // pow_unit = exp(x), x = s ln c: exp_neg's 3e-7 plus the absolute error of
  // x, which becomes relative in exp: s times log_pos's 2e-7 max(1, |ln c|)
  // plus the float rounding of the product (6e-8 |x|): at most
  // 3e-7 + 2.6e-7 max(s, |x|). The worst ratio of error to that bound is < 1.
  for (float s : {1.0f, 8.0f, 32.0f, 128.0f}) {
    double w = 0;
    for (double c = 1e-3; c <= 1.0; c += 1.0 / 8192) {
      const float cf = float(c);
      const double ref = std::pow(double(cf), double(s));
      if (ref < 1e-30) continue;
      const double x = std::fabs(s * std::log(double(cf)));
      w = std::fmax(w, std::fabs(pow_unit(cf, s) - ref) / ref / (3e-7 + 2.6e-7 * std::fmax(double(s), x)));
    }
    EXPECT_LT(w, 1.0) << s;
  }
  EXPECT_EQ(pow_unit(0.0f, 8.0f), 0.0f);
  EXPECT_EQ(pow_unit(-0.5f, 8.0f), 0.0f);
}

// core/half.h: every finite half converts to its exact float and back; floats
// round to nearest, ties to even, as the compiler's own _Float16 conversion
// does (checked on a dense sweep of normal, subnormal and overflowing
// magnitudes, and at every tie between two halves).
TEST(Half, RoundTripsEveryHalfAndRoundsToNearestEven) {
  for (uint32_t h = 0; h < 0x10000u; ++h) {
    if ((h & 0x7c00u) == 0x7c00u) continue;  // inf, NaN
    const float f = half_to_float(uint16_t(h));
    ASSERT_EQ(float_to_half(f), h) << h;
#ifdef __FLT16_MAX__
    ASSERT_EQ(f, float(std::bit_cast<_Float16>(uint16_t(h)))) << h;
#endif
  }
  EXPECT_EQ(half_to_float(0x3c00), 1.0f);
  EXPECT_EQ(half_to_float(0x0001), std::ldexp(1.0f, -24));
  EXPECT_EQ(half_to_float(0x7bff), 65504.0f);
  EXPECT_EQ(float_to_half(1e6f), 0x7c00);  // overflow: infinity
  EXPECT_EQ(float_to_half(-0.0f), 0x8000);
  // Ties: the midpoint between consecutive halves goes to the even one.
  for (uint32_t h = 1; h < 0x7bffu; h += 7) {
    const double mid = 0.5 * (double(half_to_float(uint16_t(h))) + double(half_to_float(uint16_t(h + 1))));
    const uint16_t r = float_to_half(float(mid));
    if (float(mid) == mid) {
      EXPECT_EQ(r, (h & 1u) ? h + 1 : h) << h;
    }
  }
#ifdef __FLT16_MAX__
  for (double x = 1e-9; x < 1e5; x *= 1.000731) {
    const float f = float(x);
    ASSERT_EQ(float_to_half(f), std::bit_cast<uint16_t>(_Float16(f))) << f;
    ASSERT_EQ(float_to_half(-f), std::bit_cast<uint16_t>(_Float16(-f))) << f;
  }
#endif
}

TEST(Exp, AttenuationAgainstDoubleScalarAndInLanes) {
  // attenuation(tau, ds): T = exp(-x) and (1 - T)/tau with x = tau ds, by the
  // series of (1 - T)/x below x = 1/2 (truncation < 1.4e-8) and exp_neg
  // above (3e-7, and 1 - T >= 0.39 loses under two bits more). So both
  // within 5e-7 relative of double precision, across the switch; (1 - T)/tau
  // exactly ds at tau = 0. Lanes mix both forms in one packet (the branch-free
  // select) and must give the scalar results bit for bit.
  const float ds = 0.37f;
  double worst_T = 0, worst_w = 0;
  alignas(64) float taus[16];
  int filled = 0, mixed = 0;
  for (double x = 1e-9; x < 60; x *= 1.0003) {
    const float tau = float(x / ds);
    const Attenuation<float> a = attenuation(tau, ds);
    // x as attenuation rounds it (its rounding moves T by x ulps, up to 4e-6
    // relative at x = 60, which is not the function's error).
    const double xd = double(tau * ds);
    const double T = std::exp(-xd), w = -std::expm1(-xd) / double(tau);
    worst_T = std::fmax(worst_T, std::fabs(a.T - T) / T);
    worst_w = std::fmax(worst_w, std::fabs(a.one_minus_T_over_tau - w) / w);
    taus[filled++] = tau;
    if (filled == 16) {
      // The 16 neighbours, and the same interleaved with values either side
      // of the switch, so packets hold both forms.
      for (int pass = 0; pass < 2; ++pass) {
        V16f t;
        for (int l = 0; l < 16; ++l) t[l] = pass == 0 || l % 2 ? taus[l] : 0.6f / ds;
        const Attenuation<V16f> v = attenuation(t, Lanes<V16f>::splat(ds));
        bool small = false, big = false;
        for (int l = 0; l < 16; ++l) {
          const Attenuation<float> s = attenuation(t[l], ds);
          EXPECT_EQ(v.T[l], s.T) << t[l];
          EXPECT_EQ(v.one_minus_T_over_tau[l], s.one_minus_T_over_tau) << t[l];
          (t[l] * ds < 0.5f ? small : big) = true;
        }
        mixed += small && big;
      }
      filled = 0;
    }
  }
  EXPECT_LT(worst_T, 5e-7);
  EXPECT_LT(worst_w, 5e-7);
  EXPECT_GT(mixed, 100);  // the select path was exercised
  EXPECT_EQ(attenuation(0.0f, ds).one_minus_T_over_tau, ds);
  EXPECT_EQ(attenuation(0.0f, ds).T, 1.0f);
}

}  // namespace
}  // namespace optivol

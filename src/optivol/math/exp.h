// Inline exponentials for the segment schemes, written once for scalar and
// SIMD lanes (core/lanes.h). libm's exp/expm1 are calls the compiler can
// neither inline nor vectorise; these polynomials are accurate to a few float
// ulps (tests/math/exp_test.cpp checks them against libm).
#pragma once

#include "optivol/core/lanes.h"

namespace optivol {

// exp(-x) for x >= 0 (and tiny negative rounding), relative error < 3e-7.
// exp(-x) = 2^n e^r with n = round(-x log2 e) and r = -x - n ln 2 reduced by
// Cody-Waite (ln 2 split into a part exact in float and a correction, so the
// reduction loses nothing for large x); e^r, |r| < 0.347, by its Taylor
// polynomial to r^7 (truncation < 0.347^8/8! ~ 5e-9). Results below the
// normal range are flushed to 0: such a T is negligible.
template <class F>
OPTIVOL_HD OPTIVOL_INLINE F exp_neg(F x) {
  using L = Lanes<F>;
  x = L::min(x, L::splat(100.0f));  // keeps n in int range; exp(-100) flushes to 0 anyway
  const F y = x * L::splat(-1.44269504088896341f);
  const typename L::I ni = L::trunc(y + L::select(y < L::splat(0.0f), L::splat(-0.5f), L::splat(0.5f)));
  const F n = L::to_float(ni);
  F r = -x - n * L::splat(0.693145751953125f);
  r = r - n * L::splat(1.428606765330187e-06f);
  F p = L::splat(1.0f / 5040.0f);
  p = p * r + L::splat(1.0f / 720.0f);
  p = p * r + L::splat(1.0f / 120.0f);
  p = p * r + L::splat(1.0f / 24.0f);
  p = p * r + L::splat(1.0f / 6.0f);
  p = p * r + L::splat(0.5f);
  p = p * r + L::splat(1.0f);
  p = p * r + L::splat(1.0f);
  typename L::I e = ni + L::splat_i(127);
  e = L::select_i(e > L::splat_i(0), e, L::splat_i(0));  // 2^(e-127) with e = 0 -> +0.0
  return p * L::from_bits(e << 23);
}

// (1 - exp(-x))/x by its series sum_{k=0..7} (-1)^k x^k / (k+1)!, for
// x < 1/2 (exactly 1 at x = 0, with no division): the first omitted term
// relative to the sum (> 0.78) is x^8/9!/0.78 < 1.4e-8, a quarter of a float
// ulp there.
template <class F>
OPTIVOL_HD OPTIVOL_INLINE F one_minus_exp_over_x_series(F x) {
  using L = Lanes<F>;
  F p = L::splat(-1.0f / 40320.0f);
  p = p * x + L::splat(1.0f / 5040.0f);
  p = p * x - L::splat(1.0f / 720.0f);
  p = p * x + L::splat(1.0f / 120.0f);
  p = p * x - L::splat(1.0f / 24.0f);
  p = p * x + L::splat(1.0f / 6.0f);
  p = p * x - L::splat(0.5f);
  return p * x + L::splat(1.0f);
}

// 1 - exp(-x) by the series above times x: for x < 1/4 the first omitted
// term relative to the sum (~x) is x^8/9! < 4.2e-11.
template <class F>
OPTIVOL_HD OPTIVOL_INLINE F one_minus_exp_series(F x) {
  return x * one_minus_exp_over_x_series(x);
}

// 1 - exp(-x) for x >= 0 without cancellation: the series below 1/4, and
// 1 - exp(-x) above, where exp(-x) < 0.78 and the subtraction loses under two bits.
template <class F>
OPTIVOL_HD OPTIVOL_INLINE F one_minus_exp_neg(F x) {
  using L = Lanes<F>;
  return L::select(x < L::splat(0.25f), one_minus_exp_series(x), L::splat(1.0f) - exp_neg(x));
}

// ln(x) for normal x > 0, relative error < 2e-7 (absolute < 1e-7 near 1):
// x = m 2^e with m in [sqrt(1/2), sqrt(2)), ln x = e ln 2 + ln m, and
// ln m = 2 atanh(s), s = (m - 1)/(m + 1), |s| < 0.1716, by its series to s^9
// (first omitted term 2 s^11 / 11 < 7e-10).
template <class F>
OPTIVOL_HD OPTIVOL_INLINE F log_pos(F x) {
  using L = Lanes<F>;
  const typename L::I b = L::bits(x);
  typename L::I e = ((b >> 23) & L::splat_i(0xff)) - L::splat_i(127);
  F m = L::from_bits((b & L::splat_i(0x7fffff)) | L::splat_i(0x3f800000));  // [1, 2)
  const typename L::M big = m > L::splat(1.41421356f);
  m = L::select(big, m * L::splat(0.5f), m);
  e = L::select_i(big, e + L::splat_i(1), e);
  const F s = (m - L::splat(1.0f)) / (m + L::splat(1.0f)), s2 = s * s;
  F p = L::splat(2.0f / 9.0f);
  p = p * s2 + L::splat(2.0f / 7.0f);
  p = p * s2 + L::splat(2.0f / 5.0f);
  p = p * s2 + L::splat(2.0f / 3.0f);
  p = p * s2 + L::splat(2.0f);
  return L::to_float(e) * L::splat(0.693147180559945f) + s * p;
}

// c^s for c in (0, 1] and s >= 0 (the specular lobes' cos^s): exp(-s (-ln c)),
// relative error below 3e-7 + 2.6e-7 max(s, |s ln c|); 0 for c <= 0.
template <class F>
OPTIVOL_HD OPTIVOL_INLINE F pow_unit(F c, F s) {
  using L = Lanes<F>;
  const typename L::M pos = c > L::splat(0.0f);
  const F lc = log_pos(L::select(pos, c, L::splat(1.0f)));
  return L::select(pos, exp_neg(-(s * lc)), L::splat(0.0f));
}

}  // namespace optivol

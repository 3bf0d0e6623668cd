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

// 1 - exp(-x) by its series sum_{k=1..7} (-1)^(k+1) x^k / k! in Horner form:
// for x < 1/4 the first omitted term, relative to the sum ~x, is x^7/8! < 1.5e-9.
template <class F>
OPTIVOL_HD OPTIVOL_INLINE F one_minus_exp_series(F x) {
  using L = Lanes<F>;
  F p = L::splat(-1.0f / 5040.0f);
  p = p * x + L::splat(1.0f / 720.0f);
  p = p * x - L::splat(1.0f / 120.0f);
  p = p * x + L::splat(1.0f / 24.0f);
  p = p * x - L::splat(1.0f / 6.0f);
  p = p * x + L::splat(0.5f);
  p = p * x - L::splat(1.0f);
  return -x * p;
}

// 1 - exp(-x) for x >= 0 without cancellation: the series below 1/4, and
// 1 - exp(-x) above, where exp(-x) < 0.78 and the subtraction loses under two bits.
template <class F>
OPTIVOL_HD OPTIVOL_INLINE F one_minus_exp_neg(F x) {
  using L = Lanes<F>;
  return L::select(x < L::splat(0.25f), one_minus_exp_series(x), L::splat(1.0f) - exp_neg(x));
}

}  // namespace optivol

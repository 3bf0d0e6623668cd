// Inline exponentials for the segment schemes. std::exp/std::expm1 are calls
// into libm that the compiler cannot inline or vectorise; these are branch-light
// polynomial versions accurate to a few float ulps (tested against libm in
// tests/math/exp_test.cpp).
#pragma once

#include <cstdint>
#include <cstring>

#include "optivol/core/hd.h"

namespace optivol {

// exp(-x) for x >= 0 (and tiny negative rounding), relative error < 3e-7.
// exp(-x) = 2^n 2^f with n = round(-x log2 e), f in [-1/2, 1/2]; 2^f by a
// Taylor polynomial of e^r, r = f ln 2 reduced by Cody-Waite.
OPTIVOL_HD OPTIVOL_INLINE float exp_neg(float x) {
  if (!(x < 87.0f)) return 0.0f;  // also NaN -> 0 (opaque), never taken for valid media
  const float y = -x * 1.44269504088896341f;
  const float n = float(int32_t(y + (y < 0 ? -0.5f : 0.5f)));
  // f = -x - n ln2 by Cody-Waite: ln2 split in a part exact in float and a
  // correction, so the reduction loses nothing for large x.
  float f = -x - n * 0.693145751953125f;
  f = f - n * 1.428606765330187e-06f;  // f in [-0.347, 0.347]
  // e^f, Taylor to f^7: truncation < 0.347^8/8! ~ 5e-9.
  float p = 1.0f / 5040.0f;
  p = p * f + 1.0f / 720.0f;
  p = p * f + 1.0f / 120.0f;
  p = p * f + 1.0f / 24.0f;
  p = p * f + 1.0f / 6.0f;
  p = p * f + 0.5f;
  p = p * f + 1.0f;
  p = p * f + 1.0f;
  const int32_t e = int32_t(n) + 127;
  if (e <= 0) return 0.0f;  // below the normal range: T is negligible
  uint32_t bits = uint32_t(e) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

// 1 - exp(-x) for x >= 0 without cancellation: a series below 1/4 (the first
// omitted term, relative to the sum ~x, is x^7/8! < 1.5e-9), 1 - exp_neg(x)
// above (there exp(-x) < 0.78, so the subtraction loses under two bits).
// The series alone: sum_{k=1..7} (-1)^(k+1) x^k / k!, Horner form; accurate
// for x < 1/4.
OPTIVOL_HD OPTIVOL_INLINE float one_minus_exp_series(float x) {
  float p = -1.0f / 5040.0f;
  p = p * x + 1.0f / 720.0f;
  p = p * x - 1.0f / 120.0f;
  p = p * x + 1.0f / 24.0f;
  p = p * x - 1.0f / 6.0f;
  p = p * x + 0.5f;
  p = p * x - 1.0f;
  return -x * p;
}

OPTIVOL_HD OPTIVOL_INLINE float one_minus_exp_neg(float x) {
  return x < 0.25f ? one_minus_exp_series(x) : 1.0f - exp_neg(x);
}

}  // namespace optivol

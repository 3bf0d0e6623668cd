// IEEE 754 binary16 ("half") conversions, bit by bit so that they run on any
// device: the precomputed gradient volume stores its components in half
// precision (field/gradient.h), which the CPU packet kernel gathers 64 bits
// (one grid point) at a time and converts with the hardware instruction.
#pragma once

#include <cstdint>
#include <cstring>

#include "optivol/core/hd.h"

namespace optivol {

OPTIVOL_HD OPTIVOL_INLINE float half_to_float(uint16_t h) {
  const uint32_t sign = uint32_t(h & 0x8000u) << 16, e = (h >> 10) & 0x1fu, m = h & 0x3ffu;
  uint32_t bits;
  if (e == 0) {
    // Zero or subnormal: m 2^-24, exact in float.
    float f = float(m) * 5.9604644775390625e-8f;
    std::memcpy(&bits, &f, sizeof bits);
    bits |= sign;
  } else if (e == 31) {
    bits = sign | 0x7f800000u | (m << 13);  // inf, NaN
  } else {
    bits = sign | ((e + 112u) << 23) | (m << 13);
  }
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

// Rounds to the nearest half, ties to even; beyond the largest finite half
// (65504) gives infinity, NaN stays NaN.
OPTIVOL_HD inline uint16_t float_to_half(float f) {
  uint32_t x;
  std::memcpy(&x, &f, sizeof x);
  const uint32_t sign = (x >> 16) & 0x8000u;
  const uint32_t ax = x & 0x7fffffffu;
  if (ax >= 0x7f800000u) return uint16_t(sign | 0x7c00u | (ax > 0x7f800000u ? 0x200u : 0u));
  if (ax >= 0x477ff000u) return uint16_t(sign | 0x7c00u);  // rounds above 65504
  if (ax < 0x38800000u) {
    // Below the smallest normal half (2^-14): a subnormal m 2^-24, rounded.
    if (ax < 0x33000000u) return uint16_t(sign);  // below half of 2^-24: 0
    const uint32_t e = ax >> 23, mant = (ax & 0x7fffffu) | 0x800000u;
    const uint32_t shift = 126u - e;  // 14..24 for e in 102..112
    uint32_t q = mant >> shift;
    const uint32_t rem = mant & ((1u << shift) - 1u), halfway = 1u << (shift - 1u);
    if (rem > halfway || (rem == halfway && (q & 1u))) ++q;
    return uint16_t(sign | q);
  }
  uint32_t h = ((ax >> 13) - (112u << 10));
  const uint32_t rem = ax & 0x1fffu;
  if (rem > 0x1000u || (rem == 0x1000u && (h & 1u))) ++h;  // a carry into the exponent is right
  return uint16_t(sign | h);
}

}  // namespace optivol

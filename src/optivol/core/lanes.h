// Lane abstraction for kernels that run on one float (scalar, any device) or
// on a SIMD vector of floats (backend/cpu/simd.h). Arithmetic uses the
// ordinary operators; the few operations that differ between a float and a
// vector (select, conversions, gathers) go through Lanes<F>. Functions written
// against Lanes<F> serve the scalar kernels and the CPU packet kernels alike,
// so each formula exists once.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

#include "optivol/core/hd.h"

namespace optivol {

template <class F>
struct Lanes;

template <>
struct Lanes<float> {
  using I = int32_t;  // integer lanes
  using M = bool;     // comparison result
  static constexpr int width = 1;
  OPTIVOL_HD static OPTIVOL_INLINE float splat(float v) { return v; }
  OPTIVOL_HD static OPTIVOL_INLINE I splat_i(int32_t v) { return v; }
  OPTIVOL_HD static OPTIVOL_INLINE float select(M m, float a, float b) { return m ? a : b; }
  OPTIVOL_HD static OPTIVOL_INLINE bool all(M m) { return m; }  // every lane set
  OPTIVOL_HD static OPTIVOL_INLINE I select_i(M m, I a, I b) { return m ? a : b; }
  OPTIVOL_HD static OPTIVOL_INLINE I trunc(float x) { return int32_t(x); }  // toward zero; |x| < 2^31
  OPTIVOL_HD static OPTIVOL_INLINE float to_float(I i) { return float(i); }
  OPTIVOL_HD static OPTIVOL_INLINE float from_bits(I i) {
    float f;
    std::memcpy(&f, &i, sizeof f);
    return f;
  }
  OPTIVOL_HD static OPTIVOL_INLINE I bits(float f) {
    I i;
    std::memcpy(&i, &f, sizeof i);
    return i;
  }
  OPTIVOL_HD static OPTIVOL_INLINE float sqrt(float x) { return std::sqrt(x); }
  OPTIVOL_HD static OPTIVOL_INLINE float min(float a, float b) { return a < b ? a : b; }
  OPTIVOL_HD static OPTIVOL_INLINE float max(float a, float b) { return a > b ? a : b; }
  OPTIVOL_HD static OPTIVOL_INLINE float gather(const float* p, I i) { return p[i]; }
  OPTIVOL_HD static OPTIVOL_INLINE I gather_i(const int32_t* p, I i) { return p[i]; }
};

}  // namespace optivol

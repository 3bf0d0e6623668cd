// SIMD lanes for the CPU packet kernels: 16 floats as a GCC/Clang vector
// extension type. The compiler maps it to one AVX-512 register, two AVX2
// registers or four SSE/NEON registers, whatever -march allows, so the code is
// portable; only the gathers use an AVX-512 intrinsic where it exists.
#pragma once

#include <cstdint>

#include "optivol/core/lanes.h"

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace optivol {

using V16f = float __attribute__((vector_size(64)));
using V16i = int32_t __attribute__((vector_size(64)));

template <>
struct Lanes<V16f> {
  using I = V16i;
  using M = V16i;  // all-ones / zero per lane, as vector comparisons give
  static constexpr int width = 16;
  static OPTIVOL_INLINE V16f splat(float v) { return V16f{} + v; }
  static OPTIVOL_INLINE I splat_i(int32_t v) { return I{} + v; }
  static OPTIVOL_INLINE V16f select(M m, V16f a, V16f b) { return m ? a : b; }
  static OPTIVOL_INLINE I select_i(M m, I a, I b) { return m ? a : b; }
  // Every lane of m set (m's lanes are all-ones or zero).
  static OPTIVOL_INLINE bool all(M m) {
#if defined(__AVX512F__)
    return _mm512_cmpeq_epi32_mask(reinterpret_cast<__m512i>(m), _mm512_set1_epi32(-1)) == __mmask16(0xffff);
#else
    bool r = true;
    for (int l = 0; l < 16; ++l) r &= m[l] != 0;
    return r;
#endif
  }
  // The first lane of m that is set; 16 where none is.
  static OPTIVOL_INLINE int first_set(M m) {
#if defined(__AVX512F__)
    const unsigned bits = _mm512_test_epi32_mask(reinterpret_cast<__m512i>(m), reinterpret_cast<__m512i>(m));
    return bits ? __builtin_ctz(bits) : 16;
#else
    for (int l = 0; l < 16; ++l)
      if (m[l]) return l;
    return 16;
#endif
  }
  static OPTIVOL_INLINE I trunc(V16f x) { return __builtin_convertvector(x, I); }
  static OPTIVOL_INLINE V16f to_float(I i) { return __builtin_convertvector(i, V16f); }
  static OPTIVOL_INLINE V16f from_bits(I i) { return reinterpret_cast<V16f>(i); }  // same size: the bits
  static OPTIVOL_INLINE I bits(V16f f) { return reinterpret_cast<I>(f); }
  static OPTIVOL_INLINE V16f sqrt(V16f x) {
#if defined(__AVX512F__)
    // (The zero-masked form: GCC 12's plain one warns -Wmaybe-uninitialized.)
    return reinterpret_cast<V16f>(_mm512_maskz_sqrt_ps(__mmask16(0xffff), reinterpret_cast<__m512>(x)));
#else
    for (int l = 0; l < 16; ++l) x[l] = __builtin_sqrtf(x[l]);
    return x;
#endif
  }
  static OPTIVOL_INLINE V16f min(V16f a, V16f b) { return a < b ? a : b; }
  static OPTIVOL_INLINE V16f max(V16f a, V16f b) { return a > b ? a : b; }
  static OPTIVOL_INLINE V16f gather(const float* p, I i) {
#if defined(__AVX512F__)
    // (The masked form with a zero source: GCC 12's unmasked one starts from
    // an undefined register and warns -Wmaybe-uninitialized.)
    return reinterpret_cast<V16f>(
        _mm512_mask_i32gather_ps(_mm512_setzero_ps(), __mmask16(0xffff), reinterpret_cast<__m512i>(i), p, 4));
#else
    V16f r;
    for (int l = 0; l < 16; ++l) r[l] = p[i[l]];
    return r;
#endif
  }
  // The same for the lanes where m is set (others 0): masked-off lanes load
  // nothing (the portable path of the packet kernel's trilinear gathers).
  static OPTIVOL_INLINE V16f gather_masked(const float* p, I i, M m) {
    V16f r;
    for (int l = 0; l < 16; ++l) r[l] = m[l] ? p[i[l]] : 0.0f;
    return r;
  }
  static OPTIVOL_INLINE I gather_i(const int32_t* p, I i) {
#if defined(__AVX512F__)
    return reinterpret_cast<I>(
        _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), __mmask16(0xffff), reinterpret_cast<__m512i>(i), p, 4));
#else
    I r;
    for (int l = 0; l < 16; ++l) r[l] = p[i[l]];
    return r;
#endif
  }
  // Lane l of the result is a[l - 1]; lane 0 is `first`.
  static OPTIVOL_INLINE V16f shift_in(V16f a, float first) {
    const I idx = {16, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14};
    return __builtin_shuffle(a, splat(first), idx);
  }
  // Lane l of the result is a[l - s] for l >= s, `fill` below.
  template <int S>
  static OPTIVOL_INLINE V16f shift_by(V16f a, float fill) {
    I idx;
    for (int l = 0; l < 16; ++l) idx[l] = l >= S ? l - S : 16;
    return __builtin_shuffle(a, splat(fill), idx);
  }
  // Inclusive prefix product over the lanes (Hillis-Steele, 4 steps).
  static OPTIVOL_INLINE V16f prefix_product(V16f a) {
    a *= shift_by<1>(a, 1.0f);
    a *= shift_by<2>(a, 1.0f);
    a *= shift_by<4>(a, 1.0f);
    a *= shift_by<8>(a, 1.0f);
    return a;
  }
  // A reduction of the lanes by op, as a tree of 4 steps.
  template <class Op>
  static OPTIVOL_INLINE float reduce(V16f a, Op op) {
    a = op(a, __builtin_shuffle(a, I{8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3, 4, 5, 6, 7}));
    a = op(a, __builtin_shuffle(a, I{4, 5, 6, 7, 0, 1, 2, 3, 12, 13, 14, 15, 8, 9, 10, 11}));
    a = op(a, __builtin_shuffle(a, I{2, 3, 0, 1, 6, 7, 4, 5, 10, 11, 8, 9, 14, 15, 12, 13}));
    a = op(a, __builtin_shuffle(a, I{1, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10, 13, 12, 15, 14}));
    return a[0];
  }
  static OPTIVOL_INLINE float sum(V16f a) {
    return reduce(a, [](V16f x, V16f y) { return x + y; });
  }
  // Smallest and largest lane (NaN lanes may or may not be dropped, so
  // callers replace them first).
  static OPTIVOL_INLINE float hmin(V16f a) {
    return reduce(a, [](V16f x, V16f y) { return min(x, y); });
  }
  static OPTIVOL_INLINE float hmax(V16f a) {
    return reduce(a, [](V16f x, V16f y) { return max(x, y); });
  }
  static OPTIVOL_INLINE V16f iota() { return V16f{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15}; }
};

}  // namespace optivol

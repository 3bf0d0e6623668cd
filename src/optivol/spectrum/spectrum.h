// One value type for every radiance, albedo and extinction coefficient
// (DESIGN.md §2, Spectrum): N channels with component-wise arithmetic. RGB is
// SampledSpectrum<3>; §5's sampled wavelengths are SampledSpectrum<N> with
// their wavelengths carried beside it (hero-wavelength rotation picks the
// channel that drives free-flight sampling, exactly as the path tracer's
// hero channel does for RGB), so estimators written against this type need
// no rewrite for them.
#pragma once

#include <cmath>

#include "optivol/core/vec.h"

namespace optivol {

template <int N>
struct SampledSpectrum {
  static constexpr int kChannels = N;
  float c[N];

  OPTIVOL_HD constexpr SampledSpectrum() : c{} {}
  OPTIVOL_HD constexpr explicit SampledSpectrum(float v) : c{} {
    for (int i = 0; i < N; ++i) c[i] = v;
  }
  OPTIVOL_HD constexpr float operator[](int i) const { return c[i]; }
  OPTIVOL_HD constexpr float& operator[](int i) { return c[i]; }

  OPTIVOL_HD constexpr float max_component() const {
    float m = c[0];
    for (int i = 1; i < N; ++i) m = c[i] > m ? c[i] : m;
    return m;
  }
  OPTIVOL_HD constexpr float min_component() const {
    float m = c[0];
    for (int i = 1; i < N; ++i) m = c[i] < m ? c[i] : m;
    return m;
  }
  OPTIVOL_HD constexpr float average() const {
    float s = 0;
    for (int i = 0; i < N; ++i) s += c[i];
    return s / float(N);
  }
  OPTIVOL_HD constexpr bool is_zero() const {
    for (int i = 0; i < N; ++i)
      if (c[i] != 0.0f) return false;
    return true;
  }
  // Every channel equal (grey media take the scalar fast paths).
  OPTIVOL_HD constexpr bool is_grey() const {
    for (int i = 1; i < N; ++i)
      if (c[i] != c[0]) return false;
    return true;
  }
};

#define OPTIVOL_SPECTRUM_OP(op)                                                                                 \
  template <int N>                                                                                              \
  OPTIVOL_HD constexpr SampledSpectrum<N> operator op(SampledSpectrum<N> a, const SampledSpectrum<N>& b) {      \
    for (int i = 0; i < N; ++i) a.c[i] = a.c[i] op b.c[i];                                                      \
    return a;                                                                                                   \
  }                                                                                                             \
  template <int N>                                                                                              \
  OPTIVOL_HD constexpr SampledSpectrum<N> operator op(SampledSpectrum<N> a, float s) {                          \
    for (int i = 0; i < N; ++i) a.c[i] = a.c[i] op s;                                                           \
    return a;                                                                                                   \
  }                                                                                                             \
  template <int N>                                                                                              \
  OPTIVOL_HD constexpr SampledSpectrum<N>& operator op##=(SampledSpectrum<N>& a, const SampledSpectrum<N>& b) { \
    a = a op b;                                                                                                 \
    return a;                                                                                                   \
  }                                                                                                             \
  template <int N>                                                                                              \
  OPTIVOL_HD constexpr SampledSpectrum<N>& operator op##=(SampledSpectrum<N>& a, float s) {                     \
    a = a op s;                                                                                                 \
    return a;                                                                                                   \
  }
OPTIVOL_SPECTRUM_OP(+)
OPTIVOL_SPECTRUM_OP(-)
OPTIVOL_SPECTRUM_OP(*)
#undef OPTIVOL_SPECTRUM_OP

template <int N>
OPTIVOL_HD constexpr SampledSpectrum<N> operator*(float s, SampledSpectrum<N> a) {
  return a * s;
}
// Component-wise division; 0/0 gives 0 (a channel with no density and no
// pdf contributes nothing, as in pbrt-v4's SafeDiv).
template <int N>
OPTIVOL_HD constexpr SampledSpectrum<N> safe_div(SampledSpectrum<N> a, const SampledSpectrum<N>& b) {
  for (int i = 0; i < N; ++i) a.c[i] = b.c[i] != 0.0f ? a.c[i] / b.c[i] : 0.0f;
  return a;
}
template <int N>
OPTIVOL_HD constexpr SampledSpectrum<N> operator/(SampledSpectrum<N> a, float s) {
  return a * (1.0f / s);
}
template <int N>
OPTIVOL_HD inline SampledSpectrum<N> exp(SampledSpectrum<N> a) {
  for (int i = 0; i < N; ++i) a.c[i] = std::exp(a.c[i]);
  return a;
}
template <int N>
OPTIVOL_HD constexpr SampledSpectrum<N> clamp_zero(SampledSpectrum<N> a) {
  for (int i = 0; i < N; ++i) a.c[i] = a.c[i] > 0.0f ? a.c[i] : 0.0f;
  return a;
}

using RgbSpectrum = SampledSpectrum<3>;

OPTIVOL_HD constexpr RgbSpectrum to_spectrum(Rgb v) {
  RgbSpectrum s;
  s.c[0] = v.x;
  s.c[1] = v.y;
  s.c[2] = v.z;
  return s;
}
OPTIVOL_HD constexpr Rgb to_rgb(const RgbSpectrum& s) { return Rgb(s.c[0], s.c[1], s.c[2]); }

}  // namespace optivol

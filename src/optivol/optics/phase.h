// Phase functions (survey §3.3) p(cos theta), theta the angle between the
// light's travel direction and the scattered direction, normalized so that
// their integral over the sphere is 1, with importance sampling (the pdf is p
// itself). Used as local illumination (a sample lit from any direction, also
// from behind) and, later, by the scattering models.
//  - isotropic: 1 / (4 pi);
//  - Henyey–Greenstein: (1 - g^2) / (4 pi (1 + g^2 - 2 g cos)^(3/2)), mean cosine g;
//  - Schlick: (1 - k^2) / (4 pi (1 - k cos)^2), k = 1.55 g - 0.55 g^3 (HG-like);
//  - Rayleigh: 3 / (16 pi) (1 + cos^2);
//  - Blinn's diffusely reflecting sphere: (8 / (3 pi)) (sin a + (pi - a) cos a) / (4 pi)
//    with a = pi - theta the phase angle (large Lambertian particles, Blinn 1982).
#pragma once

#include <cmath>

#include "optivol/core/vec.h"

namespace optivol {

enum class PhaseFunction : uint8_t { Isotropic, HenyeyGreenstein, Schlick, Rayleigh, LambertSphere };

OPTIVOL_HD inline float phase(PhaseFunction f, float g, float c) {
  constexpr float inv4pi = 0.0795774715f, pi = 3.14159265358979f;
  c = c < -1.0f ? -1.0f : (c > 1.0f ? 1.0f : c);
  switch (f) {
    case PhaseFunction::Isotropic: return inv4pi;
    case PhaseFunction::HenyeyGreenstein: {
      const float d = 1.0f + g * g - 2.0f * g * c;
      return inv4pi * (1.0f - g * g) / (d * std::sqrt(d));
    }
    case PhaseFunction::Schlick: {
      const float k = 1.55f * g - 0.55f * g * g * g, d = 1.0f - k * c;
      return inv4pi * (1.0f - k * k) / (d * d);
    }
    case PhaseFunction::Rayleigh: return 3.0f / (16.0f * pi) * (1.0f + c * c);
    case PhaseFunction::LambertSphere: {
      const float a = std::acos(-c);  // phase angle
      return inv4pi * (8.0f / (3.0f * pi)) * (std::sin(a) + (pi - a) * std::cos(a));
    }
  }
  return inv4pi;
}

// cos(theta) drawn with density proportional to p (the azimuth is uniform).
// u1, u2 uniform in [0, 1); rejection sampling for the Lambert sphere draws
// further numbers from `more` (a callable returning uniforms).
template <class More>
OPTIVOL_HD inline float sample_phase_cos(PhaseFunction f, float g, float u1, More&& more) {
  switch (f) {
    case PhaseFunction::Isotropic: return 1.0f - 2.0f * u1;
    case PhaseFunction::HenyeyGreenstein: {
      if (std::fabs(g) < 1e-3f) return 1.0f - 2.0f * u1;
      const float s = (1.0f - g * g) / (1.0f - g + 2.0f * g * u1);
      return (1.0f + g * g - s * s) / (2.0f * g);
    }
    case PhaseFunction::Schlick: {
      const float k = 1.55f * g - 0.55f * g * g * g;
      // Inverse of the CDF (1 - k) / (2k) (1/(1 - k c) - 1/(1 + k)) ... solved for c.
      return (2.0f * u1 + k - 1.0f) / (2.0f * k * u1 - k + 1.0f);
    }
    case PhaseFunction::Rayleigh: {
      // CDF (mu^3 + 3 mu + 4) / 8 = u: Cardano for mu^3 + 3 mu + (4 - 8u) = 0.
      const float q = 4.0f - 8.0f * u1, r = std::sqrt(0.25f * q * q + 1.0f);
      return std::cbrt(-0.5f * q + r) + std::cbrt(-0.5f * q - r);
    }
    case PhaseFunction::LambertSphere: {
      // Rejection against the uniform density, bounded by the back-scatter peak.
      constexpr float pmax = 0.2122066f;  // (8/3) / (4 pi)
      float c = 1.0f - 2.0f * u1;
      for (int i = 0; i < 64 && more() * pmax > phase(f, g, c); ++i) c = 1.0f - 2.0f * more();
      return c;
    }
  }
  return 1.0f - 2.0f * u1;
}

}  // namespace optivol

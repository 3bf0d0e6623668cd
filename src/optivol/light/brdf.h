// Reflection models on the normalized gradient (survey §3.1–3.2), as BRDFs
// f_r(l, v) in 1/sr for unit vectors n (normal), l (to the light) and v (to
// the eye). All are reciprocal and energy-conserving (directional albedo
// <= 1 when kd + ks <= 1):
//  - Lambert: kd / pi;
//  - Phong (normalized, Lafortune & Willems): kd / pi + ks (s + 2) / (2 pi) cos^s(alpha),
//    alpha between v and the mirror direction of l;
//  - Blinn–Phong (normalized): kd / pi + ks c(s) cos^s(theta_h), theta_h
//    between n and the half vector, c(s) = (s + 2)(s + 4) / (8 pi (2^(-s/2) + s))
//    (the specular lobe's albedo is then exactly 1 at normal incidence, its
//    largest; the common (s + 8) / (8 pi) exceeds 1 by up to 3%).
#pragma once

#include <cmath>

#include "optivol/core/vec.h"

namespace optivol {

enum class ShadingModel : uint8_t { None, Lambert, Phong, BlinnPhong };

struct BrdfParams {
  float kd = 0.8f, ks = 0.2f, shininess = 32.0f;
};

OPTIVOL_HD inline float brdf(ShadingModel m, const BrdfParams& p, Vec3 n, Vec3 l, Vec3 v) {
  constexpr float inv_pi = 0.31830988618f;
  switch (m) {
    case ShadingModel::None: return 0.0f;
    case ShadingModel::Lambert: return p.kd * inv_pi;
    case ShadingModel::Phong: {
      const Vec3 r = n * (2.0f * dot(n, l)) - l;
      const float c = dot(r, v);
      const float spec = c > 0.0f ? (p.shininess + 2.0f) * 0.5f * inv_pi * std::pow(c, p.shininess) : 0.0f;
      return p.kd * inv_pi + p.ks * spec;
    }
    case ShadingModel::BlinnPhong: {
      const Vec3 hsum = l + v;
      const float hl = length(hsum);
      const float c = hl > 0.0f ? dot(n, hsum) / hl : 0.0f;
      const float s = p.shininess;
      const float norm = (s + 2.0f) * (s + 4.0f) * 0.125f * inv_pi / (std::exp2(-0.5f * s) + s);
      const float spec = c > 0.0f ? norm * std::pow(c, s) : 0.0f;
      return p.kd * inv_pi + p.ks * spec;
    }
  }
  return 0.0f;
}

}  // namespace optivol

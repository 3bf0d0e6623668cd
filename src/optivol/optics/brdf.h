// Reflection models on the normalized gradient (survey §3.1–3.2; Cook–Torrance
// below), as BRDFs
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
#include "optivol/modes.h"

namespace optivol {

enum class ShadingModel : uint8_t { None, Lambert, Phong, BlinnPhong, CookTorrance, BrdfTable, Gooch, Vicinity };
// Microfacet: optivol/modes.h (a RenderOptions mode).

struct BrdfParams {
  float kd = 0.8f, ks = 0.2f, shininess = 32.0f;
  // Cook–Torrance: microfacet distribution D, its roughness alpha, and the
  // Fresnel reflectance at normal incidence F0 (Schlick).
  Microfacet distribution = Microfacet::GGX;
  float roughness = 0.3f, f0 = 0.04f;
};

// Cook–Torrance (Cook & Torrance 1982; Walter et al. 2007):
//   f = kd / pi + ks D(h) G(l, v) F(v.h) / (4 (n.l)(n.v)),
// D = GGX or Beckmann with roughness alpha, G the separable Smith shadowing
// of that D (exact Lambda for GGX, Walter's rational fit for Beckmann), F
// Schlick's approximation. Reciprocal; the microfacet term's albedo is below
// 1 (single scattering loses energy at grazing angles).
OPTIVOL_HD inline float cook_torrance_specular(const BrdfParams& p, Vec3 n, Vec3 l, Vec3 v) {
  constexpr float pi = 3.14159265358979f;
  const float nl = dot(n, l), nv = dot(n, v);
  if (nl <= 0.0f || nv <= 0.0f) return 0.0f;
  const Vec3 hs = l + v;
  const float hl = length(hs);
  if (!(hl > 0.0f)) return 0.0f;
  const Vec3 h = hs / hl;
  const float nh = dot(n, h), vh = dot(v, h);
  const float a = p.roughness > 1e-4f ? p.roughness : 1e-4f, a2 = a * a;
  float D, G;
  if (p.distribution == Microfacet::GGX) {
    const float d = nh * nh * (a2 - 1.0f) + 1.0f;
    D = a2 / (pi * d * d);
    auto g1 = [&](float c) { return 2.0f * c / (c + std::sqrt(a2 + (1.0f - a2) * c * c)); };
    G = g1(nl) * g1(nv);
  } else {
    const float c2 = nh * nh, t2 = (1.0f - c2) / c2;
    D = std::exp(-t2 / a2) / (pi * a2 * c2 * c2);
    auto g1 = [&](float c) {
      const float b = c / (a * std::sqrt(1.0f - c * c) + 1e-30f);
      return b < 1.6f ? (3.535f * b + 2.181f * b * b) / (1.0f + 2.276f * b + 2.577f * b * b) : 1.0f;
    };
    G = g1(nl) * g1(nv);
  }
  const float m = 1.0f - (vh > 0.0f ? vh : 0.0f);
  const float F = p.f0 + (1.0f - p.f0) * (m * m * m * m * m);
  return D * G * F / (4.0f * nl * nv);
}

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
    case ShadingModel::CookTorrance: return p.kd * inv_pi + p.ks * cook_torrance_specular(p, n, l, v);
    case ShadingModel::BrdfTable: return 0.0f;  // RGB tables: optics/brdf_table.h, via reflected()
    case ShadingModel::Gooch: return 0.0f;      // not a BRDF: light/shade.h, gooch()
    case ShadingModel::Vicinity: return 0.0f;   // not a BRDF: light/shade.h, ShadedClassifier
  }
  return 0.0f;
}

}  // namespace optivol

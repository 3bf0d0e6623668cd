// Phase functions as values with their own parameters (survey §3.3, §4): the
// scattering estimators evaluate and sample one of these per scattering
// event. p(cos theta), theta between the light's travel direction before and
// after scattering, integrates to 1 over the sphere; each kind is sampled
// exactly (pdf = p). The kinds of optics/phase.h (isotropic, Henyey–
// Greenstein, Schlick, Rayleigh, Lambert sphere) plus the double
// Henyey–Greenstein mixture w HG(g1) + (1 - w) HG(g2) (e.g. a forward and a
// backward lobe, as cloud and tissue models use).
#pragma once

#include <cmath>

#include "optivol/core/vec.h"
#include "optivol/modes.h"
#include "optivol/optics/phase.h"

namespace optivol {

// PhaseKind: optivol/modes.h (a RenderOptions mode).

struct Phase {
  PhaseKind kind = PhaseKind::Isotropic;
  float g = 0;       // HG, Schlick (HG-equivalent g); double HG: g1
  float g2 = 0;      // double HG: the second lobe
  float weight = 1;  // double HG: weight of the first lobe
};

OPTIVOL_HD inline PhaseFunction single_lobe(PhaseKind k) {
  switch (k) {
    case PhaseKind::HenyeyGreenstein: return PhaseFunction::HenyeyGreenstein;
    case PhaseKind::Schlick: return PhaseFunction::Schlick;
    case PhaseKind::Rayleigh: return PhaseFunction::Rayleigh;
    case PhaseKind::LambertSphere: return PhaseFunction::LambertSphere;
    default: return PhaseFunction::Isotropic;
  }
}

// p(cos theta).
OPTIVOL_HD inline float eval(const Phase& p, float cos_theta) {
  if (p.kind == PhaseKind::DoubleHG)
    return p.weight * phase(PhaseFunction::HenyeyGreenstein, p.g, cos_theta) +
           (1.0f - p.weight) * phase(PhaseFunction::HenyeyGreenstein, p.g2, cos_theta);
  return phase(single_lobe(p.kind), p.g, cos_theta);
}

// An orthonormal frame (t, b, n) around unit n (Duff et al. 2017).
OPTIVOL_HD inline void frame_around(Vec3 n, Vec3& t, Vec3& b) {
  const float s = std::copysign(1.0f, n.z);
  const float a = -1.0f / (s + n.z), c = n.x * n.y * a;
  t = Vec3(1.0f + s * n.x * n.x * a, s * c, -s * n.x);
  b = Vec3(c, s + n.y * n.y * a, -n.y);
}

// The unit direction at cos theta from `axis`, at azimuth 2 pi u.
OPTIVOL_HD inline Vec3 direction_around(Vec3 axis, float cos_theta, float u) {
  Vec3 t, b;
  frame_around(axis, t, b);
  const float s = std::sqrt(std::fmax(0.0f, 1.0f - cos_theta * cos_theta));
  const float phi = 6.28318530718f * u;
  return normalize(t * (s * std::cos(phi)) + b * (s * std::sin(phi)) + axis * cos_theta);
}

// A new travel direction for light that travelled along `d`, drawn with
// density p(d . w) (so the pdf in solid angle is eval(p, dot(d, w))). u1, u2,
// u3 uniform in [0, 1); `more` gives further uniforms (rejection sampling).
template <class More>
OPTIVOL_HD inline Vec3 sample_phase(const Phase& p, Vec3 d, float u1, float u2, float u3, More&& more) {
  float c;
  if (p.kind == PhaseKind::DoubleHG) {
    // Lobe by its weight, then that lobe's exact inverse CDF.
    const float g = u3 < p.weight ? p.g : p.g2;
    c = sample_phase_cos(PhaseFunction::HenyeyGreenstein, g, u1, more);
  } else {
    c = sample_phase_cos(single_lobe(p.kind), p.g, u1, more);
  }
  c = c < -1.0f ? -1.0f : (c > 1.0f ? 1.0f : c);
  return direction_around(d, c, u2);
}

}  // namespace optivol

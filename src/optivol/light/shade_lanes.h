// The shaded source term of light/shade.h on lanes (core/lanes.h), for the
// CPU packet kernel (render/packet_grid.h): the common case of Lambert,
// Phong or Blinn–Phong with any lights, glow, and no presence, 2D TF,
// silhouette, lighting TF or environment map. The formulas are those of
// reflected() and brdf() (survey §3.1–3.2),
//   C' = C (glow + sum_i E_i pi f_r(n, l_i, v) max(0, n . l_i)),
// n = -grad / |grad| turned toward the eye, glow alone where grad = 0; cos^s
// is pow_unit (math/exp.h) instead of std::pow; tests/light/shade_lanes_test.cpp
// checks the whole term against the scalar one (1e-5 relative).
#pragma once

#include <cmath>
#include <cstdint>

#include "optivol/integrate/segment.h"
#include "optivol/light/shade.h"
#include "optivol/math/exp.h"

namespace optivol {

// What one ray's samples share: the model's constants and, for directional
// lights and the headlight, l and the half vector h (point lights vary per
// sample).
struct RayShading {
  ShadingModel model = ShadingModel::BlinnPhong;
  float kd_over_pi = 0, ks = 0, s = 1, spec_norm = 0, glow = 0;
  int32_t s_whole = -1;  // s when it is a whole number up to kMaxWholeShininess, else -1
  Vec3 view;
  Vec3 origin, spacing;  // voxel -> world, for point lights
  int32_t n = 0;
  struct Lit {
    bool point = false;
    Vec3 l, h, pos;  // pos: point lights; l, h: the others
    Rgb E;
  } light[kMaxLights];
};

// The lobes' cos^s by repeated squaring for whole exponents up to this (the
// usual shininess values): about log2(s) + popcount(s) products, with a
// relative error below (s - 1) 6e-8 (each product rounds once and squaring
// doubles the error so far), under 4e-6; pow_unit (log and exp) otherwise.
constexpr int32_t kMaxWholeShininess = 64;

template <class F>
OPTIVOL_HD OPTIVOL_INLINE F lobe_power(F c, const RayShading& r) {
  using L = Lanes<F>;
  if (r.s_whole < 0) return pow_unit(c, L::splat(r.s));
  const typename L::M pos = c > L::splat(0.0f);
  F x = L::select(pos, c, L::splat(0.0f)), p = L::splat(1.0f);
  for (int32_t e = r.s_whole; e != 0; e >>= 1) {
    if (e & 1) p = p * x;
    if (e > 1) x = x * x;
  }
  return L::select(pos, p, L::splat(0.0f));  // 0 for c <= 0, as pow_unit
}

// Whether the packet term applies to this setup (else: the scalar classifier).
inline bool shading_has_lanes(const ShadingSetup& s) {
  return (s.model == ShadingModel::Lambert || s.model == ShadingModel::Phong || s.model == ShadingModel::BlinnPhong) &&
         !s.use_phase && !s.env.on() && s.silhouette == 0.0f && !s.shadows;
}

inline RayShading ray_shading(const ShadingSetup& s, Vec3 view, Vec3 origin, Vec3 spacing) {
  constexpr float inv_pi = 0.31830988618f;
  RayShading r;
  r.model = s.model;
  r.kd_over_pi = s.brdf.kd * inv_pi;
  r.ks = s.brdf.ks;
  r.s = s.brdf.shininess;
  const float sh = s.brdf.shininess;
  if (sh >= 0.0f && sh <= float(kMaxWholeShininess) && sh == std::floor(sh)) r.s_whole = int32_t(sh);
  r.spec_norm = s.model == ShadingModel::Phong
                    ? (sh + 2.0f) * 0.5f * inv_pi
                    : (sh + 2.0f) * (sh + 4.0f) * 0.125f * inv_pi / (std::exp2(-0.5f * sh) + sh);
  r.glow = s.glow;
  r.view = view;
  r.origin = origin;
  r.spacing = spacing;
  r.n = s.lights.n;
  for (int32_t i = 0; i < s.lights.n; ++i) {
    const Light& li = s.lights.light[i];
    RayShading::Lit& o = r.light[i];
    o.E = li.intensity;
    o.point = li.kind == LightKind::Point;
    o.pos = li.v;
    if (!o.point) {
      o.l = li.to_light(Vec3(), view);
      const Vec3 hs = o.l + view;
      const float hl = length(hs);
      o.h = hl > 0.0f ? hs / hl : Vec3();
    }
  }
  return r;
}

// C *= glow + sum of the lights' reflected radiance, for world-unit
// gradients (gx, gy, gz) at voxel positions (ux, uy, uz).
template <class F>
OPTIVOL_HD OPTIVOL_INLINE void shade_lanes(const RayShading& r, F gx, F gy, F gz, F ux, F uy, F uz, Rgb3<F>& C) {
  using L = Lanes<F>;
  const F zero = L::splat(0.0f);
  const F g2 = gx * gx + gy * gy + gz * gz;
  const typename L::M has = g2 > zero;
  const F inv = L::select(has, L::splat(-1.0f) / L::sqrt(L::select(has, g2, L::splat(1.0f))), zero);
  F nx = gx * inv, ny = gy * inv, nz = gz * inv;  // toward decreasing values
  const F nv = nx * r.view.x + ny * r.view.y + nz * r.view.z;
  const F flip = L::select(nv < zero, L::splat(-1.0f), L::splat(1.0f));  // two-sided
  nx = nx * flip;
  ny = ny * flip;
  nz = nz * flip;
  F Lr = L::splat(r.glow), Lg = Lr, Lb = Lr;
  constexpr float pi = 3.14159265358979f;
  for (int32_t i = 0; i < r.n; ++i) {
    const RayShading::Lit& li = r.light[i];
    F lx, ly, lz;
    if (li.point) {
      const F dx = L::splat(li.pos.x) - (ux * r.spacing.x + r.origin.x);
      const F dy = L::splat(li.pos.y) - (uy * r.spacing.y + r.origin.y);
      const F dz = L::splat(li.pos.z) - (uz * r.spacing.z + r.origin.z);
      const F d2 = dx * dx + dy * dy + dz * dz;
      const typename L::M away = d2 > zero;
      const F il = L::splat(1.0f) / L::sqrt(L::select(away, d2, L::splat(1.0f)));
      lx = L::select(away, dx * il, L::splat(r.view.x));
      ly = L::select(away, dy * il, L::splat(r.view.y));
      lz = L::select(away, dz * il, L::splat(r.view.z));
    } else {
      lx = L::splat(li.l.x);
      ly = L::splat(li.l.y);
      lz = L::splat(li.l.z);
    }
    const F c = nx * lx + ny * ly + nz * lz;
    F f = L::splat(r.kd_over_pi);
    if (r.model == ShadingModel::Phong) {
      // Mirror of l about n, against the eye.
      const F two_c = c + c;
      const F cr = (nx * two_c - lx) * r.view.x + (ny * two_c - ly) * r.view.y + (nz * two_c - lz) * r.view.z;
      f = f + L::splat(r.ks * r.spec_norm) * lobe_power(cr, r);
    } else if (r.model == ShadingModel::BlinnPhong) {
      F hx, hy, hz;
      if (li.point) {
        const F sx = lx + r.view.x, sy = ly + r.view.y, sz = lz + r.view.z;
        const F s2 = sx * sx + sy * sy + sz * sz;
        const typename L::M ok = s2 > zero;
        const F ih = L::select(ok, L::splat(1.0f) / L::sqrt(L::select(ok, s2, L::splat(1.0f))), zero);
        hx = sx * ih;
        hy = sy * ih;
        hz = sz * ih;
      } else {
        hx = L::splat(li.h.x);
        hy = L::splat(li.h.y);
        hz = L::splat(li.h.z);
      }
      const F ch = nx * hx + ny * hy + nz * hz;
      f = f + L::splat(r.ks * r.spec_norm) * lobe_power(ch, r);
    }
    const F term = L::select(has & (c > zero), f * c * L::splat(pi), zero);
    Lr = Lr + term * li.E.x;
    Lg = Lg + term * li.E.y;
    Lb = Lb + term * li.E.z;
  }
  C.r = C.r * Lr;
  C.g = C.g * Lg;
  C.b = C.b * Lb;
}

}  // namespace optivol

// Refraction (survey §3.4; Rodgman & Chen 2001, Li & Mueller 2005): the
// pieces a refracting tracer is made of, each checked against its closed form
// in tests/light/refraction_test.cpp.
//  - IndexMapView: the refractive index n(f) as a transfer function of the
//    scalar, piecewise linear between points [value, n] and clamped outside;
//    with the gradient of the data, grad n = n'(f) grad f.
//  - Snell's law at an interface (vector form) and total internal reflection;
//  - the exact Fresnel reflectance of an unpolarized wave at a dielectric
//    interface (the mean of the s and p reflectances);
//  - one step of the ray equation d/ds (n dx/ds) = grad n. With v = n dx/ds
//    and the parameter sigma (ds = n dsigma) it is the Hamiltonian system
//      dx/dsigma = v,  dv/dsigma = n grad n = grad(n^2 / 2),  |v| = n,
//    integrated with the leapfrog (Stoermer–Verlet) scheme: symplectic and
//    time-reversible, so the constraint |v| = n does not drift, second order
//    in the step, and exact where n^2 is linear in x (the path is then a
//    parabola in sigma). In a medium stratified along an axis the components
//    of v across the axis are conserved exactly (n sin(theta) = const: Snell's
//    law in the continuous limit).
#pragma once

#include <cmath>
#include <cstdint>

#include "optivol/core/hd.h"
#include "optivol/core/vec.h"

namespace optivol {

struct IndexMapView {
  const float* value = nullptr;  // count ascending values
  const float* n = nullptr;      // the index at each
  int32_t count = 0;

  // n(f), clamped to the end values outside the points.
  OPTIVOL_HD OPTIVOL_INLINE float operator()(float f) const {
    float dn;
    return eval(f, dn);
  }
  // n(f) and its slope dn/df (0 outside the points and for a single point).
  OPTIVOL_HD inline float eval(float f, float& dn) const {
    dn = 0.0f;
    if (count <= 1 || !(f > value[0])) return n[0];
    if (f >= value[count - 1]) return n[count - 1];
    int32_t lo = 0, hi = count - 1;  // value[lo] < f < value[hi] after the search
    while (hi - lo > 1) {
      const int32_t mid = (lo + hi) / 2;
      if (value[mid] <= f)
        lo = mid;
      else
        hi = mid;
    }
    const float w = value[hi] - value[lo];
    if (!(w > 0.0f)) return n[hi];  // a step: the value above it
    dn = (n[hi] - n[lo]) / w;
    return n[lo] + (f - value[lo]) * dn;
  }
};

OPTIVOL_HD OPTIVOL_INLINE Vec3 reflect_dir(Vec3 d, Vec3 nrm) { return d - nrm * (2.0f * dot(d, nrm)); }

// Snell's law: the unit direction d crosses an interface of unit normal nrm
// facing the incoming side (dot(d, nrm) < 0) from index eta_i into eta_t.
// Writes the refracted unit direction and returns true; false on total
// internal reflection (eta_i sin(theta_i) > eta_t).
OPTIVOL_HD inline bool refract_dir(Vec3 d, Vec3 nrm, float eta_i, float eta_t, Vec3& out) {
  const float eta = eta_i / eta_t;
  const float cos_i = -dot(d, nrm);
  const float sin2_t = eta * eta * (1.0f - cos_i * cos_i);
  if (sin2_t >= 1.0f) return false;
  const float cos_t = std::sqrt(1.0f - sin2_t);
  out = normalize(d * eta + nrm * (eta * cos_i - cos_t));
  return true;
}

// Fresnel reflectance of unpolarized light at a dielectric interface, for the
// incidence cosine cos_i (> 0) from eta_i into eta_t: (R_s + R_p) / 2, with
//   r_s = (eta_i cos_i - eta_t cos_t) / (eta_i cos_i + eta_t cos_t),
//   r_p = (eta_t cos_i - eta_i cos_t) / (eta_t cos_i + eta_i cos_t).
// 1 on total internal reflection; the transmitted fraction is 1 - R.
OPTIVOL_HD inline float fresnel_dielectric(float cos_i, float eta_i, float eta_t) {
  cos_i = cos_i < 0.0f ? 0.0f : (cos_i > 1.0f ? 1.0f : cos_i);
  const float sin_t = eta_i / eta_t * std::sqrt(1.0f - cos_i * cos_i);
  if (sin_t >= 1.0f) return 1.0f;
  const float cos_t = std::sqrt(1.0f - sin_t * sin_t);
  const float rs = (eta_i * cos_i - eta_t * cos_t) / (eta_i * cos_i + eta_t * cos_t);
  const float rp = (eta_t * cos_i - eta_i * cos_t) / (eta_t * cos_i + eta_i * cos_t);
  return 0.5f * (rs * rs + rp * rp);
}

// A path of direction d and weight w meeting an interface with gradient g
// (either orientation; the normal is turned to face the path) from index n1
// into n2: branch(dir, weight, crossed, split) for each path that goes on.
// Under total internal reflection all of it is reflected; otherwise, with
// `split` (Whitted, while the splits last) the reflected and refracted paths
// take R and 1 - R (Fresnel), else the likelier one takes all. Without a
// normal the path goes straight on (crossed).
template <class Branch>
OPTIVOL_HD inline void interface_split(Vec3 d, Vec3 g, float n1, float n2, float w, bool split, Branch&& branch) {
  const float gl = length(g);
  if (!(gl > 0.0f)) {
    branch(d, w, true, false);
    return;
  }
  Vec3 nrm = g / gl;
  if (dot(nrm, d) > 0.0f) nrm = -nrm;
  const float R = fresnel_dielectric(-dot(d, nrm), n1, n2);
  const Vec3 dr = reflect_dir(d, nrm);
  Vec3 dt;
  if (!refract_dir(d, nrm, n1, n2, dt)) {
    branch(dr, w, false, false);
  } else if (split) {
    branch(dr, w * R, false, true);
    branch(dt, w * (1.0f - R), true, true);
  } else if (R > 0.5f) {
    branch(dr, w, false, false);
  } else {
    branch(dt, w, true, false);
  }
}

// One leapfrog step of the ray equation in sigma (see the top): half a drift,
// a kick by grad(n^2/2) = n grad n at the midpoint, half a drift. `field(x,
// n, grad_n)` writes n and grad n at x. The arc length covered is about
// h |v| = h n.
template <class Field>
OPTIVOL_HD OPTIVOL_INLINE void ray_equation_step(Vec3& x, Vec3& v, float h, Field&& field) {
  const Vec3 xm = x + v * (0.5f * h);
  float n;
  Vec3 gn;
  field(xm, n, gn);
  v = v + gn * (h * n);
  x = xm + v * (0.5f * h);
}

}  // namespace optivol

// Free-flight tracking against a medium's majorants (survey §4; Woodcock
// delta tracking, Novák et al. 2014 ratio tracking, in pbrt-v4's null-
// scattering formulation of Miller et al. 2019). Works on any medium with
// for_each_majorant / at / Hint (medium/grid_medium.h, medium/mesh_medium.h).
//
// Majorants are grey (the maximum over channels), so the majorant
// transmittance T_maj and the pdf of a tentative collision, sigma_maj T_maj,
// are the same in every channel: their ratios, which pbrt-v4 carries, are 1
// or 1 / sigma_maj and are folded in below.
#pragma once

#include <cmath>

#include "optivol/core/ray.h"
#include "optivol/core/sampler.h"
#include "optivol/spectrum/spectrum.h"

namespace optivol {

// The tentative collisions of a Poisson process of rate sigma_maj along
// [0, tmax] of the ray: fn(segment, t, properties) -> bool (false stops).
// Memorylessness lets a draw past a majorant interval's end restart at the
// next interval with its own rate. Returns true when the ray passed tmax (or
// left the medium) without being stopped.
template <class Medium, class Fn>
OPTIVOL_HD bool sample_collisions(const Medium& m, const Ray& ray, float tmax, typename Medium::Hint h, Sampler& s,
                                  Fn&& fn) {
  bool stopped = false;
  m.for_each_majorant(ray, tmax, h, [&](const typename Medium::Segment& seg) {
    if (!(seg.sigma_maj > 0.0f)) return true;
    const float inv = 1.0f / seg.sigma_maj;
    float t = seg.t0;
    for (;;) {
      // 1 - u in (0, 1]. (math/exp.h's inlined log_pos measured 20 % slower
      // per path here than libm's logf.)
      t -= std::log(1.0f - s.next()) * inv;
      if (!(t < seg.t1)) return true;
      if (!fn(seg, t, m.at(seg, t))) {
        stopped = true;
        return false;
      }
    }
  });
  return !stopped;
}

// Russian roulette on a small transmittance estimate T (its value is
// T * scale): below 0.05 it ends with probability 3/4 (T = 0) and survivors
// are reweighted by 4, so the estimate stays unbiased. Returns whether T is
// still non-zero.
OPTIVOL_HD inline bool roulette_small(RgbSpectrum& T, float scale, Sampler& s) {
  if ((T * scale).max_component() < 0.05f) {
    if (s.next() < 0.75f)
      T = RgbSpectrum(0.0f);
    else
      T *= 4.0f;
  }
  return !T.is_zero();
}

// Transmittance between the ray's origin and tmax by ratio tracking, with the
// path-space ratios r_u (of the unidirectional strategy that would have
// delta-tracked the same segment) that multiple importance sampling needs.
struct TransmittanceEstimate {
  RgbSpectrum T{1.0f}, r_u{1.0f};
};

template <class Medium>
OPTIVOL_HD TransmittanceEstimate ratio_tracking(const Medium& m, const Ray& ray, float tmax, typename Medium::Hint h,
                                                Sampler& s) {
  TransmittanceEstimate e;
  sample_collisions(m, ray, tmax, h, s, [&](const typename Medium::Segment& seg, float, const auto& p) {
    const RgbSpectrum sigma_n = clamp_zero(RgbSpectrum(seg.sigma_maj) - p.sigma_t);
    const float inv = 1.0f / seg.sigma_maj;
    e.T *= sigma_n * inv;
    e.r_u *= sigma_n * inv;
    return roulette_small(e.T, 1.0f, s);
  });
  return e;
}

// Transmittance by residual ratio tracking (Novák et al. 2014): on each
// majorant interval a control extinction sigma_c <= sigma_t (the interval's
// minorant, Segment::sigma_min) is integrated exactly, e^{-sigma_c len}, and
// only the residual sigma_t - sigma_c is ratio-tracked, with tentative
// collisions at rate mu = sigma_maj - sigma_c and weights
// 1 - (sigma_t - sigma_c) / mu = (sigma_maj - sigma_t) / mu. Unbiased for
// any control (a rounding below sigma_c gives a weight above 1); it takes
// fewer collisions than ratio tracking by the factor mu / sigma_maj and none
// at all where sigma_maj = sigma_c, with less variance. Without a control
// (sigma_min = 0) it is ratio tracking. The estimate alone, for lights
// reached by next-event estimation only (delta lights: no MIS weights).
template <class Medium>
OPTIVOL_HD RgbSpectrum residual_ratio_tracking(const Medium& m, const Ray& ray, float tmax, typename Medium::Hint h,
                                               Sampler& s) {
  RgbSpectrum T(1.0f);
  float control = 0, Tc = 1;  // sum of sigma_c len, and e^{-control}
  m.for_each_majorant(ray, tmax, h, [&](const typename Medium::Segment& seg) {
    const float c = seg.sigma_min > 0.0f ? seg.sigma_min : 0.0f;
    if (c > 0.0f) {
      control += c * (seg.t1 - seg.t0);
      if (control > 30.0f) {  // e^{-30}: nothing gets through
        T = RgbSpectrum(0.0f);
        return false;
      }
      Tc = std::exp(-control);
    }
    const float mu = seg.sigma_maj - c;
    if (!(mu > 0.0f)) return true;  // sigma_t = sigma_c on the whole interval
    const float inv = 1.0f / mu;
    float t = seg.t0;
    for (;;) {
      t -= std::log(1.0f - s.next()) * inv;
      if (!(t < seg.t1)) return true;
      T *= clamp_zero(RgbSpectrum(seg.sigma_maj) - m.at(seg, t).sigma_t) * inv;
      if (!roulette_small(T, Tc, s)) return false;
    }
  });
  return T * Tc;
}

// The transmittance from the ray's origin to tmax by a deterministic march:
// the optical depth summed by the midpoint rule over equal steps of at most
// dt inside each majorant interval; intervals of majorant 0 are skipped
// (sigma_t is exactly 0 there). Local shading's shadows (--shadows, survey
// §4.2), whose images are deterministic: its error is O(dt^2) for a smooth
// sigma_t and 0 for a constant one. Stops once the depth passes 30 in every
// channel (T < 1e-13).
template <class Medium>
OPTIVOL_HD RgbSpectrum march_transmittance(const Medium& m, const Ray& ray, float tmax, typename Medium::Hint h,
                                           float dt) {
  RgbSpectrum depth(0.0f);
  m.for_each_majorant(ray, tmax, h, [&](const typename Medium::Segment& seg) {
    if (!(seg.sigma_maj > 0.0f)) return true;
    const float len = seg.t1 - seg.t0;
    const float steps = std::ceil(len / dt);
    const int32_t n = steps > 1.0f ? int32_t(steps) : 1;
    const float ds = len / float(n);
    for (int32_t i = 0; i < n; ++i) depth += m.at(seg, seg.t0 + (float(i) + 0.5f) * ds).sigma_t * ds;
    return depth.min_component() < 30.0f;
  });
  return exp(depth * -1.0f);
}

}  // namespace optivol

// The scattering estimators (survey §4, eq. 5–6): the unbiased path tracer
// that every §4 approximation is measured against, and shadowed single
// scattering, written once over any medium (medium/grid_medium.h,
// medium/mesh_medium.h) and the RGB Spectrum.
//
// Conventions (physical units, as pbrt and Mitsuba): sigma_t = tau,
// sigma_s = a tau with the TF colour a as the single-scattering albedo, the
// source sigma_t Le of the emission TF; a directional light delivers
// irradiance E on a plane normal to it, a point light has intensity I (W/sr)
// with 1/r^2 fall-off, the environment (a map or the constant background) is
// radiance, seen by escaping rays and lighting the medium.
#pragma once

#include <cmath>

#include "optivol/core/sampler.h"
#include "optivol/integrate/tracking.h"
#include "optivol/light/env_map.h"
#include "optivol/light/lights.h"
#include "optivol/modes.h"
#include "optivol/optics/optical_properties.h"
#include "optivol/optics/phase_function.h"

namespace optivol {

// How the path tracer gathers light at a scattering event: next-event
// estimation to every light and phase-function sampling combined by MIS
// (balance heuristic), NEE only (escaping scattered rays add nothing), or
// phase sampling only (delta lights then contribute nothing: they can only
// be reached by NEE).
// LightSampling: optivol/modes.h (a RenderOptions mode).

struct ScatteringSetup {
  Phase phase;
  // Delta lights: Directional (v: travel direction, intensity: irradiance E)
  // or Point (v: position, intensity: I in W/sr).
  const Light* lights = nullptr;
  int32_t nlights = 0;  // at most kMaxLights (a LightSet)
  EnvMapView env;
  int32_t max_depth = 64;
  LightSampling sampling = LightSampling::Mis;
};

// One unit direction and distance to a delta light from p, and the
// irradiance it delivers there before attenuation.
OPTIVOL_HD inline void delta_light(const Light& l, Vec3 p, Vec3& w, float& dist, RgbSpectrum& E) {
  if (l.kind == LightKind::Point) {
    const Vec3 d = l.v - p;
    const float r2 = dot(d, d);
    dist = std::sqrt(r2);
    w = dist > 0.0f ? d / dist : Vec3(0, 0, 1);
    E = to_spectrum(l.intensity) * (r2 > 0.0f ? 1.0f / r2 : 0.0f);
  } else {
    w = -l.v;
    dist = 3.0e38f;
    E = to_spectrum(l.intensity);
  }
}

// Next-event estimation takes one light per event, chosen with probability
// proportional to its weight there: a delta light's irradiance at p (the
// channels' average), the environment's mean radiance (EnvMapView::mean;
// for a phase function, which integrates to 1, both are what the light
// scatters before attenuation). One shadow ray per event instead of one per
// light (Cycles, pbrt-v4's light samplers); the contribution is divided by
// the choice's probability, and the environment's MIS weights carry it on
// both sides (light sampling and an escaping phase-sampled ray), so the
// estimator stays unbiased. Weights all zero: the lights uniformly.
struct LightChoice {
  int32_t index = -1;  // 0..nlights-1 a delta light, nlights the environment, -1 none
  float prob = 0;      // the probability of that choice
  float p_env = 0;     // the probability the environment would have been chosen at this point
};
OPTIVOL_HD inline float light_weight(const ScatteringSetup& su, int32_t i, Vec3 p) {
  if (i == su.nlights) return su.env.mean;
  Vec3 w;
  float dist;
  RgbSpectrum E;
  delta_light(su.lights[i], p, w, dist, E);
  return E.average();
}
OPTIVOL_HD inline LightChoice choose_light(const ScatteringSetup& su, Vec3 p, float u) {
  LightChoice c;
  const int32_t n = su.nlights + (su.env.is_black() ? 0 : 1);
  if (n == 0) return c;
  float weight[kMaxLights + 1], total = 0;
  for (int32_t i = 0; i < n; ++i) total += weight[i] = light_weight(su, i, p);
  const bool uniform = !(total > 0.0f);
  float acc = 0, last_prob = 0;
  int32_t last = -1;  // the last light of positive probability: u past the rounded sum takes it
  for (int32_t i = 0; i < n; ++i) {
    const float wi = uniform ? 1.0f / float(n) : weight[i] / total;
    if (i == su.nlights) c.p_env = wi;
    if (!(wi > 0.0f)) continue;
    if (c.index < 0 && u < acc + wi) {
      c.index = i;
      c.prob = wi;
    }
    acc += wi;
    last = i;
    last_prob = wi;
  }
  if (c.index < 0) {
    c.index = last;
    c.prob = last_prob;
  }
  return c;
}

template <class Medium>
struct PathEstimator {
  const Medium* medium = nullptr;
  ScatteringSetup su;
  using Hint = typename Medium::Hint;

  // Light arriving at p (in tet/cell `h`) and scattered toward -d, for a path
  // of throughput beta and unidirectional ratio r_p (pbrt-v4's SampleLd).
  // `c` the light chosen at p (choose_light).
  OPTIVOL_HD RgbSpectrum sample_ld(Vec3 p, Hint h, Vec3 d, const RgbSpectrum& beta, const RgbSpectrum& r_p,
                                   const LightChoice& c, Sampler& s) const {
    RgbSpectrum Ld(0.0f);
    if (c.index < 0) return Ld;
    if (c.index < su.nlights) {
      Vec3 w;
      float dist;
      RgbSpectrum E;
      delta_light(su.lights[c.index], p, w, dist, E);
      if (E.is_zero()) return Ld;
      const float f = eval(su.phase, dot(d, w));
      // Delta lights are reached by NEE only: no MIS (r_l = r_p), so T needs
      // no path-space ratios and residual ratio tracking estimates it.
      const RgbSpectrum T = residual_ratio_tracking(*medium, Ray{p, w}, dist, h, s);
      return beta * T * E * (f / (r_p.average() * c.prob));
    }
    {
      float pdf_l;
      const Vec3 w = su.env.sample(s.next(), s.next(), s.next(), s.next(), pdf_l);
      const RgbSpectrum Le = su.env.Le(w);
      if (pdf_l > 0.0f && !Le.is_zero()) {
        const float f = eval(su.phase, dot(d, w));
        const TransmittanceEstimate tr = ratio_tracking(*medium, Ray{p, w}, 3.0e38f, h, s);
        const RgbSpectrum r_l = r_p * (pdf_l * c.prob);
        if (su.sampling == LightSampling::Nee)
          Ld += beta * tr.T * Le * (f / r_l.average());
        else
          Ld += beta * tr.T * Le * (f / (r_l + r_p * tr.r_u * f).average());
      }
    }
    return Ld;
  }

  // Radiance along `ray` (from the camera; h: the cell holding its origin).
  // pbrt-v4's VolPathIntegrator without surfaces: delta tracking for free
  // flights, NEE and phase sampling combined by MIS, Russian roulette.
  OPTIVOL_HD RgbSpectrum operator()(Ray ray, Hint h, Sampler& s) const {
    RgbSpectrum L(0.0f), beta(1.0f), r_u(1.0f), r_l(1.0f);
    // The hero channel drives the sampling decisions; the others are weighted
    // through the ratios r_u, r_l (spectral MIS: the one-sample balance
    // heuristic over which channel was hero, each chosen with probability
    // 1/3). Grey media never change the ratios.
    int hero = int(s.next() * 3.0f);
    hero = hero > 2 ? 2 : hero;
    int32_t depth = 0;
    float p_env = 0;  // the environment's choice probability at the last scattering event
    for (;;) {
      bool scattered = false, terminated = false;
      Ray next{};
      Hint next_h{};
      sample_collisions(*medium, ray, 3.0e38f, h, s,
                        [&](const typename Medium::Segment& seg, float t, const OpticalProperties<RgbSpectrum>& p) {
                          const float maj = seg.sigma_maj, inv = 1.0f / maj;
                          const RgbSpectrum sigma_s = p.sigma_t * p.albedo;
                          // Emission sigma_t Le at every tentative collision
                          // (pdf sigma_maj T_maj, so the weight is 1 / sigma_maj).
                          if (depth < su.max_depth && !p.emission.is_zero())
                            L += beta * p.sigma_t * p.emission * (inv / r_u.average());
                          // A real collision (probability sigma_t / sigma_maj in
                          // the hero channel) always scatters, absorption taken as
                          // the weight sigma_s / sigma_t (Cycles does the same):
                          // no path ends at an absorption, Russian roulette ends
                          // them. The pdf ratio of the other channels is
                          // sigma_t / sigma_t[hero].
                          const float u = s.next();
                          if (u < p.sigma_t[hero] * inv) {
                            if (depth++ >= su.max_depth) {
                              terminated = true;
                              return false;
                            }
                            const float pt = p.sigma_t[hero];
                            beta *= sigma_s * (1.0f / pt);
                            r_u *= p.sigma_t * (1.0f / pt);
                            if (beta.is_zero() || r_u.is_zero()) {
                              terminated = true;
                              return false;
                            }
                            const Vec3 x = ray.at(t);
                            const Hint hx = medium->hint(seg, t);
                            if (su.sampling != LightSampling::Phase) {
                              const LightChoice lc = choose_light(su, x, s.next());
                              p_env = lc.p_env;
                              L += sample_ld(x, hx, ray.d, beta, r_u, lc, s);
                            }
                            // Phase sampling: f / pdf = 1 (exact sampling).
                            const float u1 = s.next(), u2 = s.next(), u3 = s.next();
                            const Vec3 w = sample_phase(su.phase, ray.d, u1, u2, u3, s);
                            const float pdf = eval(su.phase, dot(ray.d, w));
                            r_l = r_u * (1.0f / pdf);
                            next = Ray{x, w};
                            next_h = hx;
                            scattered = true;
                            return false;
                          }
                          // Null collision.
                          const RgbSpectrum sigma_n = clamp_zero(RgbSpectrum(maj) - p.sigma_t);
                          const float pn = sigma_n[hero];
                          if (!(pn > 0.0f)) {
                            terminated = true;
                            return false;
                          }
                          beta *= sigma_n * (1.0f / pn);
                          r_u *= sigma_n * (1.0f / pn);
                          r_l *= maj / pn;
                          return !beta.is_zero() && !r_u.is_zero();
                        });
      if (terminated) return L;
      if (scattered) {
        ray = next;
        h = next_h;
        // Russian roulette on the throughput (pbrt-v4): unbiased, survivors reweighted.
        const RgbSpectrum rr = beta * (1.0f / r_u.average());
        const float m = rr.max_component();
        if (m < 1.0f && depth > 1) {
          const float q = 1.0f - m > 0.0f ? 1.0f - m : 0.0f;
          if (s.next() < q) return L;
          beta *= 1.0f / (1.0f - q);
        }
        continue;
      }
      // Escaped: the environment's radiance.
      const RgbSpectrum Le = su.env.Le(ray.d);
      if (!Le.is_zero()) {
        if (depth == 0 || su.sampling == LightSampling::Phase) {
          L += beta * Le * (1.0f / r_u.average());
        } else if (su.sampling == LightSampling::Mis) {
          r_l *= su.env.pdf(ray.d) * p_env;
          L += beta * Le * (1.0f / (r_u + r_l).average());
        }
      }
      return L;
    }
  }
};

// Shadowed single scattering (survey §4.2):
//   L = int T(s) [sigma_s(s) sum_l p(w, w_l) E_l T_l(s) + sigma_t Le] ds + T(D) L_env(w),
// with the environment as one more light (importance-sampled). The viewing
// integral is estimated at the tentative collisions of the majorant process,
// each weighted by the ratio-tracking estimate of T up to it (unbiased: by
// Campbell's theorem the expected sum over the Poisson points is the
// integral, and the product over earlier points has expectation T), so no
// path is absorbed halfway; T_l is a ratio-tracking estimate toward each light.
// Equals the path tracer at max_depth 1.
template <class Medium>
struct SingleScatterEstimator {
  const Medium* medium = nullptr;
  ScatteringSetup su;
  using Hint = typename Medium::Hint;

  OPTIVOL_HD RgbSpectrum operator()(Ray ray, Hint h, Sampler& s) const {
    RgbSpectrum L(0.0f), Tw(1.0f);
    PathEstimator<Medium> light{medium, su};
    light.su.sampling = LightSampling::Nee;
    sample_collisions(*medium, ray, 3.0e38f, h, s,
                      [&](const typename Medium::Segment& seg, float t, const OpticalProperties<RgbSpectrum>& p) {
                        const float inv = 1.0f / seg.sigma_maj;
                        RgbSpectrum S = p.sigma_t * p.emission;
                        const RgbSpectrum sigma_s = p.sigma_t * p.albedo;
                        if (!sigma_s.is_zero()) {
                          const Vec3 x = ray.at(t);
                          S += light.sample_ld(x, medium->hint(seg, t), ray.d, sigma_s, RgbSpectrum(1.0f),
                                               choose_light(su, x, s.next()), s);
                        }
                        L += Tw * S * inv;
                        Tw *= clamp_zero(RgbSpectrum(seg.sigma_maj) - p.sigma_t) * inv;
                        return roulette_small(Tw, 1.0f, s);
                      });
    return L + Tw * su.env.Le(ray.d);
  }
};

}  // namespace optivol

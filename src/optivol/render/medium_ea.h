// Emission-absorption over a medium (DESIGN.md §2, Medium): survey eq. 2
// along a ray through any medium's majorant intervals (medium/grid_medium.h,
// medium/mesh_medium.h), so placement (a full index-to-world affine) and
// the medium kind stay the medium's business. Empty intervals (majorant 0:
// tau and the particle source tau c are 0 there) are skipped; the others are
// cut into n = ceil(length / dt) equal substeps, each integrated exactly at
// its midpoint's properties (survey §2.3, Iteration B on a midpoint sample:
// second order), per channel (sigma_t may differ per channel). The source is
// the particle colour c (the TF colour, the medium's albedo) times tau; early
// termination when every channel's T is below the threshold; alpha is
// 1 - the mean T.
#pragma once

#include <cfloat>
#include <cmath>

#include "optivol/backend/cpu/tiles.h"
#include "optivol/core/sampler.h"
#include "optivol/integrate/segment.h"
#include "optivol/render/emission_absorption.h"

namespace optivol {

template <class Medium>
struct MediumEaEstimator {
  const Medium* medium;
  float dt;
  float ert_threshold;
  Rgb background;
  using Tally = SampleCount;

  RayRadiance operator()(const Ray& ray, Sampler&) const {
    ChannelAccum acc;
    RayRadiance out;
    medium->for_each_majorant(ray, FLT_MAX, medium->camera_hint(), [&](const typename Medium::Segment& seg) {
      if (!(seg.sigma_maj > 0.0f)) return true;
      const float len = seg.t1 - seg.t0;
      const float steps = std::ceil(len / dt);
      const int32_t n = steps > 1.0f ? int32_t(steps) : 1;
      const float ds = len / float(n);
      for (int32_t i = 0; i < n; ++i) {
        const auto o = medium->at(seg, seg.t0 + (float(i) + 0.5f) * ds);
        ++out.samples;
        Rgb E, Ts;
        for (int c = 0; c < 3; ++c) {
          const Attenuation<float> a = attenuation(o.sigma_t[c], ds);
          E[c] = o.albedo[c] * o.sigma_t[c] * a.one_minus_T_over_tau;  // c (1 - e^{-tau ds})
          Ts[c] = a.T;
        }
        acc.behind(E, Ts);
        if (acc.terminated(ert_threshold)) return false;
      }
      return true;
    });
    acc.finish(out, background, true);
    return out;
  }
  static void tally(SampleCount& t, const RayRadiance& r) { t.samples += r.samples; }
};

}  // namespace optivol

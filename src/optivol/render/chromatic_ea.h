// Emission-absorption with per-channel extinction (survey eq. 1-2 per
// colour channel; issue 12's per-channel tau): a TF of [v, r, g, b, tau_r,
// tau_g, tau_b] points gives channel c the source tau_c c_c and the
// transmittance T_c = exp(-∫ tau_c). The march is the grey one (its
// macrocells skip where the channels' maximum, the TF's grey tau, is zero);
// at each segment the scheme runs once per channel on that channel's tau and
// source at the segment's ends, from the scalar there. Early ray termination
// waits for every channel: it stops when the largest T_c is below the
// threshold. The pixel's alpha is 1 - the mean of the channels' T (the
// background is composited per channel inside, so the colour is exact).
// Grey TFs never come here: they keep the packet kernel.
#pragma once

#include <cmath>

#include "optivol/field/grid.h"
#include "optivol/integrate/segment.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render/emission_absorption.h"
#include "optivol/traverse/grid_march.h"

namespace optivol {

template <class Base>
struct ChromaticClassifier {
  static constexpr Interpolation interpolation = Base::interpolation;
  Base base;                        // the scalar at the samples (and the grey optics, unused)
  TransferFunctionView extinction;  // tau per channel in its colour
  static constexpr bool chromatic = true;
  // The march needs the scalar only (the channels come from the tables).
  struct ScalarOnly {
    const Base* b;
    OPTIVOL_HD OPTIVOL_INLINE void eval(Vec3 u, float& f, Optical&) const {
      f = b->grid.template sample<interpolation>(u);
    }
  };

  template <class Scheme, class Job>
  OPTIVOL_HD OPTIVOL_INLINE RayRadiance trace_ea(const Job& job, const Ray& ray, float jitter) const {
    const EmissionAbsorptionSetup& s = job.ea;
    const Scheme scheme = scheme_of<Scheme>(s);
    ChannelAccum a;
    if (!s.front_to_back) a.L = s.background;
    RayRadiance out;
    const float thr = s.front_to_back ? s.ert_threshold : 0.0f;
    // Each sample's channels are looked up once: a segment's back end is the
    // next one's front.
    float f_last = NAN;
    Rgb tau_last, C_last;
    auto channels = [&](float f, Rgb& tau, Rgb& C) {
      if (f == f_last) {
        tau = tau_last;
        C = C_last;
        return;
      }
      tau = extinction.color(f);
      C = base.tf.color(f) * tau;
      f_last = f;
      tau_last = tau;
      C_last = C;
    };
    auto visit = [&](const Segment& seg) {
      Rgb tf, tb, cf, cb;
      channels(seg.f_front, tf, cf);
      channels(seg.f_back, tb, cb);
      Rgb E, Ts;
      for (int c = 0; c < 3; ++c) {
        Rgb3<float> e;
        scheme.lanes(seg.ds, tf[c], Rgb3<float>{cf[c], 0.0f, 0.0f}, tb[c], Rgb3<float>{cb[c], 0.0f, 0.0f}, e, Ts[c]);
        E[c] = e.r;
      }
      if (s.front_to_back) {
        a.behind(E, Ts);
        return !a.terminated(thr);
      }
      a.in_front(E, Ts);
      return true;
    };
    const ScalarOnly scalar{&base};
    if (s.front_to_back)
      out.samples = job.lattice.template for_each_segment<true>(scalar, ray, jitter, s.march, visit);
    else
      out.samples = job.lattice.template for_each_segment<false>(scalar, ray, jitter, s.march, visit);
    a.finish(out, s.background, s.front_to_back);
    return out;
  }
};

}  // namespace optivol

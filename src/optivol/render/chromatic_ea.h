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

  template <class Scheme, class Job, class ToVoxel>
  OPTIVOL_HD OPTIVOL_INLINE RayRadiance trace_ea(const Job& job, ToVoxel to_voxel, const Ray& ray, float jitter) const {
    const EmissionAbsorptionSetup& s = job.ea;
    Rgb L, T(1.0f, 1.0f, 1.0f);
    if (!s.front_to_back) L = s.background;
    RayRadiance out;
    const float thr = s.front_to_back ? s.ert_threshold : 0.0f;
    auto visit = [&](const Segment& seg) {
      const Rgb tf = extinction.color(seg.f_front), tb = extinction.color(seg.f_back);
      const Rgb cf = base.tf.color(seg.f_front) * tf, cb = base.tf.color(seg.f_back) * tb;
      const float tau_f[3] = {tf.x, tf.y, tf.z}, tau_b[3] = {tb.x, tb.y, tb.z};
      const float C_f[3] = {cf.x, cf.y, cf.z}, C_b[3] = {cb.x, cb.y, cb.z};
      float E[3], Ts[3];
      for (int c = 0; c < 3; ++c) {
        Rgb3<float> e;
        Scheme::lanes(seg.ds, tau_f[c], Rgb3<float>{C_f[c], 0.0f, 0.0f}, tau_b[c], Rgb3<float>{C_b[c], 0.0f, 0.0f}, e,
                      Ts[c]);
        E[c] = e.r;
      }
      const Rgb Eseg(E[0], E[1], E[2]), Tseg(Ts[0], Ts[1], Ts[2]);
      if (s.front_to_back) {
        L += Eseg * T;  // survey eq. 2 per channel, front to back
        T = T * Tseg;
        return !(T.x < thr && T.y < thr && T.z < thr);  // every channel terminated
      }
      L = Eseg + L * Tseg;  // back to front
      T = T * Tseg;
      return true;
    };
    if (s.front_to_back)
      out.samples = march_grid<true>(base, job.macrocells, job.box, to_voxel, ray, jitter, s.march, visit);
    else
      out.samples = march_grid<false>(base, job.macrocells, job.box, to_voxel, ray, jitter, s.march, visit);
    out.L = s.front_to_back ? L + s.background * T : L;  // + T(D) B per channel
    out.T = (T.x + T.y + T.z) * (1.0f / 3.0f);
    return out;
  }
};

}  // namespace optivol

#pragma once

#include "optivol/integrate/segment.h"

namespace optivol {

// survey §2.2, eq. 4: exp(-tau Delta s) ~ 1 - tau Delta s, as texture-slicing
// hardware composites: alpha = min(tau Delta s, 1), E = c alpha, T = 1 - alpha.
// Sampled at the front end like Iteration A; clamped so T stays in [0, 1].
struct Taylor : SegmentScheme<Taylor> {
  static constexpr const char* name = "taylor";
  template <class F>
  OPTIVOL_HD static OPTIVOL_INLINE void lanes(F ds, F tau_f, const Rgb3<F>& C_f, F, const Rgb3<F>&, Rgb3<F>& E, F& T) {
    using L = Lanes<F>;
    const F x = tau_f * ds;
    const typename L::M opaque = x >= L::splat(1.0f);
    // c alpha = (C/tau)(tau ds) = C ds while alpha < 1; alpha clamped to 1 gives E = c = C/tau.
    const F w = L::select(opaque, L::splat(1.0f) / L::select(opaque, tau_f, L::splat(1.0f)), ds);
    E = {C_f.r * w, C_f.g * w, C_f.b * w};
    T = L::select(opaque, L::splat(0.0f), L::splat(1.0f) - x);
  }
};

}  // namespace optivol

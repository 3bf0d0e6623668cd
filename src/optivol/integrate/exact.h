#pragma once

#include "optivol/integrate/segment.h"

namespace optivol {

// survey §2.3, Iteration B: optical properties constant on the segment,
// integrated exactly: F = exp(-tau Delta s), E += T c (1 - F), T *= F.
// The constant is the segment mean of tau and of C = tau c, so the optical
// depth is exact for tau linear along the segment and the scheme is exact for
// piecewise-constant media. With premultiplied C, c (1 - F) = C (1 - F)/tau.
struct Exact : SegmentScheme<Exact> {
  static constexpr const char* name = "exact";
  // On lanes: front/back tau and C, segment length ds -> E and T.
  template <class F>
  OPTIVOL_HD static OPTIVOL_INLINE void lanes(F ds, F tau_f, const Rgb3<F>& C_f, F tau_b, const Rgb3<F>& C_b,
                                              Rgb3<F>& E, F& T) {
    using L = Lanes<F>;
    const F half = L::splat(0.5f);
    const Attenuation<F> a = attenuation((tau_f + tau_b) * half, ds);
    const F w = a.one_minus_T_over_tau * half;
    E = {(C_f.r + C_b.r) * w, (C_f.g + C_b.g) * w, (C_f.b + C_b.b) * w};
    T = a.T;
  }
};

}  // namespace optivol

#pragma once

#include "optivol/integrate/segment.h"

namespace optivol {

// survey §2.2, Iteration A: the Riemann sum with the sample at the segment's
// left (front) end: E += T tau c Delta s, T *= exp(-tau Delta s).
// First order in Delta s.
struct Riemann : SegmentScheme<Riemann> {
  static constexpr const char* name = "riemann";
  template <class F>
  OPTIVOL_HD static OPTIVOL_INLINE void lanes(F ds, F tau_f, const Rgb3<F>& C_f, F, const Rgb3<F>&, Rgb3<F>& E, F& T) {
    E = {C_f.r * ds, C_f.g * ds, C_f.b * ds};
    T = exp_neg(tau_f * ds);
  }
};

}  // namespace optivol

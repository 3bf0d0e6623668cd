#pragma once

#include <cmath>

#include "optivol/integrate/segment.h"

namespace optivol {

// survey §2.2, Iteration A: the Riemann sum with the sample at the segment's
// left (front) end: E += T tau c Delta s, T *= exp(-tau Delta s).
// First order in Delta s.
struct Riemann {
  static constexpr const char* name = "riemann";
  OPTIVOL_HD static OPTIVOL_INLINE SegmentResult integrate(const Segment& s) {
    const float tau = s.front.tau;
    return {s.front.C * s.ds, exp_neg(tau * s.ds)};
  }
};

}  // namespace optivol

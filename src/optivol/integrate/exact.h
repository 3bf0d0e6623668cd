#pragma once

#include <cmath>

#include "optivol/integrate/segment.h"

namespace optivol {

// survey §2.3, Iteration B: optical properties constant on the segment,
// integrated exactly: F = exp(-tau Delta s), E += T c (1 - F), T *= F.
// The constant is the segment mean of tau and of C = tau c, so the optical
// depth is exact for tau linear along the segment and the scheme is exact for
// piecewise-constant media. With premultiplied C, c (1 - F) = C (1 - F)/tau.
struct Exact {
  static constexpr const char* name = "exact";
  OPTIVOL_HD static OPTIVOL_INLINE SegmentResult integrate(const Segment& s) {
    const float tau = 0.5f * (s.front.tau + s.back.tau);
    const Rgb C = (s.front.C + s.back.C) * 0.5f;
    const Attenuation a = attenuation(tau, s.ds);
    return {C * a.one_minus_F_over_tau, a.F};
  }
};

}  // namespace optivol

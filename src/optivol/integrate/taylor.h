#pragma once

#include "optivol/integrate/segment.h"

namespace optivol {

// survey §2.2, eq. 4: exp(-tau Delta s) ~ 1 - tau Delta s, as texture-slicing
// hardware composites: alpha = min(tau Delta s, 1), E = c alpha, T = 1 - alpha.
// Sampled at the front end like Iteration A; clamped so T stays in [0, 1].
struct Taylor {
  static constexpr const char* name = "taylor";
  OPTIVOL_HD static OPTIVOL_INLINE SegmentResult integrate(const Segment& s) {
    const float tau = s.front.tau;
    const float x = tau * s.ds;
    if (x < 1.0f) return {s.front.C * s.ds, 1.0f - x};  // c alpha = (C/tau)(tau ds)
    return {s.front.C / tau, 0.0f};                     // alpha clamped to 1: E = c
  }
};

}  // namespace optivol

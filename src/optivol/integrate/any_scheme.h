// The grid schemes as one value chosen at run time (survey §2.1–2.3):
// Riemann (Iteration A), exact (Iteration B) or Taylor (1 - tau ds), switched
// per segment on the frame's SchemeId. The grid kernels are instantiated for
// AnyScheme instead of once per scheme: the switch is one predictable branch
// per segment (or per packet of 16), and each case is the scheme's own
// `lanes` (docs/design.md, "One grid kernel for the three schemes"; every
// path takes the frame's scheme: Schemes.EveryGridPathIntegratesWithTheFramesScheme).
#pragma once

#include "optivol/integrate/exact.h"
#include "optivol/integrate/riemann.h"
#include "optivol/integrate/taylor.h"

namespace optivol {

struct AnyScheme {
  SchemeId id = SchemeId::Exact;
  template <class F>
  OPTIVOL_HD OPTIVOL_INLINE void lanes(F ds, F tau_f, const Rgb3<F>& C_f, F tau_b, const Rgb3<F>& C_b, Rgb3<F>& E,
                                       F& T) const {
    switch (id) {
      case SchemeId::Riemann: Riemann::lanes(ds, tau_f, C_f, tau_b, C_b, E, T); return;
      case SchemeId::Taylor: Taylor::lanes(ds, tau_f, C_f, tau_b, C_b, E, T); return;
      case SchemeId::Exact: break;
    }
    Exact::lanes(ds, tau_f, C_f, tau_b, C_b, E, T);
  }
  OPTIVOL_HD OPTIVOL_INLINE SegmentResult integrate(const Segment& s) const {
    switch (id) {
      case SchemeId::Riemann: return Riemann::integrate(s);
      case SchemeId::Taylor: return Taylor::integrate(s);
      case SchemeId::Exact: break;
    }
    return Exact::integrate(s);
  }
};

}  // namespace optivol

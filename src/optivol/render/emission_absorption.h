// The emission-absorption estimator (survey eq. 2/3): E = ∫ T tau c ds + T(D) B,
// evaluated with one segment scheme over the segments of a traversal.
#pragma once

#include <cstdint>
#include <type_traits>

#include "optivol/integrate/any_scheme.h"
#include "optivol/medium/grid_medium.h"
#include "optivol/render/composite.h"
#include "optivol/traverse/grid_march.h"

namespace optivol {

struct EmissionAbsorptionSetup {
  MarchSetup march;
  bool front_to_back = true;
  float ert_threshold = 1e-3f;  // stop when T < threshold (front to back only); 0 disables
  Rgb background;
  SchemeId scheme = SchemeId::Exact;  // the grid scheme, for kernels instantiated for AnyScheme
};

// The scheme a kernel instantiated for Scheme integrates with: AnyScheme
// takes the set-up's; a scheme type is its own (stateless).
template <class Scheme>
OPTIVOL_HD OPTIVOL_INLINE Scheme scheme_of(const EmissionAbsorptionSetup& s) {
  if constexpr (std::is_same_v<Scheme, AnyScheme>)
    return AnyScheme{s.scheme};
  else
    return Scheme{};
}

struct RayRadiance {
  Rgb L;        // radiance E reaching the eye
  float T = 1;  // T(D): transmittance of the whole ray (alpha = 1 - T)
  uint64_t samples = 0;
};

// Compositing with per-channel extinction: each channel its own T (survey
// eq. 2 per channel). Early termination when every channel's T is below the
// threshold; the pixel's alpha is 1 - the mean T.
struct ChannelAccum {
  Rgb L;
  Rgb T = Rgb(1.0f, 1.0f, 1.0f);
  OPTIVOL_HD void behind(const Rgb& E, const Rgb& Ts) {  // front to back
    L += E * T;
    T = T * Ts;
  }
  OPTIVOL_HD void in_front(const Rgb& E, const Rgb& Ts) {  // back to front
    L = E + L * Ts;
    T = T * Ts;
  }
  OPTIVOL_HD bool terminated(float threshold) const { return T.x < threshold && T.y < threshold && T.z < threshold; }
  // Front to back the background comes last, + T(D) B per channel (back to
  // front starts from it: L = B).
  OPTIVOL_HD void finish(RayRadiance& out, const Rgb& background, bool front_to_back) const {
    out.L = front_to_back ? L + background * T : L;
    out.T = (T.x + T.y + T.z) * (1.0f / 3.0f);
  }
};

// Over a medium's segments for the deterministic schemes: a grid's lattice
// (GridLattice) or a sparse grid's (medium/vdb_medium.h), whose
// for_each_segment<FrontToBack>(cls, ray, jitter, march, visit) yields them.
template <class Scheme, class Cls, class Lattice>
OPTIVOL_HD OPTIVOL_INLINE RayRadiance emission_absorption(const Cls& cls, const Lattice& medium, const Ray& ray,
                                                          float jitter, const EmissionAbsorptionSetup& s) {
  const Scheme scheme = scheme_of<Scheme>(s);
  Accum a;
  RayRadiance out;
  if (s.front_to_back) {
    const float thr = s.ert_threshold;
    out.samples = medium.template for_each_segment<true>(cls, ray, jitter, s.march, [&](const Segment& seg) {
      composite_behind(a, scheme.integrate(seg));
      return !(a.T < thr);  // early ray termination
    });
    out.L = a.L + s.background * a.T;  // survey eq. 2: + T(D) B
  } else {
    a.L = s.background;  // back to front starts from B; no early termination possible
    out.samples = medium.template for_each_segment<false>(cls, ray, jitter, s.march, [&](const Segment& seg) {
      composite_in_front(a, scheme.integrate(seg));
      return true;
    });
    out.L = a.L;
  }
  out.T = a.T;
  return out;
}

}  // namespace optivol

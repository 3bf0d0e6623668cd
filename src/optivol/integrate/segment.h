// The segment interface between traversals and integration schemes
// (DESIGN.md §1). A traversal cuts a ray into segments; each carries its
// length, the scalar and the optical properties at both ends. A scheme turns
// one segment into (E, T): the radiance it sends toward the eye, relative to
// its front, and its transmittance. Compositing (render/composite.h) combines
// the pairs; grid marching, tetrahedron walking and projected tetrahedra all
// feed the same schemes.
#pragma once

#include "optivol/math/exp.h"
#include "optivol/optics/optical.h"

namespace optivol {

struct Segment {
  float ds = 0;       // length in world units (the survey's Delta s)
  float f_front = 0;  // scalar at the end nearer the eye (for table schemes)
  float f_back = 0;
  Optical front;  // optical properties at the front end
  Optical back;   // and at the back end
};

struct SegmentResult {
  Rgb E;        // emitted radiance arriving at the segment's front
  float T = 1;  // transmittance across the segment
};

enum class SchemeId { Riemann, Exact, Taylor };

// Per segment: F = exp(-tau ds) and (1 - F)/tau, accurate for small and large
// tau ds and exact at tau = 0 (where (1 - F)/tau -> ds). Scalar or SIMD lanes.
template <class F>
struct Attenuation {
  F T;                     // F = exp(-tau ds): transmittance of the segment
  F one_minus_T_over_tau;  // (1 - F) / tau
};

template <class F>
OPTIVOL_HD OPTIVOL_INLINE Attenuation<F> attenuation(F tau, F ds) {
  using L = Lanes<F>;
  const F x = tau * ds;
  // Below x = 1/2, (1 - F)/x = r(x) by its series (math/exp.h), so
  // (1 - F)/tau = ds r(x) (no division, exactly ds at tau = 0) and
  // F = 1 - x r(x) >= 0.6 (the subtraction loses under an ulp). Above,
  // F = exp(-x) and (1 - F)/tau = ds (1 - F)/x, where 1 - F >= 0.39 loses
  // under two bits. Where every lane is below 1/2 (a thin step: nearly every
  // packet), the exponential is not computed; otherwise both forms are, and
  // selected, so SIMD lanes need no branch.
  const typename L::M small = x < L::splat(0.5f);
  const F r = one_minus_exp_over_x_series(x);
  Attenuation<F> a{L::splat(1.0f) - x * r, ds * r};
  if (L::all(small)) return a;
  const F Fe = exp_neg(x);
  const F xs = L::select(small, L::splat(1.0f), x);  // no division by 0 where small
  a.T = L::select(small, a.T, Fe);
  a.one_minus_T_over_tau = L::select(small, a.one_minus_T_over_tau, ds * ((L::splat(1.0f) - Fe) / xs));
  return a;
}

// The three colour channels of a segment's end, as lanes.
template <class F>
struct Rgb3 {
  F r, g, b;
};

// Gives a scheme, defined by its `lanes` function on (front, back) optical
// properties, the Segment interface the traversals use.
template <class Scheme>
struct SegmentScheme {
  OPTIVOL_HD static OPTIVOL_INLINE SegmentResult integrate(const Segment& s) {
    Rgb3<float> E;
    float T;
    Scheme::lanes(s.ds, s.front.tau, Rgb3<float>{s.front.C.x, s.front.C.y, s.front.C.z}, s.back.tau,
                  Rgb3<float>{s.back.C.x, s.back.C.y, s.back.C.z}, E, T);
    return {Rgb(E.r, E.g, E.b), T};
  }
};

}  // namespace optivol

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
// tau ds and exact at tau = 0 (where (1 - F)/tau -> ds).
struct Attenuation {
  float F;  // transmittance of the segment
  float one_minus_F_over_tau;
};

OPTIVOL_HD OPTIVOL_INLINE Attenuation attenuation(float tau, float ds) {
  const float x = tau * ds;
  // g = 1 - F and F, each from the form that is accurate for this x. With
  // steps of a fraction of a voxel x is almost always small, so the branch is
  // well predicted.
  float F, g;
  if (x < 0.25f) {
    g = one_minus_exp_series(x);
    F = 1.0f - g;
  } else {
    F = exp_neg(x);
    g = 1.0f - F;
  }
  // (1 - F)/tau = ds * g / x; as x -> 0, g / x -> 1.
  return {F, x > 1e-30f ? ds * (g / x) : ds};
}

}  // namespace optivol

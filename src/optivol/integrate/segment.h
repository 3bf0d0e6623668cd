// The segment interface between traversals and integration schemes
// (DESIGN.md §1). A traversal cuts a ray into segments; each carries its
// length, the scalar and the optical properties at both ends. A scheme turns
// one segment into (E, T): the radiance it sends toward the eye, relative to
// its front, and its transmittance. Compositing (render/composite.h) combines
// the pairs; grid marching, tetrahedron walking and projected tetrahedra all
// feed the same schemes.
#pragma once

#include "optivol/optics/optical.h"

namespace optivol {

struct Segment {
  float ds = 0;      // length in world units (the survey's Delta s)
  float f_front = 0;  // scalar at the end nearer the eye (for table schemes)
  float f_back = 0;
  Optical front;     // optical properties at the front end
  Optical back;      // and at the back end
};

struct SegmentResult {
  Rgb E;          // emitted radiance arriving at the segment's front
  float T = 1;    // transmittance across the segment
};

enum class SchemeId { Riemann, Exact, Taylor };

// (1 - exp(-tau ds)) / tau, accurate for small and large tau ds and exact
// at tau = 0 (limit ds). Series for x < 0.03 (error < x^5/720 ~ 3e-11),
// expm1 above (no cancellation).
OPTIVOL_HD OPTIVOL_INLINE float one_minus_exp_over_tau(float tau, float ds) {
  const float x = tau * ds;
  if (x < 0.03f) return ds * (1.0f - x * (0.5f - x * (1.0f / 6.0f - x * (1.0f / 24.0f - x * (1.0f / 120.0f)))));
  return -std::expm1(-x) / tau;
}

}  // namespace optivol

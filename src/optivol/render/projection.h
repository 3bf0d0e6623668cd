// Maximum, minimum and average intensity projection (--estimator mip, minip,
// average), as VTK's volume mappers define their blend modes
// (MAXIMUM_INTENSITY, MINIMUM_INTENSITY, AVERAGE_INTENSITY): the extreme or
// the mean of the scalar along the ray's path through the data, mapped
// through the TF's colour c(v) and opacity a(v) = 1 - exp(-tau(v) u), with u
// the TF's unit distance (tf_unit_distance: a ParaView TF's opacity per that
// distance comes back as it was), over the background:
//   L = a c + (1 - a) B,   T = 1 - a.
// Rays that miss the data return B with T = 1. Any medium that gives its
// scalar along a ray as linear pieces (t0, t1, f0, f1) takes them: a mesh
// the exact segments of its cell walk (the scalar is linear in each tet, so
// extremes lie at segment ends and the mean is the segments' trapezoids:
// exact), a grid its lattice samples (the reconstruction at the samples,
// joined linearly: the extremes and the mean of the samples, as VTK samples).
#pragma once

#include <cfloat>
#include <cmath>

#include "optivol/backend/cpu/tiles.h"
#include "optivol/core/sampler.h"
#include "optivol/modes.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render/emission_absorption.h"

namespace optivol {

// The running extreme or mean of a ray's linear pieces.
struct ProjectionAccum {
  float lo = FLT_MAX, hi = -FLT_MAX;
  double area = 0, length = 0;  // the integral of f along the path, and its length
  bool any = false;

  OPTIVOL_HD OPTIVOL_INLINE void piece(float t0, float t1, float f0, float f1) {
    any = true;
    lo = std::fmin(lo, std::fmin(f0, f1));
    hi = std::fmax(hi, std::fmax(f0, f1));
    const double len = double(t1) - double(t0);
    if (len > 0) {
      area += 0.5 * (double(f0) + double(f1)) * len;
      length += len;
    }
  }
  // The projected value: the maximum, the minimum, or the mean along the
  // path (a path of zero length, a ray grazing an edge: the mean of its ends).
  OPTIVOL_HD float value(EstimatorKind kind) const {
    if (kind == EstimatorKind::Mip) return hi;
    if (kind == EstimatorKind::Minip) return lo;
    return length > 0 ? float(area / length) : 0.5f * (lo + hi);
  }
};

struct ProjectionSetup {
  EstimatorKind kind = EstimatorKind::Mip;
  float dt = 1;             // grids: the sample step
  float unit_distance = 1;  // a = 1 - exp(-tau u)
  bool jitter = true;       // grids: the lattice's start drawn per ray (--no-jitter: fixed)
  Rgb background;
  TransferFunctionView tf;
};

// The radiance of a projected value v (the model above).
OPTIVOL_HD inline RayRadiance project_value(const ProjectionSetup& s, float v, uint32_t samples) {
  const float tau = std::fmax(s.tf(v).tau, 0.0f);
  const float a = -std::expm1(-tau * s.unit_distance);
  // The particle colour c: the TF's colour as given, or C / tau for a
  // premultiplied TF (no colour where tau = 0, where a = 0 too).
  Rgb c = s.tf.color(v);
  if (s.tf.premultiplied) c = tau > 0.0f ? c * (1.0f / tau) : Rgb();
  RayRadiance r;
  r.L = c * a + s.background * (1.0f - a);
  r.T = 1.0f - a;
  r.samples = samples;
  return r;
}

// Host side (render/projection.cpp): the options a projection takes (an
// Error naming the first that does not apply: shading, 2D and lighting TFs,
// isosurfaces, presence, refraction, shadows, per-channel tau), and its
// set-up from them and the TF (grids: step dt).
struct RenderOptions;
void check_projection_options(const RenderOptions& o, const TransferFunction& tf);
ProjectionSetup projection_setup(const RenderOptions& o, const TransferFunction& tf, float dt);

template <class Medium>
struct ProjectionEstimator {
  const Medium* medium;
  ProjectionSetup setup;
  using Tally = SampleCount;

  RayRadiance operator()(const Ray& ray, Sampler& smp) const {
    const float jitter = setup.jitter ? smp.next() : 0.0f;
    ProjectionAccum acc;
    uint32_t samples = 0;
    // A maximum (minimum) projection passes regions whose value range cannot
    // raise (lower) the extreme so far; the average takes every sample.
    const EstimatorKind kind = setup.kind;
    medium->for_each_value_piece(
        ray, setup.dt, jitter,
        [&](float t0, float t1, float f0, float f1) {
          acc.piece(t0, t1, f0, f1);
          ++samples;
          return true;
        },
        [&](float lo, float hi) {
          return (kind == EstimatorKind::Mip && hi <= acc.hi) || (kind == EstimatorKind::Minip && lo >= acc.lo);
        });
    if (!acc.any) return {setup.background, 1.0f, samples};
    return project_value(setup, acc.value(setup.kind), samples);
  }
  static void tally(SampleCount& t, const RayRadiance& r) { t.samples += r.samples; }
};

}  // namespace optivol

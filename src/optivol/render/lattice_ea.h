// Emission-absorption as the tile loop's estimator over any medium's lattice
// of segments (the role GridEaEstimator plays on axis-aligned and rotated
// grids, render/grid_tiles.h): a sheared grid's lattice in index space
// (IndexLattice, medium/grid_medium.h) and a sparse grid's (VdbLattice,
// medium/vdb_medium.h). The ray-start jitter is the sample stream's first
// draw, as there, so the lattices are the same for the same seed.
#pragma once

#include "optivol/backend/cpu/tiles.h"
#include "optivol/core/sampler.h"
#include "optivol/render/emission_absorption.h"

namespace optivol {

// The frame's set-up and lattice (the job of render/chromatic_ea.h).
template <class Lattice>
struct LatticeJob {
  EmissionAbsorptionSetup ea;
  Lattice lattice;
};

template <class Scheme, class Cls, class Job>
struct LatticeEaEstimator {
  const Cls* cls;
  const Job* job;
  bool jitter;
  using Tally = SampleCount;
  RayRadiance operator()(const Ray& ray, Sampler& smp) const {
    const float j = jitter ? smp.next() : 0.0f;
    // The ray's own copy: a shaded classifier's eye, a sparse sampler's cache.
    const Cls ray_cls = [&] {
      if constexpr (requires { cls->bind(ray); })
        return cls->bind(ray);
      else
        return *cls;
    }();
    if constexpr (requires { ray_cls.chromatic; })
      return ray_cls.template trace_ea<Scheme>(*job, ray, j);
    else
      return emission_absorption<Scheme>(ray_cls, job->lattice, ray, j, job->ea);
  }
  static void tally(SampleCount& t, const RayRadiance& r) { t.samples += r.samples; }
};

// A tracer's whole path per ray as the tile loop's estimator (exact
// isosurfaces and refraction on sheared grids: render/grid_iso.h,
// render/grid_refraction.h); the job gives the background.
template <class Tracer, class Job>
struct TracerEstimator {
  const Tracer* tracer;
  const Job* job;
  using Tally = SampleCount;
  RayRadiance operator()(const Ray& ray, Sampler&) const { return tracer->trace(*job, ray); }
  static void tally(SampleCount& t, const RayRadiance& r) { t.samples += r.samples; }
};

}  // namespace optivol

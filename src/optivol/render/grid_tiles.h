// The per-frame pixel loop for grids: tiles in parallel, each pixel's rays
// jittered from (pixel, sample, seed) so that the image does not depend on the
// thread count.
#pragma once

#include <type_traits>
#include <vector>

#include "optivol/backend/cpu/tiles.h"
#include "optivol/core/rng.h"
#include "optivol/image.h"
#include "optivol/light/shade.h"
#include "optivol/optics/classify.h"
#include "optivol/render/camera.h"
#include "optivol/render/emission_absorption.h"
#include "optivol/render/film.h"
#include "optivol/render/packet_grid.h"
#include "optivol/util/progress.h"

namespace optivol {

// The shaded classifier whose model has a lane form (light/shade_lanes.h),
// with the precomputed gradient volume (grad.stored), on samples of type T:
// shaded on the packet kernel where it applies, by the scalar classifier (its
// base) elsewhere.
template <class T>
struct PacketShadedClassifier : ShadedClassifier<PostClassifier<T, Interpolation::Trilinear>> {};

// Post-classified trilinear classifiers, which the packet kernel takes for
// every sample type (packet_grid.h converts integers in registers).
template <class Cls>
inline constexpr bool is_packet_post = false;
template <class T>
inline constexpr bool is_packet_post<PostClassifier<T, Interpolation::Trilinear>> = true;
template <class Cls>
inline constexpr bool is_packet_shaded = false;
template <class T>
inline constexpr bool is_packet_shaded<PacketShadedClassifier<T>> = true;

struct GridJob {
  CameraView camera;
  int width = 0, height = 0, samples = 1, threads = 0;
  uint32_t first_sample = 0;  // this call renders samples [first_sample, first_sample + samples)
  uint64_t seed = 0;
  bool jitter = true;
  EmissionAbsorptionSetup ea;
  GridLattice lattice;  // the grid medium's segments (medium/grid_medium.h)
  bool packets = true;  // the SIMD packet kernel where it applies (packet_grid.h)
  // Pixels outside this coverage cannot meet the medium (the projections of
  // the empty mask's shell, or of the grid box): their rays would return
  // exactly B with T = 1.
  PixelCoverage active;
};

// The classifiers that the packet kernel takes, and whether this job runs it.
template <class Cls>
inline constexpr bool is_packet_kernel = is_packet_post<Cls> || is_packet_shaded<Cls>;
inline bool packet_job(const GridJob& job) { return job.packets && job.ea.front_to_back; }

// A ray's radiance from the packet kernel's sums: L over the background seen
// through T.
OPTIVOL_INLINE RayRadiance packet_radiance(const GridJob& job, const Accum& a, uint64_t samples) {
  return {a.L + job.ea.background * a.T, a.T, samples};
}

// One ray on the packet kernel from its set-up (march_start or the lanes
// form): its own walk, 16 samples at a time (integrate_walk_packets).
template <class Scheme, class Cls>
OPTIVOL_INLINE RayRadiance trace_packet_start(const Cls& cls, const GridJob& job, const Ray& ray,
                                              const MarchStart& st) {
  Accum a;
  uint64_t samples = 0;
  if constexpr (is_packet_post<Cls>) {
    (void)ray;
    integrate_walk_packets(cls.grid, cls.tf, job.lattice.empty, st, scheme_of<Scheme>(job.ea), job.ea.ert_threshold, a,
                           samples);
  } else {
    // Shaded samples on the packet kernel (light/shade_lanes.h).
    const PacketShading sh{cls.grad.stored, ray_shading(cls.terms.shading, -ray.d, cls.origin, cls.spacing),
                           cls.grad.mode, cls.grad.grid.inv_spacing};
    integrate_walk_packets(cls.base.grid, cls.base.tf, job.lattice.empty, st, scheme_of<Scheme>(job.ea),
                           job.ea.ert_threshold, a, samples, sh);
  }
  return packet_radiance(job, a, samples);
}

// One ray: the packet kernel for post-classified trilinear front to back (any
// sample type), the scalar estimator otherwise.
template <class Scheme, class Cls>
OPTIVOL_INLINE RayRadiance trace_grid_ray(const Cls& cls, const GridJob& job, const Ray& ray, float jitter,
                                          RaySpan span = {}) {
  if constexpr (requires { cls.chromatic; }) {
    // Per-channel extinction (render/chromatic_ea.h).
    return cls.template trace_ea<Scheme>(job, ray, jitter);
  } else if constexpr (requires { cls.trace(job, ray); }) {
    // Tracers that take the whole ray (exact isosurfaces: render/grid_iso.h).
    (void)jitter;
    return cls.trace(job, ray);
  } else {
    if constexpr (is_packet_kernel<Cls>) {
      if (packet_job(job))
        return trace_packet_start<Scheme>(cls, job, ray, job.lattice.start(ray, jitter, job.ea.march, span));
    }
    if constexpr (requires { cls.bind(ray); }) {
      // Classifiers that depend on the ray (shading: the eye direction).
      return emission_absorption<Scheme>(cls.bind(ray), job.lattice, ray, jitter, job.ea);
    } else {
      return emission_absorption<Scheme>(cls, job.lattice, ray, jitter, job.ea);
    }
  }
}

// Emission-absorption on a grid as the tile loop's estimator
// (backend/cpu/tiles.h): the ray-start jitter is the sample stream's first
// draw, and culled pixels return the background with T = 1.
template <class Scheme, class Cls>
struct GridEaEstimator {
  const Cls* cls;
  const GridJob* job;
  using Tally = SampleCount;
  OPTIVOL_INLINE RayRadiance operator()(const Ray& ray, Sampler& smp, RaySpan span = {}) const {
    const float jitter = job->jitter ? smp.next() : 0.0f;
    return trace_grid_ray<Scheme>(*cls, *job, ray, jitter, span);
  }
  // Up to 16 active pixels' sample s at once (the tile loop's lanes): on the
  // packet kernel, the camera rays and their set-up in lanes
  // (march_start_lanes), then each ray's walk; otherwise one by one.
  template <class Camera>
  void trace_lanes(const Camera& cam, const int* x, const int* y, int n, int w, int h, uint32_t s, uint64_t seed,
                   RayRadiance* out) const {
    if constexpr (is_packet_kernel<Cls>) {
      if (packet_job(*job)) {
        V16f px, py, jit, r0, r1;
        for (int l = 0; l < PL::width; ++l) {
          const int i = l < n ? l : 0;  // lanes past n repeat pixel 0
          Sampler smp = cam.sampler(uint64_t(y[i]) * uint64_t(w) + uint64_t(x[i]), s, seed);
          jit[l] = job->jitter ? smp.next() : 0.0f;
          px[l] = float(x[i]) + 0.5f;
          py[l] = float(y[i]) + 0.5f;
          const RaySpan sp = cam.span(x[i], y[i]);
          r0[l] = sp.t0;
          r1[l] = sp.t1;
        }
        const RayLanes rays = camera_rays_lanes(cam.view, px, py, w, h);
        MarchStart st[PL::width];
        march_start_lanes(job->lattice, rays, jit, job->ea.march, r0, r1, st);
        if constexpr (is_packet_post<Cls>) {
          // kRaysInFlight rays' packets in turn (integrate_rays_packets).
          Accum acc[PL::width];
          uint64_t taken[PL::width];
          const NoPacketShading none[PL::width];
          integrate_rays_packets(cls->grid, cls->tf, job->lattice.empty, st, n, scheme_of<Scheme>(job->ea),
                                 job->ea.ert_threshold, acc, taken, none);
          for (int l = 0; l < n; ++l)
            out[l] = st[l].mode == MarchStart::None ? miss() : packet_radiance(*job, acc[l], taken[l]);
        } else {
          // Shaded: one ray at a time (two in turn measured 0.98x: the
          // gradient's loads wait on the classification, in compute).
          for (int l = 0; l < n; ++l)
            out[l] =
                st[l].mode == MarchStart::None ? miss() : trace_packet_start<Scheme>(*cls, *job, rays.ray(l), st[l]);
        }
        return;
      }
    }
    for (int l = 0; l < n; ++l) {
      Sampler smp = cam.sampler(uint64_t(y[l]) * uint64_t(w) + uint64_t(x[l]), s, seed);
      out[l] = (*this)(cam.ray(x[l], y[l], w, h, smp), smp, cam.span(x[l], y[l]));
    }
  }
  RayRadiance miss() const { return {job->ea.background, 1.0f, 0}; }
  static void tally(SampleCount& t, const RayRadiance& r) { t.samples += r.samples; }
};

// Samples [job.first_sample, job.first_sample + job.samples) of every pixel,
// averaged into `out`; returns the field samples taken.
template <class Scheme, class Cls>
uint64_t render_grid_tiles(const Cls& cls, const GridJob& job, Image& out, Progress* progress) {
  const GridEaEstimator<Scheme, Cls> est{&cls, &job};
  const CentreCamera camera{job.camera, job.active.view()};
  ImageFilm film(out, uint32_t(job.samples));
  const uint32_t s0 = job.first_sample;
  return render_tiles(camera, est, film, s0, s0 + uint32_t(job.samples), job.seed, job.threads, progress).tally.samples;
}

}  // namespace optivol

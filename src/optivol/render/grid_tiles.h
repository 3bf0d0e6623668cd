// The per-frame pixel loop for grids: tiles in parallel, each pixel's rays
// jittered from (pixel, sample, seed) so that the image does not depend on the
// thread count.
#pragma once

#include <type_traits>
#include <vector>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/core/rng.h"
#include "optivol/image.h"
#include "optivol/light/shade.h"
#include "optivol/optics/classify.h"
#include "optivol/render/camera.h"
#include "optivol/render/emission_absorption.h"
#include "optivol/render/packet_grid.h"
#include "optivol/util/progress.h"

namespace optivol {

// The shaded classifier whose model has a lane form (light/shade_lanes.h),
// with the precomputed gradient volume (grad.stored): shaded on the packet
// kernel where it applies, by the scalar classifier (its base) elsewhere.
struct PacketShadedClassifier : ShadedClassifier<PostClassifier<float, Interpolation::Trilinear>> {};

struct GridJob {
  CameraView camera;
  int width = 0, height = 0, samples = 1, threads = 0;
  uint64_t seed = 0;
  bool jitter = true;
  EmissionAbsorptionSetup ea;
  MacrocellView macrocells;
  Bbox box;
  Vec3 origin, inv_spacing;
  bool packets = true;  // the SIMD packet kernel where it applies (packet_grid.h)
  // Pixels outside this rectangle cannot meet the medium (project_box of the
  // occupied or grid box): their rays would return exactly B with T = 1.
  PixelRect active;
};

// One ray: the packet kernel for post-classified float32 trilinear front to
// back, the scalar estimator otherwise.
template <class Scheme, class Cls, class ToVoxel>
OPTIVOL_INLINE RayRadiance trace_grid_ray(const Cls& cls, const GridJob& job, ToVoxel to_voxel, const Ray& ray,
                                          float jitter) {
  if constexpr (requires { cls.trace(job, ray); }) {
    // Tracers that take the whole ray (exact isosurfaces: render/grid_iso.h).
    (void)to_voxel;
    (void)jitter;
    return cls.trace(job, ray);
  } else {
    if constexpr (std::is_same_v<Cls, PostClassifier<float, Interpolation::Trilinear>>) {
      if (job.packets && job.ea.front_to_back) {
        Accum a;
        RayRadiance out;
        march_ranges<true>(job.macrocells, job.box, to_voxel, ray, jitter, job.ea.march,
                           [&](const RayLattice& lat, int64_t ka, int64_t kb) {
                             return integrate_range_packets<Scheme>(cls.grid, cls.tf, lat, ka, kb, job.ea.ert_threshold,
                                                                    a, out.samples);
                           });
        out.L = a.L + job.ea.background * a.T;
        out.T = a.T;
        return out;
      }
    }
    if constexpr (std::is_same_v<Cls, PacketShadedClassifier>) {
      if (job.packets && job.ea.front_to_back) {
        // Shaded samples on the packet kernel (light/shade_lanes.h).
        Accum a;
        RayRadiance out;
        const PacketShading sh{cls.grad.stored, ray_shading(cls.terms.shading, -ray.d, cls.origin, cls.spacing)};
        march_ranges<true>(job.macrocells, job.box, to_voxel, ray, jitter, job.ea.march,
                           [&](const RayLattice& lat, int64_t ka, int64_t kb) {
                             return integrate_range_packets<Scheme>(cls.base.grid, cls.base.tf, lat, ka, kb,
                                                                    job.ea.ert_threshold, a, out.samples, sh);
                           });
        out.L = a.L + job.ea.background * a.T;
        out.T = a.T;
        return out;
      }
    }
    if constexpr (requires { cls.bind(ray); }) {
      // Classifiers that depend on the ray (shading: the eye direction).
      return emission_absorption<Scheme>(cls.bind(ray), job.macrocells, job.box, to_voxel, ray, jitter, job.ea);
    } else {
      return emission_absorption<Scheme>(cls, job.macrocells, job.box, to_voxel, ray, jitter, job.ea);
    }
  }
}

constexpr int kTile = 16;

template <class Scheme, class Cls>
uint64_t render_grid_tiles(const Cls& cls, const GridJob& job, Image& out, Progress* progress) {
  const int tx = (job.width + kTile - 1) / kTile, ty = (job.height + kTile - 1) / kTile;
  std::vector<uint64_t> tile_samples(size_t(tx) * ty, 0);
  const Vec3 origin = job.origin, inv = job.inv_spacing;
  auto to_voxel = [origin, inv](Vec3 p) { return (p - origin) * inv; };
  parallel_for(tile_samples.size(), job.threads, [&](size_t tile) {
    const int x0 = int(tile % size_t(tx)) * kTile, y0 = int(tile / size_t(tx)) * kTile;
    const int x1 = x0 + kTile < job.width ? x0 + kTile : job.width;
    const int y1 = y0 + kTile < job.height ? y0 + kTile : job.height;
    uint64_t n = 0;
    const float inv_spp = 1.0f / float(job.samples);
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const Ray ray = job.camera.ray(x, y, job.width, job.height);  // (unused when culled)
        const uint64_t pixel = uint64_t(y) * uint64_t(job.width) + uint64_t(x);
        Rgb L;
        float T = 0;
        if (!job.active.contains(x, y)) {
          // The same sums a traced ray would give: L = B, T = 1 per sample.
          for (int s = 0; s < job.samples; ++s) {
            L += job.ea.background;
            T += 1.0f;
          }
        } else {
          for (int s = 0; s < job.samples; ++s) {
            const float jitter = job.jitter ? uniform01(pixel, uint64_t(s), job.seed) : 0.0f;
            const RayRadiance r = trace_grid_ray<Scheme>(cls, job, to_voxel, ray, jitter);
            L += r.L;
            T += r.T;
            n += r.samples;
          }
        }
        float* p = out.pixel(x, y);
        p[0] = L.x * inv_spp;
        p[1] = L.y * inv_spp;
        p[2] = L.z * inv_spp;
        p[3] = 1.0f - T * inv_spp;
      }
    tile_samples[tile] = n;
    if (progress) progress->add(1);
  });
  uint64_t total = 0;
  for (uint64_t n : tile_samples) total += n;
  return total;
}

}  // namespace optivol

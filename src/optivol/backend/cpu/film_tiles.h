// One pass of the film tile loop (DESIGN.md §2, one tile loop): for each
// tile in parallel, each pixel, each sample index in [s0, s1): a sampler
// keyed by (pixel, sample, seed), a camera ray through a uniformly jittered
// point of the pixel (a box filter), the estimator's radiance, the film.
// A template over the camera, estimator and film, so the backend includes
// none of them: Camera::ray_at(px, py, w, h) -> Ray, Estimator(ray, sampler)
// -> spectrum, Film::add(x, y, spectrum).
#pragma once

#include <cmath>
#include <cstdint>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/core/sampler.h"

namespace optivol {

constexpr int kFilmTile = 16;

// Returns the number of non-finite samples, which are dropped (counted as 0).
template <class Camera, class Estimator, class FilmT>
uint64_t render_film_pass(const Camera& camera, const Estimator& estimator, FilmT& film, uint32_t s0, uint32_t s1,
                          uint64_t seed, int threads) {
  const int w = film.width(), h = film.height();
  const int tx = (w + kFilmTile - 1) / kFilmTile, ty = (h + kFilmTile - 1) / kFilmTile;
  std::vector<uint64_t> bad(size_t(tx) * size_t(ty), 0);
  parallel_for(bad.size(), threads, [&](size_t tile) {
    const int x0 = int(tile % size_t(tx)) * kFilmTile, y0 = int(tile / size_t(tx)) * kFilmTile;
    const int x1 = x0 + kFilmTile < w ? x0 + kFilmTile : w, y1 = y0 + kFilmTile < h ? y0 + kFilmTile : h;
    uint64_t n_bad = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const uint64_t pixel = uint64_t(y) * uint64_t(w) + uint64_t(x);
        for (uint32_t s = s0; s < s1; ++s) {
          Sampler smp(pixel, s, seed);
          const float jx = smp.next(), jy = smp.next();
          auto v = estimator(camera.ray_at(float(x) + jx, float(y) + jy, w, h), smp);
          bool finite = true;
          for (int c = 0; c < decltype(v)::kChannels; ++c) finite = finite && std::isfinite(v[c]);
          if (!finite) {
            ++n_bad;
            v = decltype(v)(0.0f);
          }
          film.add(x, y, v);
        }
      }
    bad[tile] = n_bad;
  });
  uint64_t total = 0;
  for (uint64_t b : bad) total += b;
  return total;
}

}  // namespace optivol

// The one tile loop (DESIGN.md §2): every estimator, emission-absorption and
// scattering alike, on grids and meshes, runs through render_tiles. For each
// tile in parallel, each pixel, each sample index in [s0, s1): the camera
// seeds the sample's stream from (pixel, sample, seed), never from the
// thread, and gives its ray; the estimator turns the ray into a value; the
// film takes it. A template over the camera, the estimator and the film, so
// the backend includes none of them. Their contracts:
//
//   Camera:    Sampler sampler(uint64_t pixel, uint32_t s, uint64_t seed) const
//              Ray ray(int x, int y, int w, int h, Sampler&) const
//              bool active(int x, int y) const  -- false: the pixel's rays
//                  cannot meet the medium, and the film gets estimator.miss()
//              RaySpan span(int x, int y) const  (optional: the part of the
//                  pixel's rays that can meet the medium)
//   Estimator: Value operator()(const Ray&, Sampler&) const, or
//              Value operator()(const Ray&, Sampler&, RaySpan) const  (with
//                  a camera that has span)
//              void trace_lanes(const Camera&, const int* x, const int* y,
//                  int n, int w, int h, uint32_t s, uint64_t seed, Value* out)
//                  const  (optional: sample s of n <= 16 active pixels at
//                  once, each as operator() would give it)
//              Value miss() const                 (only if a pixel can be inactive)
//              typename Tally; static void tally(Tally&, const Value&)  (optional:
//                  per-frame counters such as field samples, summed over tiles)
//   Film:      int width() const, int height() const
//              void begin(int x, int y)            (optional: before a pixel's samples)
//              void add(int x, int y, const Value&)
//
// A Value with kChannels (a spectrum) is checked for finiteness: a
// non-finite sample is counted and added as zero.
#pragma once

#include <atomic>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/core/ray.h"
#include "optivol/core/sampler.h"
#include "optivol/util/interrupt.h"
#include "optivol/util/progress.h"

namespace optivol {

constexpr int kTile = 16;
// The tile side for a w x h image: kTile, halved (to 4 at least) while the
// image has fewer than kMinTiles tiles, so that a small image still spreads
// over the threads (a 64 x 64 frame is 16 tiles of 16, of which the few that
// meet the volume would take all the time). The image does not depend on it
// (each pixel's sample stream is its own).
constexpr size_t kMinTiles = 64;
inline int tile_side(int w, int h) {
  int s = kTile;
  auto tiles = [&](int t) { return size_t((w + t - 1) / t) * size_t((h + t - 1) / t); };
  while (s > 4 && tiles(s) < kMinTiles) s /= 2;
  return s;
}

// The tiles of a w x h image: their side and how many across and down.
struct TileGrid {
  int side, tx, ty;
  size_t count() const { return size_t(tx) * size_t(ty); }
};
inline TileGrid tile_grid(int w, int h) {
  const int s = tile_side(w, h);
  return {s, (w + s - 1) / s, (h + s - 1) / s};
}

namespace tiles_detail {
struct NoTally {
  NoTally& operator+=(const NoTally&) { return *this; }
};
template <class E>
struct TallyOf {
  using type = NoTally;
};
template <class E>
requires requires { typename E::Tally; }
struct TallyOf<E> {
  using type = typename E::Tally;
};
}  // namespace tiles_detail

// The usual tally: field samples taken.
struct SampleCount {
  uint64_t samples = 0;
  SampleCount& operator+=(const SampleCount& o) {
    samples += o.samples;
    return *this;
  }
};

template <class Tally>
struct TileTotals {
  Tally tally{};
  uint64_t non_finite = 0;
  bool cut = false;  // interrupted: some tiles were not rendered
};

template <class Camera, class Estimator, class FilmT>
auto render_tiles(const Camera& camera, const Estimator& estimator, FilmT& film, uint32_t s0, uint32_t s1,
                  uint64_t seed, int threads, Progress* progress = nullptr) {
  using Tally = typename tiles_detail::TallyOf<Estimator>::type;
  const int w = film.width(), h = film.height();
  const TileGrid grid = tile_grid(w, h);
  const int side = grid.side, tx = grid.tx;
  std::vector<TileTotals<Tally>> per_tile(grid.count());
  std::atomic<bool> cut{false};
  parallel_for(per_tile.size(), threads, [&](size_t tile) {
    // Interrupted (util/interrupt.h): no new tile; the frame is cut.
    if (interrupted()) {
      cut.store(true, std::memory_order_relaxed);
      return;
    }
    const int x0 = int(tile % size_t(tx)) * side, y0 = int(tile / size_t(tx)) * side;
    const int x1 = x0 + side < w ? x0 + side : w, y1 = y0 + side < h ? y0 + side : h;
    TileTotals<Tally> t;
    // One sample's value to the film: checked, tallied, added.
    auto take = [&](int x, int y, auto v) {
      using V = decltype(v);
      if constexpr (requires { V::kChannels; }) {
        bool finite = true;
        for (int c = 0; c < V::kChannels; ++c) finite = finite && std::isfinite(v[c]);
        if (!finite) {
          ++t.non_finite;
          v = V(0.0f);
        }
      }
      if constexpr (!std::is_same_v<Tally, tiles_detail::NoTally>) Estimator::tally(t.tally, v);
      film.add(x, y, v);
    };
    if constexpr (requires(const int* p, decltype(estimator.miss())* o) {
                    estimator.trace_lanes(camera, p, p, 1, w, h, s0, seed, o);
                  }) {
      // The estimator's lanes: each sample index over the tile's active
      // pixels, kLanes at a time (the film's sums per pixel are in the same
      // sample order, so the image is that of the pixel loop below).
      using V = decltype(estimator.miss());
      constexpr int kLanes = 16;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
          if constexpr (requires { film.begin(x, y); }) film.begin(x, y);
      for (uint32_t s = s0; s < s1; ++s) {
        if (interrupted()) {
          cut.store(true, std::memory_order_relaxed);
          break;
        }
        int bx[kLanes], by[kLanes], n = 0;
        V out[kLanes];
        auto flush = [&] {
          estimator.trace_lanes(camera, bx, by, n, w, h, s, seed, out);
          for (int l = 0; l < n; ++l) take(bx[l], by[l], out[l]);
          n = 0;
        };
        for (int y = y0; y < y1; ++y)
          for (int x = x0; x < x1; ++x) {
            if (!camera.active(x, y)) {
              take(x, y, estimator.miss());
              continue;
            }
            bx[n] = x, by[n] = y;
            if (++n == kLanes) flush();
          }
        if (n) flush();
      }
    } else {
      bool stop = false;
      for (int y = y0; y < y1 && !stop; ++y)
        for (int x = x0; x < x1; ++x) {
          if (interrupted()) {  // (a relaxed load per pixel: each pixel's rays cost far more)
            cut.store(true, std::memory_order_relaxed);
            stop = true;
            break;
          }
          if constexpr (requires { film.begin(x, y); }) film.begin(x, y);
          const bool active = camera.active(x, y);
          const uint64_t pixel = uint64_t(y) * uint64_t(w) + uint64_t(x);
          for (uint32_t s = s0; s < s1; ++s) {
            take(x, y, [&] {
              if constexpr (requires { estimator.miss(); }) {
                if (!active) return estimator.miss();
              }
              Sampler smp = camera.sampler(pixel, s, seed);
              if constexpr (requires { estimator(camera.ray(x, y, w, h, smp), smp, camera.span(x, y)); })
                return estimator(camera.ray(x, y, w, h, smp), smp, camera.span(x, y));
              else
                return estimator(camera.ray(x, y, w, h, smp), smp);
            }());
          }
        }
    }
    per_tile[tile] = t;
    if (progress) progress->add(1);
  });
  TileTotals<Tally> total;
  for (const auto& t : per_tile) {
    total.tally += t.tally;
    total.non_finite += t.non_finite;
  }
  total.cut = cut.load();
  return total;
}

// Tiles of a w x h image (a progress bar's total).
inline size_t tile_count(int w, int h) { return tile_grid(w, h).count(); }

}  // namespace optivol

// The film's stopping rules (DESIGN.md §2, Film): passes of one sample per
// pixel until the sample count, the time limit or the target error is
// reached, always at whole passes. The target error is checked from 8
// samples per pixel on, once the variance estimate means something. Used by
// every estimator that renders progressively (the scattering estimators
// always; emission-absorption when a time limit, a target error or the
// standard-error image is asked for).
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>

#include "optivol/backend/cpu/tiles.h"
#include "optivol/image.h"
#include "optivol/render.h"
#include "optivol/render/film.h"
#include "optivol/util/interrupt.h"
#include "optivol/util/progress.h"

namespace optivol {

struct StopRules {
  int max_samples = 1;     // passes, at most
  double time_limit = 0;   // seconds (0: none)
  float target_error = 0;  // the film's RMS standard error (0: none)
  bool progress = false;
};

struct PassResult {
  uint32_t spp = 0;
  double seconds = 0;
  double error = 0;          // the film's RMS standard error at the end
  bool interrupted = false;  // a signal (util/interrupt.h) ended it: spp whole passes kept
};

// pass(s) renders sample index s of every pixel into `film`; when
// interrupted (util/interrupt.h) it must leave the film as it was, and the
// passes stop with the last whole one.
template <class FilmT, class PassFn>
PassResult run_passes(FilmT& film, const StopRules& stop, PassFn&& pass) {
  const auto t0 = std::chrono::steady_clock::now();
  PassResult r;
  // The bar runs over the sample count, or the time limit (in ms) when one is
  // set; a target error alone has no known end, and the bar shows the error.
  const bool by_time = stop.time_limit > 0;
  Progress progress(by_time ? size_t(stop.time_limit * 1000) : size_t(stop.max_samples), stop.progress);
  for (;;) {
    if (!interrupted()) pass(r.spp);
    if (interrupted()) {
      r.interrupted = true;
      break;
    }
    ++r.spp;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (stop.target_error > 0 || stop.progress) r.error = film.rms_error();
    if (stop.progress) {
      char note[96];
      std::snprintf(note, sizeof note, "%u spp, error %.4g, %.1f s", r.spp, r.error, r.seconds);
      progress.set(by_time ? size_t(r.seconds * 1000) : size_t(r.spp), note);
    }
    if (int(r.spp) >= stop.max_samples) break;
    if (stop.time_limit > 0 && r.seconds >= stop.time_limit) break;
    if (stop.target_error > 0 && r.spp >= 8 && r.error <= stop.target_error) break;
  }
  r.error = film.rms_error();
  return r;
}

// Emission-absorption's frame. A fixed sample count without the error image
// is one call of the tile loop into the image itself (ImageFilm: today's
// images, bit for bit). A time limit, a target error or the error image
// make it progressive: passes of one sample per pixel into an EaFilm, each
// pass's image added to the film, which keeps mean and variance of the
// radiance and of T. `tiles(first, count, image, progress)` renders samples
// [first, first + count) of every pixel into `image` and returns the field
// samples taken.
struct EaStop {
  StopRules stop;  // stop.max_samples: the sample count
  bool progressive = false;
  bool error_image = false;
};

// A time limit or a target error: the sample count is then a cap.
inline bool open_ended(const FilmOptions& o) { return o.time_limit > 0 || o.target_error > 0; }
// The sample count (at most max_samples, spelt max_text in the error) and the
// stopping rules; throws naming the option.
StopRules decode_stop(const FilmOptions& o, int max_samples, const char* max_text);
// The same for an emission frame, which is progressive only when asked.
EaStop decode_ea_stop(const FilmOptions& o);

// render_ea_frame's `tiles` for an estimator on the tile loop with an
// ImageFilm: each call's tally is added to `total` (the estimator's Tally,
// with its field samples), and its field samples are returned.
template <class Camera, class Estimator, class Tally>
auto image_tiles(const Camera& camera, const Estimator& estimator, uint64_t seed, int threads, Tally& total) {
  return [&camera, &estimator, seed, threads, &total](uint32_t first, uint32_t count, Image& im, Progress* progress) {
    ImageFilm film(im, count);
    const Tally t = render_tiles(camera, estimator, film, first, first + count, seed, threads, progress).tally;
    total += t;
    return t.samples;
  };
}

// A frame's timing and counts into `stats` (null: none): the seconds since
// t0, the field samples, and the rays (the image's pixels times their
// samples).
inline void frame_stats(RenderStats* stats, std::chrono::steady_clock::time_point t0, uint64_t samples,
                        const Image& img) {
  if (!stats) return;
  stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats->samples = samples;
  stats->rays = uint64_t(img.width) * uint64_t(img.height) * uint64_t(img.samples_per_pixel);
}

template <class Tiles>
uint64_t render_ea_frame(const EaStop& rules, int w, int h, int threads, Image& img, RenderStats* stats,
                         Tiles&& tiles) {
  // Every pixel is written by a tile: the buffer is reused when the size
  // matches (no new pages to fault in) and never cleared.
  if (img.width != w || img.height != h) img = Image::uninitialized(w, h);
  img.std_error = -1;
  if (!rules.progressive) {
    Progress progress(tile_count(w, h), rules.stop.progress);
    img.samples_per_pixel = rules.stop.max_samples;
    if (stats) stats->samples_per_pixel = rules.stop.max_samples;
    const uint64_t n = tiles(0u, uint32_t(rules.stop.max_samples), img, &progress);
    if (interrupted()) img.samples_per_pixel = 0;  // not a whole frame: nothing to keep
    return n;
  }
  EaFilm film(w, h);
  uint64_t samples = 0;
  const PassResult r = run_passes(film, rules.stop, [&](uint32_t s) {
    samples += tiles(s, 1u, img, nullptr);
    if (!interrupted()) film.add_image(img, threads);  // (a cut pass is dropped)
  });
  film.develop(img, 1.0f);
  img.samples_per_pixel = int(r.spp);
  img.std_error = float(r.error);
  if (stats) {
    stats->samples_per_pixel = int(r.spp);
    stats->std_error = r.error;
    if (rules.error_image) {
      stats->error_image = std::make_shared<Image>();
      film.develop_error(*stats->error_image, 1.0f);
    }
  }
  return samples;
}

}  // namespace optivol

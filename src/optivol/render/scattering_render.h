// Host side of the scattering estimators (issue 12): the options decoded
// once per frame (phase function, lights, environment, stopping rules), and
// the pass loop that runs an estimator over a medium into a film until a
// stopping rule holds. The grid and mesh renderers build their medium and
// call render_scattering_passes (render/grid_scattering.cpp, mesh_scattering.cpp).
#pragma once

#include <chrono>
#include <cstdio>
#include <memory>
#include <vector>

#include "optivol/backend/cpu/film_tiles.h"
#include "optivol/light/env_map.h"
#include "optivol/render.h"
#include "optivol/render/camera.h"
#include "optivol/render/film.h"
#include "optivol/render/scattering.h"
#include "optivol/util/progress.h"

namespace optivol {

class TransferFunction;

struct ScatteringFrame {
  bool single = false;  // estimator single (else path)
  ScatteringSetup su;   // su.lights points into `lights`, su.env into `env`
  std::vector<Light> lights;
  std::shared_ptr<EnvMap> env;
  ScatteringTfView optics;  // filled by the caller from the TF
  int width = 0, height = 0, threads = 0;
  int max_samples = 1;     // passes of one sample per pixel, at most
  double time_limit = 0;   // seconds (0: none)
  float target_error = 0;  // RMS standard error (0: none)
  uint64_t seed = 0;
  float exposure = 1;
  bool progress = false, error_image = false;
};

// Checks and decodes the options for a scattering estimator; throws
// optivol::Error naming the key (the options every render checks included). `tf` must hold albedos (particle colour in
// [0, 1]); its emission TF, if any, is bound into f.optics.
void decode_scattering(const RenderOptions& o, const CameraView& cam, const TransferFunction& tf, ScatteringFrame& f);

// Passes of one sample per pixel until the sample count, the time limit or
// the target error is reached (target error: checked from 8 samples per
// pixel on, once the variance estimate means something).
template <class Medium>
void render_scattering_passes(const Medium& medium, const CameraView& cam, const ScatteringFrame& f, Image& out,
                              RenderStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  Film film(f.width, f.height);
  const typename Medium::Hint eye = medium.camera_hint();
  PathEstimator<Medium> path{&medium, f.su};
  SingleScatterEstimator<Medium> single{&medium, f.su};
  uint64_t bad = 0;
  uint32_t spp = 0;
  double seconds = 0, err = 0;
  // The bar runs over the sample count, or the time limit (in ms) when one is
  // set; a target error alone has no known end, and the bar shows the error.
  const bool by_time = f.time_limit > 0;
  Progress progress(by_time ? size_t(f.time_limit * 1000) : size_t(f.max_samples), f.progress);
  for (;;) {
    if (f.single)
      bad += render_film_pass(
          cam, [&](const Ray& r, Sampler& s) { return single(r, eye, s); }, film, spp, spp + 1, f.seed, f.threads);
    else
      bad += render_film_pass(
          cam, [&](const Ray& r, Sampler& s) { return path(r, eye, s); }, film, spp, spp + 1, f.seed, f.threads);
    ++spp;
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const bool want_err = f.target_error > 0 || f.progress;
    if (want_err) err = film.rms_error();
    if (f.progress) {
      char note[96];
      std::snprintf(note, sizeof note, "%u spp, error %.4g, %.1f s", spp, err, seconds);
      progress.set(by_time ? size_t(seconds * 1000) : size_t(spp), note);
    }
    if (int(spp) >= f.max_samples) break;
    if (f.time_limit > 0 && seconds >= f.time_limit) break;
    if (f.target_error > 0 && spp >= 8 && err <= f.target_error) break;
  }
  film.develop(out, f.exposure);
  out.samples_per_pixel = int(spp);
  out.std_error = float(film.rms_error() * f.exposure);
  if (stats) {
    *stats = {};
    stats->seconds = seconds;
    stats->rays = uint64_t(f.width) * uint64_t(f.height) * spp;
    stats->samples = stats->rays;
    stats->samples_per_pixel = int(spp);
    stats->std_error = film.rms_error() * f.exposure;
    stats->non_finite = bad;
    if (f.error_image) {
      stats->error_image = std::make_shared<Image>();
      film.develop_error(*stats->error_image, f.exposure);
    }
  }
}

}  // namespace optivol

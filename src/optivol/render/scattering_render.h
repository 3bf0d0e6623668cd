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

#include "optivol/backend/cpu/tiles.h"
#include "optivol/light/env_map.h"
#include "optivol/render.h"
#include "optivol/render/camera.h"
#include "optivol/render/film.h"
#include "optivol/render/passes.h"
#include "optivol/render/scattering.h"
#include "optivol/util/progress.h"

namespace optivol {

class TransferFunction;

// A scattering estimator with the eye's hint bound: the tile loop's
// estimator (backend/cpu/tiles.h).
template <class E>
struct ScatteringPixel {
  E e;
  typename E::Hint eye;
  RgbSpectrum operator()(const Ray& r, Sampler& s) const { return e(r, eye, s); }
};

struct ScatteringFrame {
  bool single = false;  // estimator single (else path)
  ScatteringSetup su;   // su.lights points into `lights`, su.env into `env`
  std::vector<Light> lights;
  std::shared_ptr<EnvMap> env;
  ScatteringTfView optics;  // filled by the caller from the TF
  int width = 0, height = 0, threads = 0;
  StopRules stop;  // passes of one sample per pixel
  uint64_t seed = 0;
  float exposure = 1;
  bool error_image = false;
};

// Checks and decodes the options for a scattering estimator; throws
// optivol::Error naming the key (the options every render checks included). `tf` must hold albedos (particle colour in
// [0, 1]); its emission TF, if any, is bound into f.optics.
void decode_scattering(const RenderOptions& o, const CameraView& cam, const TransferFunction& tf, ScatteringFrame& f);

// The estimator over the medium into a film, pass by pass, until a stopping
// rule holds (render/passes.h).
template <class Medium>
void render_scattering_passes(const Medium& medium, const CameraView& cam, const ScatteringFrame& f, Image& out,
                              RenderStats* stats) {
  Film film(f.width, f.height);
  const typename Medium::Hint eye = medium.camera_hint();
  const BoxCamera camera{cam};
  uint64_t bad = 0;
  StagedPass<Film> pass(film);  // a pass reaches the film only whole (util/interrupt.h)
  auto run = [&](const auto& estimator) {
    return run_passes(film, f.stop, [&](uint32_t s) {
      const auto t = render_tiles(camera, estimator, pass, s, s + 1, f.seed, f.threads);
      if (t.cut || interrupted()) return;
      bad += t.non_finite;
      pass.commit(film);
    });
  };
  const PassResult r = f.single ? run(ScatteringPixel<SingleScatterEstimator<Medium>>{{&medium, f.su}, eye})
                                : run(ScatteringPixel<PathEstimator<Medium>>{{&medium, f.su}, eye});
  film.develop(out, f.exposure);
  out.samples_per_pixel = int(r.spp);
  out.std_error = float(r.error * f.exposure);
  if (stats) {
    *stats = {};
    stats->seconds = r.seconds;
    stats->rays = uint64_t(f.width) * uint64_t(f.height) * r.spp;
    stats->samples = stats->rays;
    stats->samples_per_pixel = int(r.spp);
    stats->std_error = r.error * f.exposure;
    stats->non_finite = bad;
    if (f.error_image) {
      stats->error_image = std::make_shared<Image>();
      film.develop_error(*stats->error_image, f.exposure);
    }
  }
}

}  // namespace optivol

// The scattering estimators on a regular grid: the grid medium
// (medium/grid_medium.h) over the volume's samples, placed by its full
// index-to-world affine, with per-macrocell majorants of the TF's tau.
#include <chrono>
#include <cmath>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"
#include "optivol/medium/grid_medium.h"
#include "optivol/render/grid_dispatch.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/render/passes.h"
#include "optivol/render/pick.h"
#include "optivol/render/projection.h"
#include "optivol/render/scattering_render.h"

namespace optivol {

Affine3 GridRenderer::index_to_world() const { return m_volume->geometry().index_to_world(); }

Affine3 GridRenderer::world_to_index() const {
  bool ok = false;
  const Affine3 a = index_to_world().inverse(&ok);
  if (!ok) fail(m_volume->source(), "the index-to-world placement is singular");
  return a;
}

Affine3 GridRenderer::local_to_index() const {
  const GridGeometry& g = m_volume->geometry();
  // index_to_world() without its rotation, inverted the same way (so an
  // axis-aligned grid gets world_to_index() to the bit).
  return Affine3::scale_translate(g.spacing, g.origin).inverse();
}

const std::vector<float>& GridRenderer::majorants(const TransferFunction& tf, Interpolation interp, int threads) const {
  // Caller holds m_maj_mutex.
  if (m_majorant.empty() || m_maj_points != tf.points() || m_maj_interp != interp) {
    const Macrocells& mc = ranges(interp);
    m_majorant.resize(mc.size());
    m_minorant.resize(mc.size());
    const RangeView r = mc.ranges();
    const size_t n = mc.size(), block = 4096;
    parallel_for((n + block - 1) / block, threads, [&](size_t b) {
      for (size_t i = b * block; i < std::min(n, (b + 1) * block); ++i) {
        m_majorant[i] = tf.max_tau(r.lo(i), r.hi(i));
        m_minorant[i] = tf.min_tau(r.lo(i), r.hi(i));
      }
    });
    m_maj_points = tf.points();
    m_maj_interp = interp;
  }
  return m_majorant;
}

void GridRenderer::render_projection(Image& img, const TransferFunction& tf, const Camera& camera,
                                     const RenderOptions& options, RenderStats* stats) const {
  const Volume& v = *m_volume;
  check_projection_options(options, tf);
  const GridFrame f = decode_options(options, v);
  if (f.interpolation != Interpolation::Trilinear && f.interpolation != Interpolation::Nearest)
    fail("interpolation",
         std::string("the projections reconstruct trilinear or nearest, not ") + options.interpolation.name());
  std::lock_guard<std::mutex> lock(m_maj_mutex);
  const Macrocells& mc = ranges(f.interpolation);  // the value ranges for MIP's and MinIP's skipping
  const auto t0 = std::chrono::steady_clock::now();
  if (stats) *stats = {};
  SampleCount total;
  const CentreCamera cam{camera.view()};
  // Through the grid medium (its full affine, the clip region set).
  with_dtype(v.dtype(), [&](auto tag) {
    using T = decltype(tag);
    with_interpolation(f.interpolation, [&](auto itag) {
      constexpr Interpolation I = decltype(itag)::value;
      GridMedium<T, I> m = grid_medium<T, I>(v.view<T>(), tf, f.threads);
      m.clip = decode_clip(options);
      if (options.empty_space_skipping && options.estimator != EstimatorKind::Average) m.values = mc.ranges();
      const ProjectionEstimator<GridMedium<T, I>> est{&m, projection_setup(options, tf, f.ea.march.dt)};
      render_ea_frame(f.stop, f.width, f.height, f.threads, img, stats,
                      image_tiles(cam, est, f.seed, f.threads, total));
    });
  });
  frame_stats(stats, t0, total.samples, img);
}

void GridRenderer::render_scattering(Image& out, const TransferFunction& tf, const Camera& camera,
                                     const RenderOptions& options, RenderStats* stats) const {
  const CameraView cam = camera.view();
  ScatteringFrame f;
  decode_scattering(options, cam, tf, f);
  const Interpolation interp = options.interpolation;
  if (interp != Interpolation::Trilinear && interp != Interpolation::Nearest)
    fail("interpolation", std::string("the scattering estimators reconstruct trilinear or nearest, not ") +
                              options.interpolation.name());
  if (options.classify != Classification::Post)
    fail("classify", "the scattering estimators classify after interpolation (post)");
  std::lock_guard<std::mutex> lock(m_maj_mutex);
  const Volume& v = *m_volume;
  with_dtype(v.dtype(), [&](auto tag) {
    using T = decltype(tag);
    auto run = [&](auto itag) {
      constexpr Interpolation I = decltype(itag)::value;
      GridMedium<T, I> m = grid_medium<T, I>(v.view<T>(), tf, options.threads);
      m.optics = f.optics;
      m.clip = decode_clip(options);
      render_scattering_passes(m, cam, f, out, stats);
    };
    with_interpolation(interp, run);
  });
}

}  // namespace optivol

// The estimators over a sparse volume (medium/vdb_medium.h): emission-
// absorption with the grid schemes (the lattice of dense grids, so a sparse
// grid renders as the same field stored densely does), the projections and
// the scattering estimators, as on dense grids (render/grid_renderer.cpp,
// render/grid_scattering.cpp).
#include <chrono>
#include <cmath>

#include "optivol/error.h"
#include "optivol/io/vdb/vdb_volume.h"
#include "optivol/light/affine_shade.h"
#include "optivol/light/shading_options.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render.h"
#include "optivol/render/camera.h"
#include "optivol/render/chromatic_ea.h"
#include "optivol/render/emission_absorption.h"
#include "optivol/render/grid_dispatch.h"
#include "optivol/render/lattice_ea.h"
#include "optivol/render/passes.h"
#include "optivol/render/pick.h"
#include "optivol/render/projection.h"
#include "optivol/render/scattering_render.h"
#include "optivol/render/vdb_iso.h"

namespace optivol {

namespace {

using VdbJob = LatticeJob<VdbLattice>;

class VdbRenderer final : public SparseRenderer {
 public:
  VdbRenderer(std::shared_ptr<const NanoVdbVolume> v, int threads) : m_v(std::move(v)), m_threads(threads) {}
  double setup_seconds() const override { return m_v->setup_seconds(); }
  void render_into(Image& img, const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
                   RenderStats* stats) const override;

 private:
  // What the sparse medium does not take, as an Error naming the key.
  void check(const RenderOptions& o) const;
  float min_spacing() const;  // the smallest voxel edge, world units
  // The medium over the tree for the TF's grey tau, clipped (the scattering
  // estimators, the projections, shadows).
  template <Interpolation I>
  VdbMedium<I> medium(const TransferFunction& tf, const ClipRegion& clip) const;
  // One frame of an estimator on the tile loop (emission, projections).
  template <class Est>
  void frame(const Est& est, const RenderOptions& o, const Camera& camera, Image& img, RenderStats* stats) const;
  std::shared_ptr<const NanoVdbVolume> m_v;
  int m_threads;
  ShadingCache m_tables;  // tabulated BRDFs and the environment of the last frames
};

void VdbRenderer::check(const RenderOptions& o) const {
  const std::string& src = m_v->info().source;
  auto refuse = [&](const char* key, const std::string& what) {
    fail(key, "a sparse grid (" + src + ") renders the emission-absorption of the 1D TF (post-classified, trilinear " +
                  "or nearest, 1D or 2D, with the local models, iso and boundary presence and lighting TFs on " +
                  "central-difference gradients), exact isosurfaces, the " +
                  "projections and the scattering estimators; not " + what);
  };
  if (o.shading == ShadingChoice::Vicinity) refuse("shading", "vicinity shading (a table over the whole volume)");
  if (o.shadow_volume) refuse("shadow_volume", "light volumes (dense per light)");
  if (o.gradient != GradientChoice::Auto && o.gradient != GradientChoice::Central)
    refuse("gradient", std::string("the ") + o.gradient.name() + " gradient (central differences only)");
  if (o.gradient_storage != GradientStorage::Auto && o.gradient_storage != GradientStorage::OnTheFly)
    refuse("gradient_storage", "stored gradients (computed on the fly)");
  if (o.presence == PresenceKind::Contour) refuse("presence", "contour presence (a table over the volume)");
  if (o.presence == PresenceKind::Boundary && !(o.presence_gradient > 0))
    refuse("presence_gradient",
           "boundary presence against the tree's largest gradient (give presence_gradient, the reference "
           "magnitude)");
  if (o.refraction != RefractionMode::None) refuse("refraction", "refraction");
  if (o.classify != Classification::Post) refuse("classify", "pre-classification");
  if (o.interpolation != Interpolation::Trilinear && o.interpolation != Interpolation::Nearest)
    refuse("interpolation", std::string("the ") + o.interpolation.name() + " filter");
  if (o.method != MeshMethod::Raycast) refuse("method", "projected tetrahedra (a mesh method)");
}

float VdbRenderer::min_spacing() const {
  const Affine3& a = m_v->info().index_to_world;
  float s = 3.0e38f;
  for (int c = 0; c < 3; ++c) s = std::fmin(s, length(a.column(c)));
  return s;
}

template <Interpolation I>
VdbMedium<I> VdbRenderer::medium(const TransferFunction& tf, const ClipRegion& clip) const {
  VdbMedium<I> m;
  m.tree = m_v->tree();
  m.world_to_index = m_v->world_to_index();
  m.optics.tf = tf.view();
  m.clip = clip;
  return m;
}

template <class Est>
void VdbRenderer::frame(const Est& est, const RenderOptions& o, const Camera& camera, Image& img,
                        RenderStats* stats) const {
  const auto t0 = std::chrono::steady_clock::now();
  if (stats) *stats = {};
  SampleCount total;
  const CentreCamera cam{camera.view()};
  const int threads = o.threads ? o.threads : m_threads;
  render_ea_frame(decode_ea_stop(o), o.width, o.height, threads, img, stats,
                  image_tiles(cam, est, o.seed, threads, total));
  frame_stats(stats, t0, total.samples, img);
}

void VdbRenderer::render_into(Image& img, const TransferFunction& tf, const Camera& camera,
                              const RenderOptions& options, RenderStats* stats) const {
  check_common_options(options);
  check(options);
  const VdbTreeView tree = m_v->tree();
  const Affine3 w2i = m_v->world_to_index();
  const ClipRegion clip = decode_clip(options);
  const Bbox wb = m_v->info().world_bounds();
  // (decoded before the estimators branch: the step's check holds for all)
  VdbJob job{decode_ea_setup(options, min_spacing(), length(wb.hi - wb.lo)), {tree, w2i, tf.view()}};
  const float dt = job.ea.march.dt;

  if (options.estimator == EstimatorKind::Path || options.estimator == EstimatorKind::Single) {
    ScatteringFrame f;
    const CameraView cam = camera.view();
    decode_scattering(options, cam, tf, f);
    with_interpolation(options.interpolation, [&](auto itag) {
      auto m = medium<decltype(itag)::value>(tf, clip);
      m.optics = f.optics;
      m.minorants = !tf.extinction();
      render_scattering_passes(m, cam, f, img, stats);
    });
    return;
  }
  if (is_projection(options.estimator)) {
    check_projection_options(options, tf);
    with_interpolation(options.interpolation, [&](auto itag) {
      using M = VdbMedium<decltype(itag)::value>;
      M m = medium<decltype(itag)::value>(tf, clip);
      m.skip_values = options.empty_space_skipping && options.estimator != EstimatorKind::Average;
      frame(ProjectionEstimator<M>{&m, projection_setup(options, tf, dt)}, options, camera, img, stats);
    });
    return;
  }
  if (!options.isovalues.empty()) {
    // Exact isosurfaces (render/vdb_iso.h).
    check_isosurfaces(options);
    if (tf.extinction())
      fail("tf", "per-channel tau ([value, r, g, b, tau_r, tau_g, tau_b]) with exact isosurfaces: not on sparse grids");
    VdbIsoTracer tr;
    tr.tree = tree;
    tr.world_to_index = w2i;
    tr.normal_map = w2i.linear_transpose();
    tr.clip = clip;
    tr.tf = tf.view();
    tr.iso = options.isovalues.data();
    tr.niso = int32_t(options.isovalues.size());
    tr.opacity = options.iso_opacity;
    std::shared_ptr<const BrdfTable> tables[2];
    std::shared_ptr<const Environment> env;
    if (options.shading != ShadingChoice::None) {
      tr.shading = decode_shading(options);
      m_tables.bind(tr.shading, options, tables, env);
      tr.shaded = tr.shading.model != ShadingModel::None;
    }
    tr.ert_threshold = job.ea.front_to_back ? job.ea.ert_threshold : 0.0f;
    frame(TracerEstimator<VdbIsoTracer, VdbJob>{&tr, &job}, options, camera, img, stats);
    return;
  }
  // Emission-absorption with the grid schemes (job.ea.scheme: AnyScheme).
  job.ea.march.clip = clip.active() ? &clip : nullptr;
  // The sample's terms (light/shade.h SurfaceTerms) on the gradient: the
  // local models, a 2D TF, presence, a lighting TF, silhouettes.
  ShadingSetup shading = decode_shading(options);
  const bool surface = shading.model != ShadingModel::None || options.tf2d || options.presence != PresenceKind::None ||
                       options.lighting_tf || shading.silhouette > 0;
  std::shared_ptr<const BrdfTable> tables[2];
  std::shared_ptr<const Environment> env;
  if (surface) {
    if (tf.extinction())
      fail("tf",
           "per-channel tau ([value, r, g, b, tau_r, tau_g, tau_b]) with local shading or a 2D TF: not on sparse "
           "grids");
    m_tables.bind(shading, options, tables, env);
  }
  if (options.tf2d) {
    job.lattice.use_tf2d = true;
    job.lattice.empty_tf2d = options.tf2d->view();
  }
  with_interpolation(options.interpolation, [&](auto itag) {
    constexpr Interpolation I = decltype(itag)::value;
    auto run = [&](const auto& cls) {
      frame(LatticeEaEstimator<AnyScheme, std::remove_cvref_t<decltype(cls)>, VdbJob>{&cls, &job, options.jitter},
            options, camera, img, stats);
    };
    const VdbClassifier<I> post{VdbSampler(tree), tf.view()};
    if (surface) {
      const VdbMedium<I> shadow = medium<I>(tf, clip);  // the cut-away medium casts no shadow
      auto cls = affine_shaded<VdbMedium<I>>(post, shading, m_v->info().index_to_world, w2i);
      bind_sampled_terms(cls.terms, options, decode_presence(options, min_spacing()), min_spacing());
      if (shading.shadows) {
        cls.shadow = &shadow;
        cls.shadow_dt = dt;
      }
      run(cls);
    } else if (tf.extinction())
      run(ChromaticClassifier<VdbClassifier<I>>{post, tf.extinction()->view()});
    else
      run(post);
  });
}

}  // namespace

std::unique_ptr<SparseRenderer> NanoVdbVolume::renderer(int threads) const {
  return std::make_unique<VdbRenderer>(std::static_pointer_cast<const NanoVdbVolume>(shared_from_this()), threads);
}

}  // namespace optivol

#include "optivol/render/grid_renderer.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"
#include "optivol/integrate/any_scheme.h"
#include "optivol/light/affine_shade.h"
#include "optivol/light/light_volume.h"
#include "optivol/light/shading_options.h"
#include "optivol/render/channel_split.h"
#include "optivol/render/grid_dispatch.h"
#include "optivol/render/grid_instances.h"
#include "optivol/render/grid_placement.h"
#include "optivol/render/grid_tiles.h"
#include "optivol/render/lattice_ea.h"
#include "optivol/render/passes.h"
#include "optivol/render/pick.h"

namespace optivol {

// The kernels are instantiated in render/grid_tiles_*.cpp.
OPTIVOL_GRID_TILES_FLOAT(OPTIVOL_GRID_TILES_EXTERN)
OPTIVOL_GRID_TILES_INT(OPTIVOL_GRID_TILES_EXTERN)
OPTIVOL_GRID_TILES_SHADED(OPTIVOL_GRID_TILES_EXTERN)
OPTIVOL_GRID_TILES_SHADED_BSPLINE(OPTIVOL_GRID_TILES_EXTERN)
OPTIVOL_GRID_TILES_SHADED_CATMULL_ROM(OPTIVOL_GRID_TILES_EXTERN)
OPTIVOL_GRID_TILES_PACKET_SHADED(OPTIVOL_GRID_TILES_EXTERN)
OPTIVOL_GRID_TILES_PACKET_SHADED_16(OPTIVOL_GRID_TILES_EXTERN)
OPTIVOL_GRID_TILES_CUBIC(OPTIVOL_GRID_TILES_EXTERN)
OPTIVOL_GRID_TILES_TRACE(OPTIVOL_GRID_TILES_EXTERN)
OPTIVOL_GRID_TILES_CHROMATIC(OPTIVOL_GRID_TILES_EXTERN)

namespace {
// The gradient estimator and where its values come from (grids).
void decode_gradient(const RenderOptions& o, GridFrame& f) {
  switch (o.gradient) {
    case GradientChoice::Auto:
    case GradientChoice::Central: f.gradient = GradientEstimator::Central; break;
    case GradientChoice::Forward: f.gradient = GradientEstimator::Forward; break;
    case GradientChoice::Sobel: f.gradient = GradientEstimator::Sobel; break;
    case GradientChoice::ZuckerHummel: f.gradient = GradientEstimator::ZuckerHummel; break;
    case GradientChoice::Regression: f.gradient = GradientEstimator::Regression; break;
    case GradientChoice::BSpline: f.gradient = GradientEstimator::BSpline; break;
    case GradientChoice::Cell: f.gradient = GradientEstimator::Cell; break;
    default:
      fail("gradient", std::string("'") + o.gradient.name() +
                           "' is a mesh gradient; grids take central, forward, sobel, zucker-hummel, regression, "
                           "bspline or cell");
  }
  const GradientStorage storage = o.gradient_storage;
  if (f.gradient == GradientEstimator::BSpline || f.gradient == GradientEstimator::Cell) {
    if (storage == GradientStorage::Precomputed || storage == GradientStorage::Half ||
        storage == GradientStorage::Compact)
      fail("gradient_storage", std::string("the ") + o.gradient.name() +
                                   " gradient is the derivative of the reconstruction, evaluated at each sample: it "
                                   "is on-the-fly only");
    f.gradient_mode =
        f.gradient == GradientEstimator::BSpline ? GradientSource::Mode::BSpline : GradientSource::Mode::Cell;
  } else {
    f.gradient_mode =
        storage == GradientStorage::OnTheFly ? GradientSource::Mode::OnTheFly : GradientSource::Mode::Stored;
    f.gradient_encoding = storage == GradientStorage::Half      ? GradientEncoding::Half
                          : storage == GradientStorage::Compact ? GradientEncoding::Compact
                                                                : GradientEncoding::Auto;
  }
}

// Exact isosurfaces and refraction: their values and what they exclude.
void decode_isosurfaces_and_refraction(const RenderOptions& o, GridFrame& f) {
  f.isovalues = o.isovalues;
  f.iso_opacity = o.iso_opacity;
  check_isosurfaces(o);
  const RefractionSetup refr = decode_refraction(o);
  f.refraction = refr.mode;
  f.refraction_depth = refr.depth;
  f.index_value = refr.index_value;
  f.index_n = refr.index_n;
  f.region_n = refr.region_n;
  if (f.refraction != RefractionMode::None) {
    const char* key = "refraction";
    if (f.interpolation != Interpolation::Trilinear || f.classify != Classification::Post)
      fail(key,
           "refraction samples the trilinear interpolant: it needs interpolation trilinear and post-classification");
    if (!f.ea.front_to_back) fail(key, "refraction follows paths from the eye: it needs order front-to-back");
  }
}
}  // namespace

GridFrame decode_options(const RenderOptions& o, const Volume& v) {
  GridFrame f;
  f.interpolation = o.interpolation;
  f.classify = o.classify;
  check_common_options(o);
  f.stop = decode_ea_stop(o);
  const Vec3 sp = v.geometry().spacing;
  const float min_spacing = std::fmin(sp.x, std::fmin(sp.y, sp.z));
  const Bbox b = v.bounds();
  f.ea = decode_ea_setup(o, min_spacing, length(b.hi - b.lo));
  f.width = o.width;
  f.height = o.height;
  f.samples = f.stop.stop.max_samples;
  f.seed = o.seed;
  f.jitter = o.jitter;
  f.threads = o.threads;
  f.simd = o.simd;
  f.shading = decode_shading(o);
  decode_gradient(o, f);
  if (f.shading.model != ShadingModel::None && f.classify != Classification::Post)
    fail("shading", "shading needs post-classification (the gradient of the scalar)");
  f.presence = decode_presence(o, min_spacing);
  f.tf2d = o.tf2d != nullptr;
  if ((f.tf2d || f.presence.kind != PresenceKind::None) && f.classify != Classification::Post)
    fail(f.tf2d ? "tf2d" : "presence", "needs post-classification (the gradient of the scalar)");
  check_lighting_tf(o, f.shading);
  if (o.vicinity_radius < 1 || o.vicinity_radius > 64) fail("vicinity_radius", "must be in [1, 64] samples");
  decode_isosurfaces_and_refraction(o, f);
  if (halo(f.interpolation) > 0 && f.classify != Classification::Post)
    fail("interpolation", "the cubic filters reconstruct the scalar: they need post-classification");
  // Exact isosurfaces and refraction take few gradients per ray and want
  // them in float precision: auto computes them on the fly there (the
  // precomputed volume is quantized to 4 bytes, field/gradient.h).
  if (o.gradient_storage == GradientStorage::Auto && f.gradient_mode == GradientSource::Mode::Stored &&
      (!f.isovalues.empty() || f.refraction != RefractionMode::None))
    f.gradient_mode = GradientSource::Mode::OnTheFly;
  // The 2D TF, presence and shading all read the gradient.
  const bool shaded = f.shading.model != ShadingModel::None;
  f.surface = shaded || f.tf2d || f.presence.kind != PresenceKind::None || f.shading.silhouette > 0;
  f.needs_gradient = f.tf2d || f.presence.kind != PresenceKind::None || f.shading.silhouette > 0 ||
                     (shaded && !f.shading.use_phase && f.shading.model != ShadingModel::Vicinity);
  return f;
}

namespace {

// All four (float32 samples only, to bound the instantiations).
template <class Fn>
void with_any_interpolation(Interpolation i, Fn&& fn) {
  switch (i) {
    case Interpolation::Trilinear: fn(InterpolationTag<Interpolation::Trilinear>{}); break;
    case Interpolation::Nearest: fn(InterpolationTag<Interpolation::Nearest>{}); break;
    case Interpolation::BSpline: fn(InterpolationTag<Interpolation::BSpline>{}); break;
    case Interpolation::CatmullRom: fn(InterpolationTag<Interpolation::CatmullRom>{}); break;
  }
}

// The pixels whose rays can meet the medium: with empty-space skipping those
// seeing the empty mask's shell (EmptyMask::shell; its boxes' projections,
// block by block), or the occupied box where the mask has no shell; the grid
// box without.
PixelCoverage active_pixels(const GridJob& job, const GridView<uint8_t>& geom) {
  const Bbox& box = job.lattice.box;
  if (!job.ea.march.skip_empty) return {project_box(job.camera, box, job.width, job.height)};
  const MacrocellView& mc = job.lattice.empty;
  const Bbox& o = mc.occupied;  // voxel space
  if (!(o.lo.x <= o.hi.x)) return {};
  if (mc.shell)
    return cover_boxes(job.camera, mc.shell, mc.nshell, o, geom.origin, geom.spacing, box, job.width, job.height);
  return cover_boxes(job.camera, &o, 1, o, geom.origin, geom.spacing, box, job.width, job.height);
}
}  // namespace

Image GridRenderer::render(const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
                           RenderStats* stats) const {
  Image img;
  render_into(img, tf, camera, options, stats);
  return img;
}

GradientSource GridRenderer::gradient_source(const GridFrame& f, const GridView<float>& g, bool need,
                                             FrameCounters& c) const {
  GradientSource grad;
  grad.grid = g;
  grad.estimator = f.gradient;
  grad.mode = f.gradient_mode;
  if (need && grad.mode == GradientSource::Mode::Stored) {
    grad.stored = gradients(f.gradient, &c.gradient_seconds, f.gradient_encoding);
    c.gradient_bytes = m_volume->sample_count() * (grad.stored.compact ? 4 : 8);
  }
  return grad;
}

namespace {
// A mask's key: its kind, the reconstruction (whose ranges it classifies),
// then the numbers it depends on, as bytes.
std::string mask_key(const char* kind, Interpolation interp) {
  std::string k(kind);
  k += char('0' + int(interp));
  return k;
}
void put(std::string& k, float x) { k.append(reinterpret_cast<const char*>(&x), sizeof x); }
}  // namespace

template <class Pred>
std::shared_ptr<const EmptyMask> GridRenderer::cached_mask(const std::string& key, const Macrocells& r, Pred is_zero,
                                                           FrameCounters& c) const {
  std::lock_guard<std::mutex> lock(m_mask_mutex);
  for (size_t i = 0; i < m_masks.size(); ++i)
    if (m_masks[i].first == key) {
      auto hit = m_masks[i];
      m_masks.erase(m_masks.begin() + std::ptrdiff_t(i));
      m_masks.push_back(hit);
      return hit.second;
    }
  const auto t0 = std::chrono::steady_clock::now();
  auto m = std::make_shared<const EmptyMask>(r, is_zero, [](size_t n, auto&& fn) { parallel_for(n, 0, fn); });
  ++c.masks_built;
  c.mask_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (m_masks.size() >= 6) m_masks.erase(m_masks.begin());  // a few TFs (and channels) kept
  m_masks.emplace_back(key, m);
  return m;
}

std::shared_ptr<const EmptyMask> GridRenderer::tf_mask(const TransferFunction& tf, Interpolation interp,
                                                       FrameCounters& c) const {
  std::string k = mask_key(tf.premultiplied() ? "tfp" : "tf", interp);
  for (const TfPoint& p : tf.points())
    for (float x : {p.value, p.r, p.g, p.b, p.tau}) put(k, x);
  return cached_mask(
      k, ranges(interp), [&](float lo, float hi) { return tf.is_zero(lo, hi); }, c);
}

std::shared_ptr<const EmptyMask> GridRenderer::tf2d_mask(const TransferFunction2D& tf, Interpolation interp,
                                                         FrameCounters& c) const {
  const std::string k = mask_key("tf2d", interp) + tf.content_key();
  return cached_mask(
      k, ranges(interp), [&](float lo, float hi) { return tf.is_zero(lo, hi); }, c);
}

std::shared_ptr<const EmptyMask> GridRenderer::iso_mask(const std::vector<float>& isovalues, FrameCounters& c) const {
  // Macrocells whose range holds no isovalue are empty (exact isosurfaces,
  // refraction's interfaces).
  std::string k = mask_key("iso", Interpolation::Trilinear);
  for (float x : isovalues) put(k, x);
  return cached_mask(
      k, m_ranges,
      [&](float lo, float hi) {
        for (float iv : isovalues)
          if (iv >= lo && iv <= hi) return false;
        return true;
      },
      c);
}

namespace {
// The refraction tracer of a frame (render/grid_refraction.h) over the
// samples g met through `frame`: its gradient source (grad n, or the
// interfaces' normals), the macrocells holding an interface and those the
// TF leaves empty (skipped by the straight pieces), the sky of the bound
// environment; the frame's scheme.
RefractionTracer<AnyScheme> refraction_tracer(const GridFrame& f, const ShadingSetup& shading,
                                              const TransferFunction& tf, const GridView<float>& g,
                                              const VoxelFrame& frame, const GradientSource& grad,
                                              MacrocellView interfaces, MacrocellView tf_empty) {
  RefractionTracer<AnyScheme> tr;
  tr.scheme = scheme_of<AnyScheme>(f.ea);
  if (f.ea.march.skip_empty) tr.mc_tf = tf_empty;
  tr.mode = f.refraction;
  tr.grid = g;
  tr.frame = frame;
  tr.tf = tf.view();
  tr.grad = grad;
  tr.dt = f.ea.march.dt;
  tr.ert_threshold = f.ea.ert_threshold;
  tr.index = {f.index_value.data(), f.index_n.data(), int32_t(f.index_value.size())};
  tr.iso = f.isovalues.data();
  tr.niso = int32_t(f.isovalues.size());
  tr.region_n = f.region_n.data();
  tr.mc = interfaces;
  tr.depth = f.refraction_depth;
  if (shading.env.on()) {
    tr.sky = shading.env.radiance;
    tr.sky_intensity = shading.env.intensity;
  }
  return tr;
}
}  // namespace

void GridRenderer::render_into(Image& img, const TransferFunction& tf, const Camera& camera,
                               const RenderOptions& options, RenderStats* stats) const {
  const Volume& v = *m_volume;
  if (!v.rescaled()) {
    render_stored(img, tf, camera, options, stats);
    return;
  }
  // A rescaled volume (values a s + b of the stored s): the TF's value axis
  // and the isovalues map onto the stored axis, s = (v - b) / a, and the
  // kernels read the samples as stored. Gradients are then in stored units,
  // a times the data's: the same directions for a > 0, so shading and
  // isosurface normals are the data's; what reads gradient magnitudes or
  // values in the data's units otherwise renders the float copy.
  const bool fold = v.slope() > 0 && !options.tf2d && options.presence == PresenceKind::None && !options.lighting_tf &&
                    options.refraction == RefractionMode::None;
  if (!fold) {
    physical().render_into(img, tf, camera, options, stats);
    return;
  }
  RenderOptions o = options;
  for (float& x : o.isovalues) x = float((double(x) - v.intercept()) / v.slope());
  render_stored(img, tf.on_stored_axis(v.slope(), v.intercept()), camera, o, stats);
}

// A sheared grid (direction matrix not orthonormal: no rigid frame,
// render/grid_placement.h): the lattice in index space (IndexLattice), so
// every scheme, per-channel tau and the surface models (on the central-
// difference gradient mapped by A^-T: light/affine_shade.h) render it as
// they render axis-aligned grids; the clip region in index coordinates.
void GridRenderer::render_placed(Image& img, const TransferFunction& tf, const Camera& camera,
                                 const RenderOptions& options, RenderStats* stats) const {
  const Volume& v = *m_volume;
  const GridFrame f = decode_options(options, v);
  // (Isosurfaces and refraction take any gradient estimator: they
  // differentiate the index-unit samples, render_placed_traced.)
  const bool traced = !f.isovalues.empty() || f.refraction != RefractionMode::None;
  const char* what = f.classify != Classification::Post          ? "classify pre (a grey tau per voxel)"
                     : f.presence.kind == PresenceKind::Contour  ? "contour presence (a table over the volume)"
                     : halo(f.interpolation) > 0                 ? "the cubic filters"
                     : f.shading.model == ShadingModel::Vicinity ? "vicinity shading"
                     : options.shadow_volume                     ? "light volumes"
                     : !traced && f.gradient != GradientEstimator::Central
                         ? "gradient estimators other than central (but with isosurfaces and refraction)"
                         : nullptr;
  if (what)
    fail(v.source(), std::string("a sheared grid (direction matrix not orthonormal) renders emission-absorption of "
                                 "the 1D and 2D TFs (post-classified, trilinear or nearest, every scheme, the "
                                 "surface models, iso and boundary presence and lighting TFs on central-difference "
                                 "gradients), exact isosurfaces, refraction, the projections and the scattering "
                                 "estimators; not ") +
                         what + " (rotations and flips take every model: render/grid_placement.h)");
  if (traced) {
    render_placed_traced(img, f, tf, camera, options, stats);
    return;
  }
  const bool shaded = f.shading.model != ShadingModel::None;
  // The sample's terms (light/shade.h SurfaceTerms) read the gradient.
  const bool surface =
      shaded || f.tf2d || f.presence.kind != PresenceKind::None || options.lighting_tf || f.shading.silhouette > 0;
  if (tf.extinction() && f.tf2d)
    fail("tf",
         "per-channel tau ([value, r, g, b, tau_r, tau_g, tau_b]): a 2D TF replaces the 1D TF and its per-channel "
         "tau");
  if (tf.extinction() && surface) {
    // Per-channel tau under a surface model: each channel's grey TF.
    render_channels(img, tf, options, stats,
                    [&](Image& im, const TransferFunction& t, const RenderOptions& o, RenderStats* st) {
                      render_stored(im, t, camera, o, st);
                    });
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (stats) *stats = {};
  FrameCounters c;
  const Affine3 a = index_to_world(), w2i = world_to_index();
  const ClipRegion world_clip = decode_clip(options), clip = world_clip.in_frame(a);
  LatticeJob<IndexLattice> job;
  job.ea = f.ea;
  job.ea.march.clip = clip.active() ? &clip : nullptr;
  const auto mask = f.tf2d ? tf2d_mask(*options.tf2d, f.interpolation, c) : tf_mask(tf, f.interpolation, c);
  const auto& d = v.geometry().dims;
  job.lattice = {mask->view(), {Vec3(0, 0, 0), Vec3(float(d[0] - 1), float(d[1] - 1), float(d[2] - 1))}, w2i};
  ShadingSetup shading = f.shading;
  std::shared_ptr<const BrdfTable> tables[2];
  std::shared_ptr<const Environment> env;
  if (shaded) m_tables.bind(shading, options, tables, env);
  Presence presence = f.presence;
  if (presence.kind == PresenceKind::Boundary && !(presence.g_ref > 0)) presence.g_ref = placed_max_gradient();
  SampleCount total;
  const CentreCamera cam{camera.view()};
  auto draw = [&](const auto& cls) {
    using Cls = std::remove_cvref_t<decltype(cls)>;
    const LatticeEaEstimator<AnyScheme, Cls, LatticeJob<IndexLattice>> est{&cls, &job, f.jitter};
    render_ea_frame(f.stop, f.width, f.height, f.threads, img, stats, image_tiles(cam, est, f.seed, f.threads, total));
  };
  std::unique_lock<std::mutex> maj_lock(m_maj_mutex, std::defer_lock);
  if (shaded && shading.shadows) maj_lock.lock();  // the shadow medium's majorants
  with_interpolation(f.interpolation, [&](auto itag) {
    constexpr Interpolation I = decltype(itag)::value;
    if (surface) {
      const GridView<float> g = float_view();
      auto cls = affine_shaded<GridMedium<float, I>>(PostClassifier<float, I>{g, tf.view()}, shading, a, w2i);
      const Vec3 sp = v.geometry().spacing;
      bind_sampled_terms(cls.terms, options, presence, std::fmin(sp.x, std::fmin(sp.y, sp.z)));
      GridMedium<float, I> shadow;
      if (shading.shadows) {
        shadow = grid_medium<float, I>(g, tf, f.threads);
        shadow.clip = world_clip;  // the cut-away medium casts no shadow
        cls.shadow = &shadow;
        cls.shadow_dt = f.ea.march.dt;
      }
      draw(cls);
      return;
    }
    if (tf.extinction()) {
      // Per-channel tau reads float32 samples, as on axis-aligned grids
      // (draw_chromatic): one instance per filter, not per dtype.
      draw(ChromaticClassifier<PostClassifier<float, I>>{{float_view(), tf.view()}, tf.extinction()->view()});
      return;
    }
    with_dtype(v.dtype(), [&](auto tag) {
      using T = decltype(tag);
      draw(PostClassifier<T, I>{v.view<T>(), tf.view()});
    });
  });
  frame_stats(stats, t0, total.samples, img);
  if (stats) {
    stats->empty_space_builds = c.masks_built;
    stats->empty_space_seconds = c.mask_seconds;
  }
}

float GridRenderer::placed_max_gradient() const {
  std::lock_guard<std::mutex> lock(m_placed_grad_mutex);
  if (!(m_placed_grad_max > 0)) {
    // Once per volume: the largest |A^-T g| over the grid points, g the
    // central differences per index axis (one-sided at the faces), as the
    // shading's gradient is taken.
    GridView<float> g = float_view();
    g.origin = Vec3(0, 0, 0);
    g.spacing = g.inv_spacing = Vec3(1, 1, 1);
    const Affine3 inv = world_to_index();
    const Affine3 nt = inv.linear_transpose();
    const size_t rows = size_t(g.ny) * size_t(g.nz);
    std::vector<float> row_max(rows, 0.0f);
    parallel_for(rows, 0, [&](size_t r) {
      const int j = int(r % size_t(g.ny)), k = int(r / size_t(g.ny));
      float m = 0;
      for (int i = 0; i < g.nx; ++i)
        m = std::fmax(m, length(nt.linear(grid_gradient(g, i, j, k, GradientEstimator::Central))));
      row_max[r] = m;
    });
    float m = 0;
    for (float x : row_max) m = std::fmax(m, x);
    m_placed_grad_max = m > 0 ? m : 1.0f;
  }
  return m_placed_grad_max;
}

void GridRenderer::render_placed_traced(Image& img, const GridFrame& f, const TransferFunction& tf,
                                        const Camera& camera, const RenderOptions& options, RenderStats* stats) const {
  if (tf.extinction())
    fail("tf",
         "per-channel tau ([value, r, g, b, tau_r, tau_g, tau_b]) with exact isosurfaces or refraction: not on "
         "sheared grids");
  const auto t0 = std::chrono::steady_clock::now();
  if (stats) *stats = {};
  FrameCounters c;
  const Affine3 a = index_to_world(), w2i = world_to_index();
  // The samples in index units (origin 0, spacing 1): the tracers' voxels,
  // whose gradient source differentiates per index axis.
  GridView<float> g = float_view();
  g.origin = Vec3(0, 0, 0);
  g.spacing = g.inv_spacing = Vec3(1, 1, 1);
  const VoxelFrame frame = VoxelFrame::placed(a, w2i, m_volume->geometry().dims.data(), decode_clip(options));
  GradientSource grad;
  grad.mode = GradientSource::Mode::OnTheFly;
  grad.grid = g;
  grad.estimator = f.gradient;
  ShadingSetup shading = f.shading;
  std::shared_ptr<const BrdfTable> tables[2];
  std::shared_ptr<const Environment> env;
  m_tables.bind(shading, options, tables, env);
  LatticeJob<IndexLattice> job;  // (the tracers read the background)
  job.ea = f.ea;
  const auto iso = iso_mask(f.isovalues, c);
  SampleCount total;
  const CentreCamera cam{camera.view()};
  auto draw = [&](const auto& tr) {
    const TracerEstimator<std::remove_cvref_t<decltype(tr)>, LatticeJob<IndexLattice>> est{&tr, &job};
    render_ea_frame(f.stop, f.width, f.height, f.threads, img, stats, image_tiles(cam, est, f.seed, f.threads, total));
  };
  if (f.refraction != RefractionMode::None) {
    const auto mc_tf = tf_mask(tf, Interpolation::Trilinear, c);
    draw(refraction_tracer(f, shading, tf, g, frame, grad, iso->view(), mc_tf->view()));
  } else {
    IsoSurfaceTracer tr;
    tr.grid = g;
    tr.frame = frame;
    tr.tf = tf.view();
    tr.mc = iso->view();
    tr.iso = f.isovalues.data();
    tr.niso = int32_t(f.isovalues.size());
    tr.opacity = f.iso_opacity;
    tr.shaded = shading.model != ShadingModel::None;
    tr.shading = shading;
    tr.grad = grad;
    tr.ert_threshold = f.ea.front_to_back ? f.ea.ert_threshold : 0.0f;
    draw(tr);
  }
  frame_stats(stats, t0, total.samples, img);
  if (stats) {
    stats->empty_space_builds = c.masks_built;
    stats->empty_space_seconds = c.mask_seconds;
  }
}

void GridRenderer::render_stored(Image& img, const TransferFunction& tf, const Camera& camera,
                                 const RenderOptions& options, RenderStats* stats) const {
  const Volume& v = *m_volume;
  if (is_projection(options.estimator)) {
    render_projection(img, tf, camera, options, stats);
    return;
  }
  if (options.estimator != EstimatorKind::Emission) {
    render_scattering(img, tf, camera, options, stats);
    return;
  }
  if (!v.geometry().axis_aligned() && !orthonormal(v.geometry().direction)) {
    render_placed(img, tf, camera, options, stats);  // sheared: through the grid medium
    return;
  }
  GridFrame f = decode_options(options, v);
  if (tf.extinction()) {
    // Per-channel tau: the unshaded 1D TF composites each channel in one pass
    // (draw_chromatic); what composites one grey tau renders each channel's
    // grey TF (render/channel_split.h).
    if (options.tf2d)
      fail("tf",
           "per-channel tau ([value, r, g, b, tau_r, tau_g, tau_b]): a 2D TF replaces the 1D TF and its per-channel "
           "tau");
    if (f.beyond_unshaded_1d(options)) {
      render_channels(img, tf, options, stats,
                      [&](Image& im, const TransferFunction& t, const RenderOptions& o, RenderStats* st) {
                        render_stored(im, t, camera, o, st);
                      });
      return;
    }
  }
  // Tabulated BRDFs and the environment, bound into f.shading (refraction's
  // sky and the isosurfaces' shading read them too).
  std::shared_ptr<const BrdfTable> tables[2];
  std::shared_ptr<const Environment> env;
  m_tables.bind(f.shading, options, tables, env);
  GridJob job;
  job.camera = camera.view();
  // A rotated or flipped grid: the frame in its own axes
  // (render/grid_placement.h), where it is axis-aligned.
  std::vector<Light> env_lights;
  // The clip region (world) in the same frame, where the lattice march and
  // the shadow rays cut each ray to it (MarchSetup::clip, bind_shadows).
  f.clip = decode_clip(options);
  if (!v.geometry().axis_aligned()) {
    const GridPlacement place(v.geometry());
    job.camera = place.camera(job.camera);
    place.enter(f.shading, env_lights);
    f.clip = f.clip.in_frame(place.local_to_world());
  }
  job.width = f.width;
  job.height = f.height;
  job.samples = f.samples;
  job.threads = f.threads;
  job.seed = f.seed;
  job.jitter = f.jitter;
  job.ea = f.ea;
  job.ea.march.clip = f.clip.active() ? &f.clip : nullptr;
  job.lattice.box = v.bounds();
  const GridView<uint8_t> geom = v.view<uint8_t>();
  job.lattice.origin = geom.origin;
  job.lattice.inv_spacing = geom.inv_spacing;

  const auto t0 = std::chrono::steady_clock::now();
  if (stats) *stats = {};
  FrameCounters c;
  // One estimator (a classifier or a tracer) over the frame, under the
  // frame's scheme (AnyScheme reads job.ea.scheme): the emission-absorption
  // frame of render/passes.h over the grid's tiles.
  auto draw = [&](const auto& cls) {
    c.samples = render_ea_frame(f.stop, f.width, f.height, f.threads, img, stats,
                                [&](uint32_t first, uint32_t count, Image& im, Progress* progress) {
                                  GridJob j = job;
                                  j.first_sample = first;
                                  j.samples = int(count);
                                  return render_grid_tiles<AnyScheme>(cls, j, im, progress);
                                });
  };
  if (tf.extinction())
    draw_chromatic(f, job, tf, draw, c);
  else if (f.refraction != RefractionMode::None)
    draw_refraction(f, job, tf, draw, c);
  else if (!f.isovalues.empty())
    draw_isosurfaces(f, job, tf, draw, c);
  else if (f.classify == Classification::Post)
    draw_post(f, job, tf, options, draw, c);
  else
    draw_pre(f, job, tf, draw);
  frame_stats(stats, t0, c.samples, img);
  if (stats) {
    stats->gradient_bytes = c.gradient_bytes;
    stats->gradient_seconds = c.gradient_seconds;
    stats->empty_space_builds = c.masks_built;
    stats->empty_space_seconds = c.mask_seconds;
    stats->culled_pixels = job.active.culled(f.width, f.height);  // (after the timing)
  }
}

template <class Draw>
void GridRenderer::draw_chromatic(const GridFrame& f, GridJob& job, const TransferFunction& tf, const Draw& draw,
                                  FrameCounters& c) const {
  const auto mc = tf_mask(tf, f.interpolation, c);  // grey tau: the channels' maximum
  job.lattice.empty = mc->view();
  job.active = active_pixels(job, m_volume->view<uint8_t>());
  job.packets = false;
  const GridView<float> g = float_view();
  with_any_interpolation(f.interpolation, [&](auto itag) {
    constexpr Interpolation I = decltype(itag)::value;
    const ChromaticClassifier<PostClassifier<float, I>> cls{{g, tf.view()}, tf.extinction()->view()};
    draw(cls);
  });
}

// Refraction (render/grid_refraction.h): whole bent paths per ray, every
// pixel traced (paths may leave toward the sky from anywhere).
template <class Draw>
void GridRenderer::draw_refraction(const GridFrame& f, GridJob& job, const TransferFunction& tf, const Draw& draw,
                                   FrameCounters& c) const {
  const auto mc = iso_mask(f.isovalues, c);
  job.lattice.empty = mc->view();
  job.active = {f.shading.env.on() ? PixelRect{0, 0, f.width, f.height}
                                   : project_box(job.camera, job.lattice.box, f.width, f.height)};
  const GridView<float> g = float_view();
  const auto mc_tf = tf_mask(tf, Interpolation::Trilinear, c);
  const GradientSource grad = gradient_source(f, g, true, c);  // grad n, or the interfaces' normals
  const VoxelFrame frame = VoxelFrame::of(g, job.ea.march.clip);
  draw(refraction_tracer(f, f.shading, tf, g, frame, grad, job.lattice.empty, mc_tf->view()));
}

// Exact isosurfaces (render/grid_iso.h).
template <class Draw>
void GridRenderer::draw_isosurfaces(const GridFrame& f, GridJob& job, const TransferFunction& tf, const Draw& draw,
                                    FrameCounters& c) const {
  const auto mc = iso_mask(f.isovalues, c);
  job.lattice.empty = mc->view();
  job.ea.march.skip_empty = true;  // the tracer walks the mask; active pixels from the occupied box
  job.active = active_pixels(job, m_volume->view<uint8_t>());
  const bool shaded = f.shading.model != ShadingModel::None;
  IsoSurfaceTracer tr;
  tr.grid = float_view();
  tr.frame = VoxelFrame::of(tr.grid, job.ea.march.clip);
  tr.tf = tf.view();
  tr.mc = job.lattice.empty;
  tr.iso = f.isovalues.data();
  tr.niso = int32_t(f.isovalues.size());
  tr.opacity = f.iso_opacity;
  tr.shaded = shaded;
  tr.shading = f.shading;
  tr.grad = gradient_source(f, tr.grid, f.needs_gradient, c);
  tr.ert_threshold = f.ea.front_to_back ? f.ea.ert_threshold : 0.0f;
  draw(tr);
}

// Post-classification: the packet kernel on trilinear samples of any type
// (integers converted in registers), the shaded and cubic kernels, the scalar
// kernel on any dtype.
template <class Draw>
void GridRenderer::draw_post(const GridFrame& f, GridJob& job, const TransferFunction& tf, const RenderOptions& options,
                             const Draw& draw, FrameCounters& c) const {
  const Volume& v = *m_volume;
  const auto mc = f.tf2d ? tf2d_mask(*options.tf2d, f.interpolation, c) : tf_mask(tf, f.interpolation, c);
  job.lattice.empty = mc->view();
  job.active = active_pixels(job, v.view<uint8_t>());
  const bool cubic = halo(f.interpolation) > 0;
  job.packets = f.simd && m_packets_ok && !f.surface && !cubic;
  if (f.surface || cubic) {
    draw_shaded(f, job, tf, options, draw, c);
    return;
  }
  with_dtype(v.dtype(), [&](auto tag) {
    using T = decltype(tag);
    with_interpolation(f.interpolation, [&](auto itag) {
      constexpr Interpolation I = decltype(itag)::value;
      const PostClassifier<T, I> post{v.view<T>(), tf.view()};
      draw(post);
    });
  });
}

// Shading, presence, the 2D and lighting TFs, silhouettes (survey §3) and
// the cubic filters, on float32 samples.
template <class Draw>
void GridRenderer::draw_shaded(const GridFrame& f, GridJob& job, const TransferFunction& tf,
                               const RenderOptions& options, const Draw& draw, FrameCounters& c) const {
  const Volume& v = *m_volume;
  const GridView<uint8_t> geom = v.view<uint8_t>();
  const bool shaded = f.shading.model != ShadingModel::None;
  const ShadingSetup& shading = f.shading;
  // Shading on the packet kernel: a model with a lane form, precomputed
  // gradients (one word per grid point, indexed like the samples), and
  // nothing else that reads the gradient. It reads the samples as they are
  // stored, so it needs no float copy.
  // Or central differences on the fly, computed in lanes from the samples
  // as stored (central_gradient_lanes): asked for, or chosen by auto for
  // integer volumes above the halves' limit, whose 4-byte codes would be
  // 4x the samples' bytes and read from memory at every lit sample
  // (ch2better: 141 MB against 35 MB); the differences read the
  // neighbourhood of the samples the frame reads anyway.
  const bool lane_model = f.simd && m_packets_ok && shaded && shading_has_lanes(shading) && !f.tf2d &&
                          f.presence.kind == PresenceKind::None && !options.lighting_tf &&
                          f.interpolation == Interpolation::Trilinear && f.needs_gradient;
  GradientSource::Mode mode = f.gradient_mode;
  if (lane_model && f.gradient == GradientEstimator::Central && mode == GradientSource::Mode::Stored &&
      options.gradient_storage == GradientStorage::Auto && v.dtype() != DType::F32 &&
      v.sample_count() > kHalfGradientMaxSamples)
    mode = GradientSource::Mode::OnTheFly;
  // (cell: the derivative of the trilinear blend, from the corners that the
  // packet has loaded for the value: light/shade_lanes.h's term at no load.)
  const bool packet_shading =
      lane_model && (mode == GradientSource::Mode::Stored || mode == GradientSource::Mode::Cell ||
                     (mode == GradientSource::Mode::OnTheFly && f.gradient == GradientEstimator::Central));
  if (packet_shading) {
    GridView<float> geometry = v.view<float>();
    geometry.data = nullptr;  // the gradients' geometry; no float samples read
    GradientSource grad = gradient_source(f, geometry, mode == GradientSource::Mode::Stored, c);
    grad.mode = mode;
    job.packets = true;
    with_dtype(v.dtype(), [&](auto tag) {
      using T = decltype(tag);
      const PostClassifier<T, Interpolation::Trilinear> post{v.view<T>(), tf.view()};
      const PacketShadedClassifier<T> cls{{post, grad, {shading}, geom.origin, geom.spacing}};
      draw(cls);
    });
    return;
  }
  const GridView<float> g = float_view();
  const GradientSource grad = gradient_source(f, g, f.needs_gradient, c);
  Presence presence = f.presence;
  if (presence.kind == PresenceKind::Boundary && !(presence.g_ref > 0)) presence.g_ref = max_gradient(f.gradient);
  std::vector<uint8_t> contour;
  if (presence.kind == PresenceKind::Contour) {
    // Kraus' table over the data range, 256 bins.
    presence.contour = make_contour_table(contour, presence.value, m_ranges.lo_min(), m_ranges.hi_max());
  }
  // --shadows: the grid medium's per-TF majorants and light volumes are
  // cached under this lock, held for the frame.
  std::unique_lock<std::mutex> maj_lock(m_maj_mutex, std::defer_lock);
  if (shading.shadows) maj_lock.lock();
  with_any_interpolation(f.interpolation, [&](auto itag) {
    constexpr Interpolation I = decltype(itag)::value;
    const PostClassifier<float, I> post{g, tf.view()};
    auto run = [&](const auto& cls) { draw(cls); };
    if (!f.surface) {
      run(post);  // a cubic filter, unshaded
      return;
    }
    ShadedClassifier<PostClassifier<float, I>> s{post, grad, {shading}, geom.origin, geom.spacing};
    s.terms.lit = shaded;
    const Vec3 sp = v.geometry().spacing;
    bind_sampled_terms(s.terms, options, presence, std::fmin(sp.x, std::fmin(sp.y, sp.z)));
    if (shading.model == ShadingModel::Vicinity) s.vicinity = vicinity(options.vicinity_radius);
    s.half_dt = 0.5f * f.ea.march.dt;
    GridShadows<I> sh;
    if (shading.shadows) {
      bind_shadows(sh, g, tf, shading, options.shadow_volume, f);
      s.shadows = &sh;
    }
    run(s);
  });
}

namespace {
// A clip region's planes as numbers (a light volume's cache key).
std::vector<float> clip_key(const ClipRegion& c) {
  std::vector<float> k;
  for (int32_t i = 0; i < c.n; ++i) k.insert(k.end(), {c.normal[i].x, c.normal[i].y, c.normal[i].z, c.d[i]});
  return k;
}
}  // namespace

// --shadows: the grid medium for the transmittance march, and with
// --shadow-volume each directional light's light volume (cached per TF and
// direction). Caller holds m_maj_mutex.
template <Interpolation I>
void GridRenderer::bind_shadows(GridShadows<I>& sh, const GridView<float>& g, const TransferFunction& tf,
                                const ShadingSetup& shading, bool use_volumes, const GridFrame& f) const {
  sh.medium = grid_medium<float, I>(g, tf, f.threads, local_to_index());  // the frame's points
  sh.medium.clip = f.clip;                                                // the cut-away medium casts no shadow
  sh.dt = f.ea.march.dt;
  if (!use_volumes) return;
  if (m_light_volumes.size() + size_t(shading.lights.n) > 16) m_light_volumes.clear();
  for (int32_t i = 0; i < shading.lights.n; ++i) {
    const Light& li = shading.lights.light[i];
    if (li.kind != LightKind::Directional) continue;
    const LightVolumeEntry* e = nullptr;
    const std::vector<float> clip = clip_key(f.clip);
    for (const LightVolumeEntry& c : m_light_volumes)
      if (c.points == tf.points() && c.dir == li.v && c.clip == clip) e = &c;
    if (!e) {
      m_light_volumes.push_back(
          {tf.points(), li.v, light_volume(g, tf.view(), -li.v, f.threads, f.clip.active() ? &f.clip : nullptr), clip});
      e = &m_light_volumes.back();
    }
    sh.volume_dir[sh.nvolumes] = li.v;
    sh.volume[sh.nvolumes++] = e->T.data();
  }
}

// Pre-classification: tau and C = tau c at every grid point, interpolated.
// The classified grid depends on the TF only, so it is kept for the next
// frame with the same TF.
template <class Draw>
void GridRenderer::draw_pre(const GridFrame& f, GridJob& job, const TransferFunction& tf, const Draw& draw) const {
  const Volume& v = *m_volume;
  std::lock_guard<std::mutex> lock(m_pre_mutex);
  if (!m_pre || m_pre->points != tf.points() || m_pre->premultiplied != tf.premultiplied()) {
    m_pre.reset();  // the old table's memory goes before the new one's
    const MemoryScope scope(v.source(), "its pre-classified volume (--classify pre)");
    auto pre = std::make_unique<PreClassified>();
    pre->points = tf.points();
    pre->premultiplied = tf.premultiplied();
    pre->voxels.resize(v.sample_count());  // every voxel written below
    const auto& d = v.geometry().dims;
    const size_t slice = size_t(d[0]) * size_t(d[1]);
    OpticalVoxel* out = pre->voxels.data();
    const TransferFunctionView tfv = tf.view();
    with_dtype(v.dtype(), [&](auto tag) {
      using T = decltype(tag);
      const T* p = v.view<T>().data;
      parallel_for(size_t(d[2]), f.threads, [&](size_t k) {
        for (size_t i = k * slice; i < (k + 1) * slice; ++i) {
          const Optical o = tfv(float(p[i]));
          out[i] = {o.tau, o.C.x, o.C.y, o.C.z};
        }
      });
    });
    const OpticalVoxel* vp = out;
    pre->macrocells = Macrocells(
        static_cast<int>(d[0]), static_cast<int>(d[1]), static_cast<int>(d[2]),
        [vp](size_t i) { return vp[i].tau + vp[i].r + vp[i].g + vp[i].b; },
        [&](size_t n, auto&& fn) { parallel_for(n, f.threads, fn); });
    pre->macrocells.classify([](float, float hi) { return hi == 0.0f; });
    m_pre = std::move(pre);
  }
  const GridView<uint8_t> geom = v.view<uint8_t>();
  job.lattice.empty = m_pre->macrocells.view();
  job.active = active_pixels(job, geom);
  with_interpolation(f.interpolation, [&](auto itag) {
    constexpr Interpolation I = decltype(itag)::value;
    const PreClassifier<I> cls{geom, m_pre->voxels.data()};
    draw(cls);
  });
}

Image render(const Volume& volume, const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
             RenderStats* stats) {
  // A non-owning shared_ptr: the caller keeps `volume` alive for the call.
  GridRenderer r(std::shared_ptr<const Volume>(std::shared_ptr<const Volume>(), &volume), options.threads);
  return r.render(tf, camera, options, stats);
}

}  // namespace optivol

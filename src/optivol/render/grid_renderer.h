// Host side of rendering a regular grid: validates options, builds the
// per-volume macrocell ranges once (cached across frames), then per frame the
// empty mask and, for pre-classification, the classified voxels, and runs the
// tiles on the CPU backend.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "optivol/core/affine.h"
#include "optivol/field/volume.h"
#include "optivol/image.h"
#include "optivol/light/shade.h"
#include "optivol/light/shading_options.h"
#include "optivol/medium/grid_medium.h"
#include "optivol/optics/classify.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render.h"
#include "optivol/render/camera.h"
#include "optivol/render/emission_absorption.h"
#include "optivol/render/grid_tiles.h"
#include "optivol/render/passes.h"
#include "optivol/traverse/macrocell.h"

namespace optivol {

// Options decoded to the enums the kernels use; throws optivol::Error naming
// the bad option.
struct GridFrame {
  Interpolation interpolation = Interpolation::Trilinear;
  Classification classify = Classification::Post;
  EmissionAbsorptionSetup ea;
  int width = 0, height = 0, samples = 1, threads = 0;
  EaStop stop;  // the sample count, or the progressive film's stopping rules
  uint64_t seed = 0;
  bool jitter = true;
  bool simd = true;
  ShadingSetup shading;
  // The clip region in the frame the lattice marches in (core/clip.h; the
  // world's mapped through a rigid placement): the march and the shadow
  // rays' medium cut to it.
  ClipRegion clip;
  GradientEstimator gradient = GradientEstimator::Central;
  GradientSource::Mode gradient_mode = GradientSource::Mode::Stored;
  GradientEncoding gradient_encoding = GradientEncoding::Auto;  // of the stored volume
  Presence presence;
  bool tf2d = false;
  // Something reads the gradient or the scalar's neighbourhood (shading,
  // presence, the 2D TF, silhouettes): the scalar kernel on float32 samples.
  bool surface = false;
  bool needs_gradient = false;  // the gradient itself (not phase functions or vicinity alone)
  // Exact isosurface mode (render/grid_iso.h) when not empty.
  std::vector<float> isovalues;
  float iso_opacity = 1;
  // Refraction (render/grid_refraction.h); the index TF's points
  // (continuous), the regions' indices (snell).
  RefractionMode refraction = RefractionMode::None;
  std::vector<float> index_value, index_n, region_n;
  int refraction_depth = 6;
  // The first thing this frame asks for beyond unshaded emission-absorption
  // of the 1D TF, post-classified (what per-channel tau composites in one
  // pass and sheared grids take), named for an error; null when none.
  const char* beyond_unshaded_1d(const RenderOptions& o) const {
    return classify != Classification::Post     ? "classify pre (a grey tau per voxel)"
           : surface                            ? "shading, presence, tf2d or silhouettes"
           : !isovalues.empty()                 ? "isosurfaces"
           : refraction != RefractionMode::None ? "refraction"
           : o.lighting_tf                      ? "a lighting TF"
                                                : nullptr;
  }
};
GridFrame decode_options(const RenderOptions& o, const Volume& v);

class GridRenderer {
 public:
  explicit GridRenderer(std::shared_ptr<const Volume> volume, int threads = 0);
  // The per-volume preparation's time (the macrocell value ranges), which
  // every first frame of a volume pays (--stats setup_seconds).
  double setup_seconds() const { return m_setup_seconds; }
  Image render(const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
               RenderStats* stats = nullptr) const;
  // The same into `out`, reusing its storage when the size matches (frame
  // loops). The TF and the isovalues are in the data's values: for a
  // rescaled volume (Volume::slope, intercept) they fold onto the stored
  // samples' axis (no float copy), except where a model reads values or
  // gradient magnitudes in the data's units otherwise (a 2D or lighting TF,
  // presence, refraction) or the slope is negative: those frames render a
  // float copy of the data's values, made once.
  void render_into(Image& out, const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
                   RenderStats* stats = nullptr) const;
  const Volume& volume() const { return *m_volume; }
  // The index-to-world placement: origin + D diag(spacing) index.
  Affine3 index_to_world() const;

 private:
  // Per-frame counters of an emission frame.
  struct FrameCounters {
    uint64_t samples = 0, gradient_bytes = 0;
    double gradient_seconds = 0;
    uint32_t masks_built = 0;
    double mask_seconds = 0;
  };
  // The emission frame's parts (render/grid_renderer.cpp): each builds its
  // classifier or tracer and hands it to draw(scheme, estimator).
  template <class Draw>
  void draw_refraction(const GridFrame& f, GridJob& job, const TransferFunction& tf, const Draw& draw,
                       FrameCounters& c) const;
  template <class Draw>
  void draw_isosurfaces(const GridFrame& f, GridJob& job, const TransferFunction& tf, const Draw& draw,
                        FrameCounters& c) const;
  template <class Draw>
  void draw_post(const GridFrame& f, GridJob& job, const TransferFunction& tf, const RenderOptions& options,
                 const Draw& draw, FrameCounters& c) const;
  template <class Draw>
  void draw_shaded(const GridFrame& f, GridJob& job, const TransferFunction& tf, const RenderOptions& options,
                   const Draw& draw, FrameCounters& c) const;
  template <class Draw>
  void draw_chromatic(const GridFrame& f, GridJob& job, const TransferFunction& tf, const Draw& draw,
                      FrameCounters& c) const;
  template <class Draw>
  void draw_pre(const GridFrame& f, GridJob& job, const TransferFunction& tf, const Draw& draw) const;
  template <Interpolation I>
  void bind_shadows(GridShadows<I>& sh, const GridView<float>& g, const TransferFunction& tf,
                    const ShadingSetup& shading, bool use_volumes, const GridFrame& f) const;
  // The shading normal's source: the estimator's volume, on the fly, or the
  // B-spline derivative (the stored volume only when `need`).
  GradientSource gradient_source(const GridFrame& f, const GridView<float>& g, bool need, FrameCounters& c) const;
  // Empty masks (traverse/macrocell.h) per classification, cached by the
  // content they depend on (a kind, the reconstruction's ranges, the TF's
  // points, the 2D TF's primitives or the isovalues): a frame with an
  // unchanged TF builds none, so it touches nothing that grows with the
  // volume; a new one is built in parallel (counted in c.masks_built).
  std::shared_ptr<const EmptyMask> tf_mask(const TransferFunction& tf, Interpolation interp, FrameCounters& c) const;
  std::shared_ptr<const EmptyMask> tf2d_mask(const TransferFunction2D& tf, Interpolation interp,
                                             FrameCounters& c) const;
  // The macrocells whose scalar range holds one of the isovalues are not empty.
  std::shared_ptr<const EmptyMask> iso_mask(const std::vector<float>& isovalues, FrameCounters& c) const;
  template <class Pred>
  std::shared_ptr<const EmptyMask> cached_mask(const std::string& key, const Macrocells& r, Pred is_zero,
                                               FrameCounters& c) const;
  mutable std::mutex m_mask_mutex;
  mutable std::vector<std::pair<std::string, std::shared_ptr<const EmptyMask>>> m_masks;  // most recent last
  // render_into on the stored samples' axis (tf and options in its units).
  void render_stored(Image& out, const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
                     RenderStats* stats) const;
  // The renderer over the rescaled volume's float copy of its values (built
  // on first use).
  const GridRenderer& physical() const;
  mutable std::mutex m_physical_mutex;
  mutable std::unique_ptr<GridRenderer> m_physical;
  // Emission-absorption of a sheared grid (direction matrix not orthonormal:
  // no rigid frame, render/grid_placement.h) on its lattice in index space
  // (IndexLattice, render/lattice_ea.h).
  void render_placed(Image& out, const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
                     RenderStats* stats) const;
  // Its exact isosurfaces and refraction: the tracers of the axis-aligned
  // grids on the index-unit samples, rays mapped by A^-1 and gradients by
  // A^-T (VoxelFrame::placed, render/grid_iso.h).
  void render_placed_traced(Image& out, const GridFrame& f, const TransferFunction& tf, const Camera& camera,
                            const RenderOptions& options, RenderStats* stats) const;
  // Its largest world gradient magnitude (boundary presence's default
  // reference), found once.
  float placed_max_gradient() const;
  mutable std::mutex m_placed_grad_mutex;
  mutable float m_placed_grad_max = 0;
  // The projections, MIP, MinIP and average (render/projection.h), through
  // the grid medium, which reads the full affine (render/grid_scattering.cpp).
  void render_projection(Image& out, const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
                         RenderStats* stats) const;
  // The scattering estimators (render/grid_scattering.cpp).
  void render_scattering(Image& out, const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
                         RenderStats* stats) const;
  // Per-macrocell majorants of tau for the last TF (cached).
  mutable std::mutex m_maj_mutex;
  mutable std::vector<TfPoint> m_maj_points;
  mutable Interpolation m_maj_interp = Interpolation::Trilinear;
  mutable std::vector<float> m_majorant, m_minorant;  // per macrocell: tau's maximum and least over its range
  const std::vector<float>& majorants(const TransferFunction& tf, Interpolation interp, int threads) const;
  // index_to_world()'s inverse; an Error naming the volume when it is singular.
  Affine3 world_to_index() const;
  // The emission frame's points (the grid axis-aligned at its origin, with its
  // spacing) to index space.
  Affine3 local_to_index() const;
  // The grid medium (medium/grid_medium.h) over samples g placed by the
  // volume's affine, with tf's macrocell majorants for I and tf's grey tau as
  // its optics (callers with emission replace them). Caller holds m_maj_mutex.
  // `to_index` maps the points the medium is asked about to index space: the
  // world (world_to_index(), by default) or the emission frame's
  // (local_to_index(): render/grid_placement.h).
  template <class T, Interpolation I>
  GridMedium<T, I> grid_medium(GridView<T> g, const TransferFunction& tf, int threads,
                               const std::optional<Affine3>& to_index = std::nullopt) const {
    GridMedium<T, I> m;
    m.grid = g;
    m.world_to_index = to_index ? *to_index : world_to_index();
    m.majorant = majorants(tf, I, threads).data();
    // A grey TF's minorants bound sigma_t below (per-channel tau: the grey
    // tau is the channels' maximum, no lower bound of each).
    m.minorant = tf.extinction() ? nullptr : m_minorant.data();
    const Macrocells& mc = ranges(I);
    m.mx = mc.mx();
    m.my = mc.my();
    m.mz = mc.mz();
    m.optics.tf = tf.view();
    return m;
  }
  // --shadow-volume: light volumes (light/light_volume.h) per TF and light
  // direction, cached (caller holds m_maj_mutex; pointers stay valid for the frame).
  struct LightVolumeEntry {
    std::vector<TfPoint> points;
    Vec3 dir;
    std::vector<float> T;
    std::vector<float> clip;  // the clip region's planes (in the frame) it was built for
  };
  mutable std::vector<LightVolumeEntry> m_light_volumes;
  std::shared_ptr<const Volume> m_volume;
  Macrocells m_ranges;  // scalar ranges per macrocell (TF-independent)
  double m_setup_seconds = 0;
  // The same for the cubic filters (B-spline, Catmull–Rom: a halo and a
  // widened range), built on first use.
  mutable std::mutex m_cubic_mutex;
  mutable std::unique_ptr<Macrocells> m_cubic_ranges[2];
  const Macrocells& ranges(Interpolation i) const;
  // The samples as float32 (the volume, or its float copy): the shaded and
  // cubic kernels read these.
  GridView<float> float_view() const;
  ShadingCache m_tables;  // tabulated BRDFs/BTDFs of the last sources
  // Vicinity shading's unoccluded fractions for `radius` (cached).
  mutable std::mutex m_vicinity_mutex;
  mutable std::shared_ptr<std::vector<float, BulkAllocator<float>>> m_vicinity;
  mutable int m_vicinity_radius = 0;
  GridView<float> vicinity(int radius) const;
  // The largest gradient magnitude of the estimator's volume (1 if flat).
  float max_gradient(GradientEstimator e) const;
  // float32 copy of integer-typed samples for the kernels that read floats,
  // made by float_view() on first use (null until then, and for float32).
  mutable std::mutex m_float_mutex;
  mutable std::shared_ptr<std::vector<float, BulkAllocator<float>>> m_float_copy;
  bool m_packets_ok = false;  // the volume is addressable with 32-bit lane indices
  // Pre-classified grid of the last TF (recomputed when the TF changes).
  struct PreClassified {
    std::vector<TfPoint> points;
    bool premultiplied = false;
    std::vector<OpticalVoxel, BulkAllocator<OpticalVoxel>> voxels;
    Macrocells macrocells;
  };
  mutable std::mutex m_pre_mutex;
  mutable std::unique_ptr<PreClassified> m_pre;
  // World-unit gradients at the grid points for the last estimator and
  // encoding (field/gradient.h), built on the first shaded frame.
  mutable std::mutex m_grad_mutex;
  mutable std::shared_ptr<std::vector<uint32_t, BulkAllocator<uint32_t>>> m_grad;  // every word written
  mutable bool m_grad_compact = false;
  mutable float m_grad_scale = 1;
  mutable float m_grad_max = 0;  // the largest stored gradient's magnitude (max_gradient; 0: not found yet)
  mutable GradientEstimator m_grad_estimator = GradientEstimator::Central;

 public:
  // The gradient volume (built if needed; `seconds` gets the time spent
  // building it, 0 when cached); for tests and tools. Auto: 8-byte halves up
  // to kHalfGradientMaxSamples, 4-byte codes above (field/gradient.h).
  GradientView gradients(GradientEstimator e, double* seconds = nullptr,
                         GradientEncoding encoding = GradientEncoding::Auto) const;
};

}  // namespace optivol

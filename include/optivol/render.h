// Public facade: render a regular grid with the emission-absorption model.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <typeinfo>
#include <vector>

#include "optivol/image.h"
#include "optivol/modes.h"

namespace optivol {

class Volume;
class TransferFunction;
class TransferFunction2D;
struct Camera;

// The render options, one struct per component that declares them
// (util/params.h): each part's keys are declared once, beside the code that
// reads them, and fill that part; RenderOptions is all of them.

// The image (scene/params.cpp): size, background, the mesh field to render.
struct ImageOptions {
  int width = 512;
  int height = 512;
  std::array<float, 3> background{0, 0, 0};
  std::string field;  // meshes: point or cell field to render (empty: the first)
};

// The film (render/film.cpp): samples per pixel and the progressive
// stopping rules besides `samples` (a time budget in seconds, a target RMS
// standard error; 0: unused), whether to fill RenderStats::error_image, a
// scale of the developed image, the progress bar.
struct FilmOptions {
  int samples = 1;  // samples per pixel (jitter + averaging)
  uint64_t seed = 0;
  double time_limit = 0;
  float target_error = 0;
  bool error_image = false;
  float exposure = 1;
  bool progress = false;  // progress bar on stderr for renders over a second
};

// Integration (render/pick.cpp): the scheme, reconstruction and marching.
struct IntegrationOptions {
  // Grids: riemann | exact | taylor (survey §2.2–2.3), default exact. Meshes:
  // constant | linear | preintegrated | gauss | riemann | exact (§2.3–2.5),
  // default linear. auto: the default for the data. Every mode is an enum
  // with its names in optivol/modes.h (set from a name: decoded there, once).
  Mode<SchemeChoice> scheme = SchemeChoice::Auto;
  Mode<Interpolation> interpolation = Interpolation::Trilinear;
  Mode<Classification> classify = Classification::Post;
  Mode<Order> order = Order::FrontToBack;
  float step = 0;               // world units; <= 0: half the smallest spacing
  float ert_threshold = 1e-3f;  // early ray termination when T < this (front to back); 0 = off
  bool empty_space_skipping = true;
  bool jitter = true;  // jittered ray start, from (pixel, sample, seed)
  int threads = 0;     // 0: all cores
  bool simd = true;    // CPU packet kernel where it applies (same image within float rounding)
  // Tetrahedral meshes (issue 3).
  Mode<MeshMethod> method = MeshMethod::Raycast;  // raycast (cell traversal) | projected (projected tetrahedra)
  int gauss_points = 4;                           // scheme gauss: Gauss–Legendre nodes per segment
  int preint_size = 128;                          // scheme preintegrated: scalar samples per axis
  int preint_lengths = 64;                        // and length samples
  // The clip region (issue 14; core/clip.h): a crop box X0,X1,Y0,Y1,Z0,Z1 in
  // world units (empty: none) and planes "NX,NY,NZ,D", each keeping the
  // data where n . x + D >= 0.
  std::vector<float> crop;
  std::vector<std::string> clip_planes;
};

// Local illumination (light/shading_options.cpp; grids, post-classification,
// and meshes).
struct ShadingOptions {
  Mode<ShadingChoice> shading = ShadingChoice::None;  // none | lambert | phong | blinn-phong ...
  std::vector<std::string> lights;  // headlight | directional:DX,DY,DZ[:I] | point:X,Y,Z[:I]; none: a headlight
  // Grids: central | forward | sobel | zucker-hummel | regression | bspline |
  // cell (the trilinear reconstruction's derivative); meshes: cell | vertex
  // (least squares); auto: central, cell.
  Mode<GradientChoice> gradient = GradientChoice::Auto;
  Mode<GradientStorage> gradient_storage = GradientStorage::Auto;  // auto | precomputed | on-the-fly | half | compact
  float kd = 0.8f, ks = 0.2f, shininess = 32.0f;
  float glow = 0.15f;          // fraction of the unlit source term kept (c_g)
  bool shadows = false;        // lights attenuated by the medium's transmittance (survey §4.2)
  bool shadow_volume = false;  // grids: directional lights' shadows from a light volume, not a march per sample
  Mode<Microfacet> microfacet = Microfacet::GGX;  // cook-torrance: ggx | beckmann
  float roughness = 0.3f, f0 = 0.04f;
  float g = 0.0f;  // hg, schlick: anisotropy (mean cosine)
  // shading brdf-table: the tabulated source (lambert | phong | blinn-phong |
  // cook-torrance | hanrahan-krueger | merl:PATH), the BTDF for light from
  // behind (none | lambert | hanrahan-krueger), theta samples (4x in phi),
  // the Hanrahan–Krueger layer's optical thickness, Lambertian transmittance.
  std::string brdf = "cook-torrance", btdf = "none";
  int brdf_samples = 12;
  float layer_tau = 1.0f, kt = 0.5f;
  // Environment-map lighting: a lat-long PFM (z up) and its scale.
  std::string environment;
  float environment_intensity = 1;
  // Non-photorealistic: silhouette enhancement of opacity k_ss (0: off) and
  // its exponent (grids).
  float silhouette = 0, silhouette_exponent = 4;
  int vicinity_radius = 4;  // shading vicinity: occluder search, in samples
  // Lum & Ma's lighting transfer function (grids, surface models) and its
  // sampling distance along the gradient (world units; 0: smallest spacing).
  std::shared_ptr<const TransferFunction2D> lighting_tf;
  float lighting_tf_distance = 0;
};

// Surfaces (light/shading_options.cpp): presence, the 2D TF, isosurfaces.
struct SurfaceOptions {
  // Surface presence (Levoy): none | iso | boundary; the isovalue f_v and
  // half-thickness r (world units; 0: the smallest spacing) of iso, the
  // gradient magnitude g_ref of boundary (0: the volume's largest), and
  // whether presence also scales the opacity.
  Mode<PresenceKind> presence = PresenceKind::None;
  float presence_value = 0, presence_width = 0, presence_gradient = 0;
  bool presence_opacity = false;
  // A 2D transfer function in (value, |gradient|); replaces the TF (grids).
  std::shared_ptr<const TransferFunction2D> tf2d;
  std::vector<float> isovalues;  // opaque or semi-transparent isosurfaces, in ray order
  float iso_opacity = 1.0f;      // opacity of each isosurface
};

// Refraction (light/shading_options.cpp; survey §3.4): none | continuous
// (rays bent by the index field n(f(x)), the ray equation) | snell
// (interfaces at the isovalues, Fresnel-weighted reflection and refraction).
// continuous: [[value, n], ...] ascending in value, piecewise linear; snell:
// the index of each region below, between and above the sorted isovalues;
// the interface events at which both branches are followed.
struct RefractionOptions {
  Mode<RefractionMode> refraction = RefractionMode::None;
  std::vector<std::array<float, 2>> refraction_index;
  std::vector<float> refraction_indices;
  int refraction_depth = 6;
};

// The estimator (render/scattering_render.cpp; issue 12): emission
// (emission-absorption and every local model above), path (unbiased Monte
// Carlo solution of survey eq. 5–6) or single (shadowed single scattering,
// survey §4.2). Scattering estimators: the largest number of scattering
// events per path; the phase function (isotropic | hg | schlick | rayleigh |
// lambert-sphere | double-hg, with g, or g1, g2 and hg_weight); the emission
// TF's scale; light sampling (mis | nee | phase).
struct EstimatorOptions {
  Mode<EstimatorKind> estimator = EstimatorKind::Emission;
  int max_depth = 64;
  Mode<PhaseKind> phase = PhaseKind::Isotropic;
  float g1 = 0, g2 = 0, hg_weight = 0.5f;
  float emission_scale = 1;
  Mode<LightSampling> light_sampling = LightSampling::Mis;
};

struct RenderOptions : ImageOptions,
                       FilmOptions,
                       IntegrationOptions,
                       ShadingOptions,
                       SurfaceOptions,
                       RefractionOptions,
                       EstimatorOptions {};

// The part of `o` of type Part (a declared key's options: util/params.h).
// Null when Part is not a part of RenderOptions.
void* render_options_part(RenderOptions& o, const std::type_info& part);

struct RenderStats {
  double seconds = 0;    // render time, loading excluded
  uint64_t samples = 0;  // field samples taken
  uint64_t rays = 0;
  uint64_t ties = 0;          // meshes: exit-face sign patterns resolved by rounding order
  uint64_t aborted_rays = 0;  // meshes: rays stopped by the walk's step guard (0 on valid meshes)
  // Shaded grids: bytes of the precomputed gradient volume (0 on the fly) and
  // the seconds this frame spent building it (0 when cached).
  uint64_t gradient_bytes = 0;
  double gradient_seconds = 0;
  // Grids: empty-space masks this frame built (0 when the TF's were cached)
  // and the seconds that took; a mask is built once per TF.
  uint32_t empty_space_builds = 0;
  double empty_space_seconds = 0;
  // Grids: pixels culled (their rays cannot meet the medium: render/camera.h,
  // PixelCoverage) and not traced.
  uint64_t culled_pixels = 0;
  // Scattering estimators: samples per pixel taken, the film's RMS standard
  // error (render/film.h), non-finite samples dropped, and the standard-error
  // image when RenderOptions::error_image is set.
  int samples_per_pixel = 0;
  double std_error = 0;
  uint64_t non_finite = 0;
  std::shared_ptr<Image> error_image;
  double samples_per_second() const { return seconds > 0 ? double(samples) / seconds : 0; }
};

// Throws optivol::Error on invalid options.
Image render(const Volume& volume, const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
             RenderStats* stats = nullptr);

}  // namespace optivol

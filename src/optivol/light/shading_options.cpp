#include "optivol/light/shading_options.h"

#include <cmath>
#include <cstdio>

#include "optivol/error.h"
#include "optivol/light/shading_params.h"
#include "optivol/optics/transfer_function_2d.h"

namespace optivol {

Presence decode_presence(const RenderOptions& o, float default_width) {
  Presence p;
  p.kind = o.presence;
  if (!std::isfinite(o.presence_value)) fail("presence_value", "must be finite");
  if (!(o.presence_width >= 0 && o.presence_width < 1e30f)) fail("presence_width", "must be >= 0 (0: the spacing)");
  if (!(o.presence_gradient >= 0 && o.presence_gradient < 1e30f))
    fail("presence_gradient", "must be >= 0 (0: the volume's largest gradient magnitude)");
  p.value = o.presence_value;
  p.width = o.presence_width > 0 ? o.presence_width : default_width;
  p.g_ref = o.presence_gradient;  // 0: resolved per frame from the gradients
  p.opacity = o.presence_opacity;
  return p;
}

void check_lighting_tf(const RenderOptions& o, const ShadingSetup& s) {
  if (!o.lighting_tf) return;
  if (s.model == ShadingModel::None || s.use_phase || s.model == ShadingModel::Gooch ||
      s.model == ShadingModel::Vicinity || s.model == ShadingModel::BrdfTable)
    fail("lighting_tf", "weights kd and ks: it needs a surface model (lambert, phong, blinn-phong, cook-torrance)");
  if (!o.isovalues.empty()) fail("lighting_tf", "not with exact isosurfaces");
  if (!(o.lighting_tf_distance >= 0 && o.lighting_tf_distance < 1e30f))
    fail("lighting_tf_distance", "must be >= 0 (0: the default distance)");
}

RefractionSetup decode_refraction(const RenderOptions& o) {
  RefractionSetup r;
  r.mode = o.refraction;
  if (r.mode == RefractionMode::None) {
    if (!o.refraction_index.empty()) fail("refraction_index", "needs refraction continuous");
    if (!o.refraction_indices.empty()) fail("refraction_indices", "needs refraction snell");
    return r;
  }
  if (o.shading != ShadingChoice::None || o.tf2d || o.presence != PresenceKind::None || o.silhouette > 0 ||
      o.lighting_tf)
    fail("refraction",
         "refraction integrates emission and absorption (the 1D TF) along bent paths: not with shading, tf2d, "
         "presence, silhouette or a lighting TF");
  if (o.refraction_depth < 0 || o.refraction_depth > 16) fail("refraction_depth", "must be in [0, 16]");
  r.depth = o.refraction_depth;
  auto check_n = [](const char* k, float n) {
    if (!(n > 0 && n <= 100)) fail(k, "a refractive index must be in (0, 100], got " + std::to_string(n));
  };
  const std::vector<float>& iso = o.isovalues;
  if (r.mode == RefractionMode::Continuous) {
    if (!o.refraction_indices.empty()) fail("refraction_indices", "belongs to refraction snell, not continuous");
    if (!iso.empty()) fail("isovalues", "refraction continuous has no interfaces: not with isovalues");
    if (o.refraction_index.empty() || o.refraction_index.size() > 4096)
      fail("refraction_index", "refraction continuous needs the index TF, 1 to 4096 [value, n] points");
    for (size_t i = 0; i < o.refraction_index.size(); ++i) {
      const float v = o.refraction_index[i][0];
      if (!std::isfinite(v)) fail("refraction_index", "values must be finite");
      if (i > 0 && !(v >= o.refraction_index[i - 1][0]))
        fail("refraction_index", "values must be ascending (point " + std::to_string(i) + ")");
      check_n("refraction_index", o.refraction_index[i][1]);
      r.index_value.push_back(v);
      r.index_n.push_back(o.refraction_index[i][1]);
    }
  } else {
    if (!o.refraction_index.empty()) fail("refraction_index", "belongs to refraction continuous, not snell");
    if (iso.empty()) fail("isovalues", "refraction snell needs the interfaces: one or more isovalues");
    for (size_t i = 1; i < iso.size(); ++i)
      if (!(iso[i] > iso[i - 1]))
        fail("isovalues", "refraction snell needs ascending isovalues (the regions between them)");
    if (o.refraction_indices.size() != iso.size() + 1)
      fail("refraction_indices", "refraction snell needs one index per region: " + std::to_string(iso.size() + 1) +
                                     " for " + std::to_string(iso.size()) + " isovalue(s), got " +
                                     std::to_string(o.refraction_indices.size()));
    for (float n : o.refraction_indices) check_n("refraction_indices", n);
    r.region_n = o.refraction_indices;
  }
  return r;
}

ShadingSetup decode_shading(const RenderOptions& o) {
  ShadingSetup s;
  // Surface models (on the gradient) and phase functions (§3.3).
  const ShadingChoice sm = o.shading;
  switch (sm) {
    case ShadingChoice::None: s.model = ShadingModel::None; break;
    case ShadingChoice::Lambert: s.model = ShadingModel::Lambert; break;
    case ShadingChoice::Phong: s.model = ShadingModel::Phong; break;
    case ShadingChoice::BlinnPhong: s.model = ShadingModel::BlinnPhong; break;
    case ShadingChoice::CookTorrance: s.model = ShadingModel::CookTorrance; break;
    case ShadingChoice::BrdfTable: s.model = ShadingModel::BrdfTable; break;
    case ShadingChoice::Gooch: s.model = ShadingModel::Gooch; break;
    case ShadingChoice::Vicinity: s.model = ShadingModel::Vicinity; break;
    default: {
      // A phase function: the shaded path on, the phase function decides.
      const PhaseFunction ph[5] = {PhaseFunction::Isotropic, PhaseFunction::HenyeyGreenstein, PhaseFunction::Schlick,
                                   PhaseFunction::Rayleigh, PhaseFunction::LambertSphere};
      s.model = ShadingModel::Lambert;
      s.use_phase = true;
      s.phase = ph[int(sm) - int(ShadingChoice::Isotropic)];
    }
  }
  if (!(o.g > -1 && o.g < 1)) fail("g", "the phase function's anisotropy g must be in (-1, 1)");
  s.g = o.g;
  if (!(o.kd >= 0 && o.ks >= 0 && o.kd + o.ks <= 1.0f + 1e-6f))
    fail("kd", "kd and ks must be >= 0 with kd + ks <= 1 (energy conservation)");
  if (!(o.shininess >= 0 && o.shininess <= 1e4f)) fail("shininess", "must be in [0, 10000]");
  if (!(o.glow >= 0 && o.glow <= 1e3f)) fail("glow", "must be in [0, 1000]");
  if (!(o.roughness > 0 && o.roughness <= 1)) fail("roughness", "must be in (0, 1]");
  if (!(o.f0 >= 0 && o.f0 <= 1)) fail("f0", "must be in [0, 1]");
  s.brdf = {o.kd, o.ks, o.shininess, o.microfacet, o.roughness, o.f0};
  s.glow = o.glow;
  if (!(o.silhouette >= 0 && o.silhouette <= 1e3f)) fail("silhouette", "must be in [0, 1000]");
  if (!(o.silhouette_exponent > 0 && o.silhouette_exponent <= 1e3f))
    fail("silhouette_exponent", "must be in (0, 1000]");
  s.silhouette = o.silhouette;
  s.silhouette_exponent = o.silhouette_exponent;
  s.lights = make_light_set(o.lights, "lights");
  if (o.shadows) {
    // survey §4.2: the medium between a sample and each light attenuates it.
    if (s.model == ShadingModel::None)
      fail("shadows", "shadows attenuate the lights of a shading model: give --shading (or --estimator single)");
    if (s.model == ShadingModel::Vicinity)
      fail("shadows", "vicinity shading is an occlusion model of its own, without lights to shadow");
    if (o.tf2d || o.presence_opacity || o.silhouette > 0)
      fail("shadows",
           "shadow rays see the medium of the 1D TF: not with a 2D TF, presence_opacity or silhouettes, which change "
           "the extinction along the eye ray only");
    if (!o.isovalues.empty() || o.refraction != RefractionMode::None)
      fail("shadows", "shadows attenuate the volume's local shading: not with exact isosurfaces or refraction");
    s.shadows = true;
  }
  if (o.shadow_volume && !o.shadows) fail("shadow_volume", "is a way of computing shadows: give shadows (--shadows)");
  return s;
}

void bind_sampled_terms(SurfaceTerms& t, const RenderOptions& o, const Presence& presence, float min_spacing) {
  t.presence = presence;
  t.use_tf2d = o.tf2d != nullptr;
  if (o.tf2d) t.tf2d = o.tf2d->view();
  if (o.lighting_tf) {
    t.use_ltf = true;
    t.ltf = o.lighting_tf->view();
    t.ltf_distance = o.lighting_tf_distance > 0 ? o.lighting_tf_distance : min_spacing;
  }
}

std::shared_ptr<const BrdfTable> ShadingCache::get(const std::string& source, bool transmission, const BrdfParams& p,
                                                   const RenderOptions& o) const {
  char key[512];
  std::snprintf(key, sizeof key, "%d|%s|%g|%g|%g|%d|%g|%g|%g|%g|%g|%d", int(transmission), source.c_str(), p.kd, p.ks,
                p.shininess, int(p.distribution), p.roughness, p.f0, o.kt, o.layer_tau, o.g, o.brdf_samples);
  std::lock_guard<std::mutex> lock(m_mutex);
  auto it = m_tables.find(key);
  if (it != m_tables.end()) return it->second;
  if (m_tables.size() > 16) m_tables.clear();
  auto t = tabulate(source, transmission, p, o.kt, o.layer_tau, o.g, o.brdf_samples, transmission ? "btdf" : "brdf");
  m_tables[key] = t;
  return t;
}

void ShadingCache::bind(ShadingSetup& s, const RenderOptions& o, std::shared_ptr<const BrdfTable> keep[2],
                        std::shared_ptr<const Environment>& env) const {
  if (!o.environment.empty()) {
    // Refracted paths see the map itself when they leave the volume.
    const bool refraction = o.refraction != RefractionMode::None;
    if ((s.model == ShadingModel::None && !refraction) || s.model == ShadingModel::Vicinity)
      fail("environment",
           "environment lighting needs a shading model that takes light (vicinity shading is lit by its own uniform "
           "sky), or refraction (the sky its paths see)");
    if (!(o.environment_intensity >= 0 && o.environment_intensity < 1e30f))
      fail("environment_intensity", "must be finite and >= 0");
    // The specular lobe's exponent: shininess, or from Cook–Torrance's
    // roughness (Beckmann–Phong correspondence s = 2 / alpha^2 - 2).
    const float shin = s.model == ShadingModel::CookTorrance
                           ? std::fmax(1.0f, 2.0f / (s.brdf.roughness * s.brdf.roughness) - 2.0f)
                           : s.brdf.shininess;
    char key[1024];
    std::snprintf(key, sizeof key, "%s|%g|%d|%g|%d", o.environment.c_str(), shin, int(s.phase), s.g, int(s.use_phase));
    std::lock_guard<std::mutex> lock(m_mutex);
    if (!m_env || m_env_key != key) {
      m_env = std::make_shared<const Environment>(o.environment, shin, s.phase, s.g, s.use_phase);
      m_env_key = key;
    }
    env = m_env;
    s.env = env->view(o.environment_intensity);
  }
  if (s.model != ShadingModel::BrdfTable) return;
  keep[0] = get(o.brdf, false, s.brdf, o);
  s.table = keep[0]->view();
  if (o.btdf != "none") {
    keep[1] = get(o.btdf, true, s.brdf, o);
    s.btdf = keep[1]->view();
  }
}

namespace {
// Array entries (util/params.h `items`): an error message, or empty.
std::string light_entry(const nlohmann::json& e) {
  if (!e.is_string()) return "entries must be strings such as \"headlight\"";
  try {
    parse_light(e.get<std::string>(), "");
  } catch (const Error& err) {
    return err.what();
  }
  return "";
}
std::string pair_entry(const nlohmann::json& e) {
  return e.is_array() && e.size() == 2 && e[0].is_number() && e[1].is_number()
             ? ""
             : "entries must be [value, n] pairs of numbers";
}
}  // namespace

std::vector<ParamSpec> shading_params() {
  using P = ParamSpec;
  using ListForm = ParamSpec::ListForm;
  (void)ListForm::Numbers;
  return in_group(
      {
          member_param(P{"shading", ParamType::Choice, "none",
                         "local illumination (survey §3): the source term tau c becomes tau c (glow + sum of the light "
                         "each light's reflection model returns)"},
                       "--shading", &ShadingOptions::shading),
          listed(items(member_param(P{"lights", ParamType::Array, "[\"headlight\"]",
                                      "light strings: headlight, directional:DX,DY,DZ[:I] (travel direction), "
                                      "point:X,Y,Z[:I] (at most 8)"},
                                    "--light", &ShadingOptions::lights),
                       kMaxLights, light_entry),
                 ListForm::Repeated),
          member_param(
              P{"gradient", ParamType::Choice, "central (grids), cell (meshes)",
                "gradient estimator for the shading normal (survey §3.1); grids: central, forward, sobel, "
                "zucker-hummel, regression, bspline, cell (the derivative of the trilinear reconstruction in the "
                "sample's cell: on the fly, no memory, first order); meshes: cell (each tet's own, exact for the "
                "linear interpolant) or vertex (least-squares vertex gradients, interpolated)"},
              "--gradient", &ShadingOptions::gradient),
          member_param(
              P{"gradient_storage", ParamType::Choice, "auto",
                "precomputed: a gradient volume built once per estimator, 8 bytes per sample (half precision) up to 16 "
                "Mi "
                "samples and 4 bytes (a quantized normal and magnitude) above; half, compact: the one or the other "
                "whatever the size; on-the-fly: the estimator at the cell's 8 grid points per sample (no memory); "
                "auto: "
                "precomputed, but central differences on the fly in SIMD lanes (no memory) for integer volumes above "
                "16 Mi samples shaded on the packet kernel, and bspline on the fly"},
              "--gradient-storage", &ShadingOptions::gradient_storage),
          member_param(P{"kd", ParamType::Number, "0.8", "diffuse reflectance (kd + ks <= 1)", 0, 1}, "--kd",
                       &ShadingOptions::kd),
          member_param(P{"ks", ParamType::Number, "0.2", "specular reflectance (phong, blinn-phong)", 0, 1}, "--ks",
                       &ShadingOptions::ks),
          member_param(P{"shininess", ParamType::Number, "32", "specular exponent", 0, 1e4}, "--shininess",
                       &ShadingOptions::shininess),
          member_param(P{"glow", ParamType::Number, "0.15", "fraction of the unlit source term kept (c_g)", 0, 1e3},
                       "--glow", &ShadingOptions::glow),
          member_param(
              P{"shadows", ParamType::Bool, "false",
                "each light attenuated by the medium's transmittance from the sample to it (survey §4.2; a march at "
                "the step); an environment map then lights every model as its 32 median-cut lights, each shadowed "
                "(a march per light and sample)"},
              "--shadows", &ShadingOptions::shadows),
          member_param(
              P{"shadow_volume", ParamType::Bool, "false",
                "with shadows, on grids: each directional light's transmittance at the grid points, propagated "
                "slice by slice once per TF and light, then one trilinear lookup per sample (about a voxel of blur "
                "at shadow edges) instead of a march per sample"},
              "--shadow-volume", &ShadingOptions::shadow_volume),
          member_param(P{"microfacet", ParamType::Choice, "ggx", "cook-torrance: microfacet distribution"},
                       "--microfacet", &ShadingOptions::microfacet),
          member_param(P{"roughness", ParamType::Number, "0.3", "cook-torrance: microfacet roughness alpha", 1e-4, 1},
                       "--roughness", &ShadingOptions::roughness),
          member_param(P{"f0", ParamType::Number, "0.04",
                         "cook-torrance: Fresnel reflectance at normal incidence (Schlick)", 0, 1},
                       "--f0", &ShadingOptions::f0),
          member_param(
              P{"g", ParamType::Number, "0", "hg, schlick: phase-function anisotropy (mean cosine)", -0.999, 0.999},
              "--g", &ShadingOptions::g),
          member_param(
              path_param(
                  P{"brdf", ParamType::String, "cook-torrance",
                    "shading brdf-table: the tabulated BRDF: lambert, phong, blinn-phong, cook-torrance (with kd, ks, "
                    "...), "
                    "hanrahan-krueger (layer of albedo kd, optical thickness layer_tau, HG g) or merl:PATH (a measured "
                    "MERL "
                    "binary)"},
                  "merl:"),
              "--brdf", &ShadingOptions::brdf),
          member_param(P{"btdf",
                         ParamType::Choice,
                         "none",
                         "shading brdf-table: transmission for light from behind the surface (tabulated the same way)",
                         -1e300,
                         1e300,
                         {"none", "lambert", "hanrahan-krueger"}},
                       "--btdf", &ShadingOptions::btdf),
          member_param(
              P{"brdf_samples", ParamType::Integer, "12",
                "shading brdf-table: theta samples of the hemisphere (4x as many in phi; n x n table entries)", 2, 16},
              "--brdf-samples", &ShadingOptions::brdf_samples),
          member_param(
              P{"layer_tau", ParamType::Number, "1", "hanrahan-krueger: optical thickness of the layer", 1e-6, 1e6},
              "--layer-tau", &ShadingOptions::layer_tau),
          member_param(P{"kt", ParamType::Number, "0.5", "btdf lambert: diffuse transmittance", 0, 1}, "--kt",
                       &ShadingOptions::kt),
          member_param(
              path_param(P{"environment", ParamType::String, "(none)",
                           "environment-map lighting: a latitude-longitude PFM or EXR of radiance (z up, row 0 at +z), "
                           "prefiltered "
                           "into diffuse, specular and phase lobes (lambert, phong, blinn-phong, cook-torrance, phase "
                           "functions)"}),
              "--environment", &ShadingOptions::environment),
          member_param(
              P{"environment_intensity", ParamType::Number, "1", "scale of the environment's radiance", 0, 1e30},
              "--environment-intensity", &ShadingOptions::environment_intensity),
          reader_param(
              P{"lighting_tf", ParamType::PathOrObject, "(none)",
                "surface models: Lum & Ma's lighting transfer function (meshes: the values found by point location): "
                "{\"distance\": d, \"primitives\": "
                "[shapes of tf2d in the (f_low, f_high) plane of the values at +-d along the gradient, each with "
                "\"diffuse\" and \"specular\" weights]}"},
              "--lighting-tf"),
          member_param(
              P{"vicinity_radius", ParamType::Integer, "4",
                "shading vicinity: how far (samples; meshes: mean edges) a denser neighbour occludes (Stewart)", 1, 64},
              "--vicinity-radius", &ShadingOptions::vicinity_radius),
          member_param(
              P{"silhouette", ParamType::Number, "0",
                "silhouette enhancement k_ss: opacity times 1 + k_ss (1 - |n.v|)^k_se (Ebert & Rheingans)", 0, 1e3},
              "--silhouette", &ShadingOptions::silhouette),
          member_param(P{"silhouette_exponent", ParamType::Number, "4", "silhouette exponent k_se", 1e-6, 1e3},
                       "--silhouette-exponent", &ShadingOptions::silhouette_exponent),
      },
      "local illumination (survey §3)");
}

std::vector<ParamSpec> surface_params() {
  using P = ParamSpec;
  using ListForm = ParamSpec::ListForm;
  (void)ListForm::Numbers;
  return in_group(
      {
          member_param(
              P{"presence", ParamType::Choice, "none",
                "surface presence: shading applies in proportion to it; iso (Levoy): a shell around presence_value, "
                "boundary (Levoy): gradient magnitude / presence_gradient, contour (Kraus): 1 on the steps whose end "
                "values straddle presence_value (a 2D table lookup)"},
              "--presence", &SurfaceOptions::presence),
          member_param(P{"presence_value", ParamType::Number, "0", "presence iso: the isovalue f_v", -1e30, 1e30},
                       "--presence-value", &SurfaceOptions::presence_value),
          member_param(
              P{"presence_width", ParamType::Number, "0",
                "presence iso: half-thickness r of the shell, world units (0: the smallest spacing; meshes: the mean "
                "edge)",
                0, 1e30},
              "--presence-width", &SurfaceOptions::presence_width),
          member_param(P{"presence_gradient", ParamType::Number, "0",
                         "presence boundary: gradient magnitude of full presence (0: the volume's largest)", 0, 1e30},
                       "--presence-gradient", &SurfaceOptions::presence_gradient),
          member_param(P{"presence_opacity", ParamType::Bool, "false",
                         "presence also scales tau and C (Levoy's opacity formulas themselves)"},
                       "--presence-opacity", &SurfaceOptions::presence_opacity),
          listed(
              items(member_param(
                        P{"isovalues", ParamType::Array, "[]",
                          "isosurfaces at these values in the TF colour (at most 8), shaded with the shading model; "
                          "meshes: "
                          "exact "
                          "in each linear tet, inside the volume integral; grids: the exact crossings of the trilinear "
                          "interpolant (a cubic per cell), rendered as surfaces alone"},
                        "--iso,--isovalue", &SurfaceOptions::isovalues),
                    8, number_entry),
              ListForm::Numbers),
          member_param(P{"iso_opacity", ParamType::Number, "1", "opacity of each isosurface", 0, 1}, "--iso-opacity",
                       &SurfaceOptions::iso_opacity),
      },
      "surfaces: presence and isosurfaces (survey §2.5, §3.1)");
}

std::vector<ParamSpec> refraction_params() {
  using P = ParamSpec;
  using ListForm = ParamSpec::ListForm;
  (void)ListForm::Numbers;
  return in_group(
      {
          member_param(
              P{"refraction", ParamType::Choice, "none",
                "refraction (survey §3.4; meshes: method raycast): continuous bends rays in the index field n(f(x)) "
                "by "
                "the ray "
                "equation d/ds(n dx/ds) = grad n (leapfrog steps of length step); snell makes the isovalues "
                "interfaces between regions of constant index, with Fresnel-weighted reflection and refraction. The "
                "volume is integrated (emission-absorption, 1D TF) along the bent paths; paths leaving the volume see "
                "the environment map, or the background"},
              "--refraction", &RefractionOptions::refraction),
          listed(items(member_param(P{"refraction_index", ParamType::Array, "(required by continuous)",
                                      "refraction continuous: the index as a transfer function, [[value, n], ...] "
                                      "ascending in value, "
                                      "piecewise linear, clamped outside"},
                                    "--refraction-index", &RefractionOptions::refraction_index),
                       size_t(-1), pair_entry),
                 ListForm::Pairs),
          listed(items(member_param(P{"refraction_indices", ParamType::Array, "(required by snell)",
                                      "refraction snell: the index of each region, [n_0, ..., n_k] for k ascending "
                                      "isovalues (n_0 below the "
                                      "first)"},
                                    "--refraction-indices", &RefractionOptions::refraction_indices),
                       size_t(-1), number_entry),
                 ListForm::Numbers),
          member_param(
              P{"refraction_depth", ParamType::Integer, "6",
                "refraction snell: interface events at which both the reflected and the refracted path are followed; "
                "beyond, the likelier one carries the whole weight",
                0, 16},
              "--refraction-depth", &RefractionOptions::refraction_depth),
      },
      "refraction (survey §3.4)");
}

}  // namespace optivol

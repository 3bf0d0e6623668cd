#include "optivol/scene/params.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render.h"

namespace optivol {

namespace {
using nlohmann::json;
using ListForm = ParamSpec::ListForm;

// A render key with its flag, filled into RenderOptions::*member by type.
template <class T>
ParamSpec opt(ParamSpec p, const char* flag, T RenderOptions::*member) {
  p.flag = flag;
  p.assign = [member](void* o, const json& j) { static_cast<RenderOptions*>(o)->*member = j.get<T>(); };
  return p;
}
// A mode key: its choices are the mode's names (optivol/modes.h), decoded
// into the enum once, here, at load.
template <class E>
ParamSpec opt(ParamSpec p, const char* flag, Mode<E> RenderOptions::*member) {
  p.flag = flag;
  p.type = ParamType::Choice;
  p.choices = Mode<E>::names();
  p.assign = [member](void* o, const json& j) {
    static_cast<RenderOptions*>(o)->*member = Mode<E>(j.get<std::string>());
  };
  return p;
}
// A render key with its flag that the scene loader reads itself (paths
// resolved against the scene file, files to load, derived fields).
ParamSpec cli(ParamSpec p, const char* flag, ListForm list = ListForm::Numbers) {
  p.flag = flag;
  p.list = list;
  return p;
}

std::vector<ComponentSpec> make_components() {
  using P = ParamSpec;
  std::vector<ComponentSpec> c;
  c.push_back(
      {"render",
       "Scene file keys (optivol render SCENE.json); command-line flags override them. Relative paths are "
       "relative to the scene file.",
       {
           cli(P{"volume", ParamType::String, "(required)",
                 "volume file: a grid (.json raw sidecar, .nrrd/.nhdr, .nii/.nii.gz, .mha/.mhd, .vti, .vtk) or a "
                 "mesh (.vtu, .vtk UNSTRUCTURED_GRID, .ex2/.exo, .dx); see 'optivol formats'"},
               "--volume"),
           opt(P{"shading", ParamType::Choice, "none",
                 "local illumination (survey §3): the source term tau c becomes tau c (glow + sum of the light "
                 "each light's reflection model returns)"},
               "--shading", &RenderOptions::shading),
           opt(P{"silhouette", ParamType::Number, "0",
                 "silhouette enhancement k_ss: opacity times 1 + k_ss (1 - |n.v|)^k_se (Ebert & Rheingans)", 0, 1e3},
               "--silhouette", &RenderOptions::silhouette),
           cli(P{"lighting_tf", ParamType::PathOrObject, "(none)",
                 "surface models: Lum & Ma's lighting transfer function (meshes: the values found by point location): "
                 "{\"distance\": d, \"primitives\": "
                 "[shapes of tf2d in the (f_low, f_high) plane of the values at +-d along the gradient, each with "
                 "\"diffuse\" and \"specular\" weights]}"},
               "--lighting-tf"),
           opt(P{"vicinity_radius", ParamType::Integer, "4",
                 "shading vicinity: how far (samples; meshes: mean edges) a denser neighbour occludes (Stewart)", 1,
                 64},
               "--vicinity-radius", &RenderOptions::vicinity_radius),
           opt(P{"silhouette_exponent", ParamType::Number, "4", "silhouette exponent k_se", 1e-6, 1e3},
               "--silhouette-exponent", &RenderOptions::silhouette_exponent),
           cli(P{"brdf", ParamType::String, "cook-torrance",
                 "shading brdf-table: the tabulated BRDF: lambert, phong, blinn-phong, cook-torrance (with kd, ks, "
                 "...), "
                 "hanrahan-krueger (layer of albedo kd, optical thickness layer_tau, HG g) or merl:PATH (a measured "
                 "MERL "
                 "binary)"},
               "--brdf"),
           cli(P{"environment", ParamType::String, "(none)",
                 "environment-map lighting: a latitude-longitude PFM or EXR of radiance (z up, row 0 at +z), "
                 "prefiltered "
                 "into diffuse, specular and phase lobes (lambert, phong, blinn-phong, cook-torrance, phase "
                 "functions)"},
               "--environment"),
           opt(P{"environment_intensity", ParamType::Number, "1", "scale of the environment's radiance", 0, 1e30},
               "--environment-intensity", &RenderOptions::environment_intensity),
           opt(P{"btdf",
                 ParamType::Choice,
                 "none",
                 "shading brdf-table: transmission for light from behind the surface (tabulated the same way)",
                 -1e300,
                 1e300,
                 {"none", "lambert", "hanrahan-krueger"}},
               "--btdf", &RenderOptions::btdf),
           opt(P{"brdf_samples", ParamType::Integer, "12",
                 "shading brdf-table: theta samples of the hemisphere (4x as many in phi; n x n table entries)", 2, 16},
               "--brdf-samples", &RenderOptions::brdf_samples),
           opt(P{"layer_tau", ParamType::Number, "1", "hanrahan-krueger: optical thickness of the layer", 1e-6, 1e6},
               "--layer-tau", &RenderOptions::layer_tau),
           opt(P{"kt", ParamType::Number, "0.5", "btdf lambert: diffuse transmittance", 0, 1}, "--kt",
               &RenderOptions::kt),
           opt(P{"g", ParamType::Number, "0", "hg, schlick: phase-function anisotropy (mean cosine)", -0.999, 0.999},
               "--g", &RenderOptions::g),
           cli(P{"lights", ParamType::Array, "[\"headlight\"]",
                 "light strings: headlight, directional:DX,DY,DZ[:I] (travel direction), point:X,Y,Z[:I] (at most 8)"},
               "--light", ListForm::Repeated),
           opt(P{"gradient", ParamType::Choice, "central (grids), cell (meshes)",
                 "gradient estimator for the shading normal (survey §3.1); grids: central, forward, sobel, "
                 "zucker-hummel, regression, bspline; meshes: cell (each tet's own, exact for the linear interpolant) "
                 "or "
                 "vertex (least-squares vertex gradients, interpolated)"},
               "--gradient", &RenderOptions::gradient),
           opt(P{"gradient_storage", ParamType::Choice, "auto",
                 "precomputed: a gradient volume (8 bytes per sample, half precision, built once per estimator); "
                 "on-the-fly: the "
                 "estimator at the cell's 8 grid points per sample (no memory); auto: precomputed, bspline on the fly"},
               "--gradient-storage", &RenderOptions::gradient_storage),
           opt(P{"kd", ParamType::Number, "0.8", "diffuse reflectance (kd + ks <= 1)", 0, 1}, "--kd",
               &RenderOptions::kd),
           opt(P{"ks", ParamType::Number, "0.2", "specular reflectance (phong, blinn-phong)", 0, 1}, "--ks",
               &RenderOptions::ks),
           opt(P{"shininess", ParamType::Number, "32", "specular exponent", 0, 1e4}, "--shininess",
               &RenderOptions::shininess),
           opt(P{"glow", ParamType::Number, "0.15", "fraction of the unlit source term kept (c_g)", 0, 1e3}, "--glow",
               &RenderOptions::glow),
           opt(P{"shadows", ParamType::Bool, "false",
                 "each light attenuated by the medium's transmittance from the sample to it (survey §4.2; a march at "
                 "the step)"},
               "--shadows", &RenderOptions::shadows),
           opt(P{"shadow_volume", ParamType::Bool, "false",
                 "with shadows, on grids: each directional light's transmittance at the grid points, propagated "
                 "slice by slice once per TF and light, then one trilinear lookup per sample (about a voxel of blur "
                 "at shadow edges) instead of a march per sample"},
               "--shadow-volume", &RenderOptions::shadow_volume),
           opt(P{"microfacet", ParamType::Choice, "ggx", "cook-torrance: microfacet distribution"}, "--microfacet",
               &RenderOptions::microfacet),
           opt(P{"roughness", ParamType::Number, "0.3", "cook-torrance: microfacet roughness alpha", 1e-4, 1},
               "--roughness", &RenderOptions::roughness),
           opt(P{"f0", ParamType::Number, "0.04", "cook-torrance: Fresnel reflectance at normal incidence (Schlick)", 0,
                 1},
               "--f0", &RenderOptions::f0),
           opt(P{"field", ParamType::String, "(the first)", "meshes: the point or cell field to render"}, "--field",
               &RenderOptions::field),
           opt(P{"method", ParamType::Choice, "raycast",
                 "meshes: raycast (cell traversal) or projected (projected tetrahedra, visibility-sorted, back to "
                 "front)"},
               "--method", &RenderOptions::method),
           cli(P{"tf", ParamType::PathOrObject, "(required unless tf2d)",
                 "transfer function: a file or an inline object (see 'optivol help tf')"},
               "--tf"),
           cli(P{"tf2d", ParamType::PathOrObject, "(none)",
                 "a 2D transfer function in (value, gradient magnitude), replacing tf (meshes: sampled per segment): "
                 "{\"primitives\": "
                 "[{\"shape\": \"rectangle\", \"value\": [v0, v1], \"gradient\": [g0, g1], \"color\": [r, g, b], "
                 "\"tau\": t}, triangle with \"vertices\", gaussian with \"center\" and \"sigma\" (cut at 3 sigma)]}"},
               "--tf2d"),
           opt(P{"presence", ParamType::Choice, "none",
                 "surface presence: shading applies in proportion to it; iso (Levoy): a shell around presence_value, "
                 "boundary (Levoy): gradient magnitude / presence_gradient, contour (Kraus): 1 on the steps whose end "
                 "values straddle presence_value (a 2D table lookup)"},
               "--presence", &RenderOptions::presence),
           opt(P{"presence_value", ParamType::Number, "0", "presence iso: the isovalue f_v", -1e30, 1e30},
               "--presence-value", &RenderOptions::presence_value),
           opt(P{"presence_width", ParamType::Number, "0",
                 "presence iso: half-thickness r of the shell, world units (0: the smallest spacing; meshes: the mean "
                 "edge)",
                 0, 1e30},
               "--presence-width", &RenderOptions::presence_width),
           opt(P{"presence_gradient", ParamType::Number, "0",
                 "presence boundary: gradient magnitude of full presence (0: the volume's largest)", 0, 1e30},
               "--presence-gradient", &RenderOptions::presence_gradient),
           opt(P{"presence_opacity", ParamType::Bool, "false",
                 "presence also scales tau and C (Levoy's opacity formulas themselves)"},
               "--presence-opacity", &RenderOptions::presence_opacity),
           cli(P{"tf_unit_distance", ParamType::Number, "1",
                 "unit distance u converting ParaView opacity a to tau = -ln(1-a)/u", 1e-12, 1e12},
               "--tf-unit-distance"),
           cli(P{"camera", ParamType::PathOrObject, "(framing the volume)",
                 "camera: a file or an inline object (see 'optivol help camera')"},
               "--camera"),
           opt(P{"scheme", ParamType::Choice,
                 "exact (grids), linear (meshes; gauss with tf2d, presence, lighting_tf or vicinity)",
                 "segment integration scheme (survey §2.2-2.5; 'optivol help NAME'); grids: riemann, exact, taylor; "
                 "meshes: constant, linear, preintegrated, gauss, riemann, exact (sub-stepped by step)"},
               "--scheme", &RenderOptions::scheme),
           opt(P{"gauss_points", ParamType::Integer, "4", "scheme gauss: Gauss-Legendre nodes per segment", 1, 16},
               "--gauss-points", &RenderOptions::gauss_points),
           opt(P{"preint_size", ParamType::Integer, "128", "scheme preintegrated: scalar samples per table axis", 2,
                 1024},
               "--preint-size", &RenderOptions::preint_size),
           opt(P{"preint_lengths", ParamType::Integer, "64", "scheme preintegrated: segment-length samples", 2, 1024},
               "--preint-lengths", &RenderOptions::preint_lengths),
           cli(P{"isovalues", ParamType::Array, "[]",
                 "isosurfaces at these values in the TF colour (at most 8), shaded with the shading model; meshes: "
                 "exact "
                 "in each linear tet, inside the volume integral; grids: the exact crossings of the trilinear "
                 "interpolant (a cubic per cell), rendered as surfaces alone"},
               "--iso,--isovalue", ListForm::Numbers),
           opt(P{"iso_opacity", ParamType::Number, "1", "opacity of each isosurface", 0, 1}, "--iso-opacity",
               &RenderOptions::iso_opacity),
           opt(P{"refraction", ParamType::Choice, "none",
                 "refraction (survey §3.4; meshes: method raycast): continuous bends rays in the index field n(f(x)) "
                 "by "
                 "the ray "
                 "equation d/ds(n dx/ds) = grad n (leapfrog steps of length step); snell makes the isovalues "
                 "interfaces between regions of constant index, with Fresnel-weighted reflection and refraction. The "
                 "volume is integrated (emission-absorption, 1D TF) along the bent paths; paths leaving the volume see "
                 "the environment map, or the background"},
               "--refraction", &RenderOptions::refraction),
           cli(P{"refraction_index", ParamType::Array, "(required by continuous)",
                 "refraction continuous: the index as a transfer function, [[value, n], ...] ascending in value, "
                 "piecewise linear, clamped outside"},
               "--refraction-index", ListForm::Pairs),
           cli(P{"refraction_indices", ParamType::Array, "(required by snell)",
                 "refraction snell: the index of each region, [n_0, ..., n_k] for k ascending isovalues (n_0 below the "
                 "first)"},
               "--refraction-indices", ListForm::Numbers),
           opt(P{"refraction_depth", ParamType::Integer, "6",
                 "refraction snell: interface events at which both the reflected and the refracted path are followed; "
                 "beyond, the likelier one carries the whole weight",
                 0, 16},
               "--refraction-depth", &RenderOptions::refraction_depth),
           opt(P{"step", ParamType::Number, "half the smallest spacing (grids), a quarter of the mean edge (meshes)",
                 "ray-marching step in world units; on meshes the sub-step of riemann and exact (0: default)", 0, 1e30},
               "--step", &RenderOptions::step),
           cli(P{"size", ParamType::Size, "[512, 512]", "image width and height in pixels", 1, 65536}, "--size"),
           opt(P{"background", ParamType::Vec3, "[0, 0, 0]", "background radiance B (linear RGB) of survey eq. 2", 0,
                 1e30},
               "--background", &RenderOptions::background),
           opt(P{"samples", ParamType::Integer, "1",
                 "samples per pixel: emission on grids: jittered ray starts through pixel centres, averaged; emission "
                 "on meshes (raycast): over 1, points jittered in the pixel (a box filter); path, single: the film's "
                 "sample count; with time_limit or target_error a cap, when above 1",
                 1, 16777216},
               "--samples", &RenderOptions::samples),
           opt(P{"estimator", ParamType::Choice, "emission",
                 "emission: emission-absorption with every local model (survey §2-3); path: unbiased Monte Carlo "
                 "solution of eq. 5-6 (delta tracking, NEE + phase sampling by MIS, Russian roulette); single: "
                 "shadowed single scattering (survey §4.2). In path and single the TF colour is the single-scattering "
                 "albedo and tau the extinction"},
               "--estimator", &RenderOptions::estimator),
           opt(P{"max_depth", ParamType::Integer, "64",
                 "path: the most scattering events per path (64: Russian roulette ends nearly every path of an "
                 "albedo below 1 sooner; albedo-1 media need long paths, and 64 bounds the cost of a stuck one)",
                 0, 100000},
               "--max-depth", &RenderOptions::max_depth),
           opt(P{"time_limit", ParamType::Number, "0",
                 "stop after the film's pass that crosses this many seconds (0: none); the sample count then "
                 "depends on the machine",
                 0, 1e9},
               "--time-limit", &RenderOptions::time_limit),
           opt(P{"target_error", ParamType::Number, "0",
                 "stop once the RMS over pixels of the standard error of the mean (channel-averaged) "
                 "is at most this, checked after each pass from 8 samples per pixel (0: none)",
                 0, 1e30},
               "--target-error", &RenderOptions::target_error),
           opt(P{"exposure", ParamType::Number, "1", "path, single: scale of the developed image", 0, 1e30},
               "--exposure", &RenderOptions::exposure),
           opt(P{"phase", ParamType::Choice, "isotropic",
                 "path, single: the phase function (g: hg, schlick; double-hg: g1, g2, hg_weight)"},
               "--phase", &RenderOptions::phase),
           opt(P{"g1", ParamType::Number, "0", "double-hg: the first lobe's g", -0.999, 0.999}, "--g1",
               &RenderOptions::g1),
           opt(P{"g2", ParamType::Number, "0", "double-hg: the second lobe's g", -0.999, 0.999}, "--g2",
               &RenderOptions::g2),
           opt(P{"hg_weight", ParamType::Number, "0.5", "double-hg: the first lobe's weight", 0, 1}, "--hg-weight",
               &RenderOptions::hg_weight),
           opt(P{"emission_scale", ParamType::Number, "1", "path, single: scale of the TF's emission", 0, 1e30},
               "--emission-scale", &RenderOptions::emission_scale),
           opt(P{"light_sampling", ParamType::Choice, "mis",
                 "path: mis (NEE and phase sampling, balance heuristic), nee (NEE only), phase (phase sampling only: "
                 "delta lights then add nothing)"},
               "--light-sampling", &RenderOptions::light_sampling),
           opt(P{"seed", ParamType::Integer, "0", "seed of the per-pixel jitter", 0, 9.2e18}, "--seed",
               &RenderOptions::seed),
           opt(P{"threads", ParamType::Integer, "0", "worker threads (0: all cores); the image does not depend on it",
                 0, 4096},
               "--threads", &RenderOptions::threads),
           opt(P{"classify", ParamType::Choice, "post",
                 "post: interpolate the scalar, then apply the TF; pre: TF at grid points, interpolate tau and C"},
               "--classify", &RenderOptions::classify),
           opt(P{"interpolation", ParamType::Choice, "trilinear",
                 "reconstruction of the grid: trilinear, nearest, or the tricubic bspline (approximating) and "
                 "catmull-rom (interpolating) filters (post-classification)"},
               "--interpolation", &RenderOptions::interpolation),
           opt(P{"order", ParamType::Choice, "front-to-back",
                 "compositing order (early ray termination needs front-to-back)"},
               "--order", &RenderOptions::order),
           opt(P{"ert_threshold", ParamType::Number, "0.001",
                 "early ray termination when the remaining transmittance T drops below this (0: off)", 0, 0.999999},
               "--ert", &RenderOptions::ert_threshold),
           opt(P{"empty_space_skipping", ParamType::Bool, "true",
                 "skip space where the TF is zero (grids: macrocells; meshes: tets); exact: the image is unchanged"},
               "--no-skip", &RenderOptions::empty_space_skipping),
           opt(P{"jitter", ParamType::Bool, "true",
                 "jitter each ray's first sample from (pixel, sample, seed) against wood-grain artefacts"},
               "--no-jitter", &RenderOptions::jitter),
           opt(P{"simd", ParamType::Bool, "true",
                 "CPU SIMD packet kernel where it applies (post-classification, trilinear, front to back); the image "
                 "equals the scalar kernel's within float rounding"},
               "--no-simd", &RenderOptions::simd),
           cli(P{"output", ParamType::String, "(none)", "output image (.png, .pfm, .exr); -o overrides"},
               "-o,--output"),
       }});
  c.push_back(
      {"camera",
       "Camera object or file (VTK conventions). Perspective unless parallel_scale > 0.",
       {
           P{"position", ParamType::Vec3, "(framing)", "eye position"},
           P{"focal_point", ParamType::Vec3, "(volume centre)", "point looked at"},
           P{"view_up", ParamType::Vec3, "[0, 1, 0]", "up direction (not parallel to the view direction)"},
           P{"view_angle", ParamType::Number, "30", "vertical field of view in degrees (perspective)", 1e-6, 179.999},
           P{"parallel_scale", ParamType::Number, "0", "half the view height in world units; > 0 selects orthographic",
             0, 1e30},
       }});
  c.push_back(tf_params());
  c.push_back(raw_params());
  c.push_back(
      {"riemann",
       "survey §2.2 Iteration A: E += T tau c ds, T *= exp(-tau ds), sampled at the segment front; first order.",
       {}});
  c.push_back({"exact",
               "survey §2.3 Iteration B: E += T c (1 - exp(-tau ds)), T *= exp(-tau ds) with the segment's mean tau "
               "and C; exact for piecewise-constant media.",
               {}});
  c.push_back({"constant",
               "meshes, survey §2.3: Iteration B on each tet segment with the mean of its end optical properties.",
               {}});
  c.push_back({"linear",
               "meshes, survey §2.4: the Williams-Max closed form for tau and colour linear along the segment, the "
               "segment cut at the TF breakpoints: exact for linear tets and a piecewise-linear TF.",
               {}});
  c.push_back({"preintegrated",
               "meshes, survey §2.5: the Roettger-Kraus-Ertl table of (E, T) by front scalar, back scalar and length, "
               "built incrementally (Weiler et al.); size from preint_size and preint_lengths.",
               {}});
  c.push_back({"gauss",
               "meshes, survey §2.5: gauss_points-point Gauss-Legendre quadrature of the emission along each segment, "
               "with the optical depth to each node by the same rule.",
               {}});
  c.push_back({"taylor",
               "survey §2.2 eq. 4: alpha = min(tau ds, 1), E += T c alpha, T *= 1 - alpha, as texture-slicing hardware "
               "composites.",
               {}});
  return c;
}
}  // namespace

// The render keys by the part of the renderer that reads them, in this order;
// within a group, in declaration order.
void group_render_keys(ComponentSpec& render) {
  static const std::vector<std::pair<const char*, std::vector<const char*>>> groups = {
      {"scene: data, TF, camera, image",
       {"volume", "field", "tf", "tf2d", "tf_unit_distance", "camera", "size", "background", "output"}},
      {"estimator and film (survey §4)",
       {"estimator", "samples", "seed", "max_depth", "time_limit", "target_error", "exposure", "phase", "g1", "g2",
        "hg_weight", "emission_scale", "light_sampling"}},
      {"integration: schemes, sampling, traversal (survey §2)",
       {"scheme", "step", "gauss_points", "preint_size", "preint_lengths", "method", "classify", "interpolation",
        "order", "ert_threshold", "empty_space_skipping", "jitter", "simd", "threads"}},
      {"local illumination (survey §3)",
       {"shading",
        "lights",
        "gradient",
        "gradient_storage",
        "kd",
        "ks",
        "shininess",
        "glow",
        "shadows",
        "shadow_volume",
        "microfacet",
        "roughness",
        "f0",
        "g",
        "brdf",
        "btdf",
        "brdf_samples",
        "layer_tau",
        "kt",
        "environment",
        "environment_intensity",
        "lighting_tf",
        "vicinity_radius",
        "silhouette",
        "silhouette_exponent"}},
      {"surfaces: presence and isosurfaces (survey §2.5, §3.1)",
       {"presence", "presence_value", "presence_width", "presence_gradient", "presence_opacity", "isovalues",
        "iso_opacity"}},
      {"refraction (survey §3.4)", {"refraction", "refraction_index", "refraction_indices", "refraction_depth"}},
  };
  std::vector<ParamSpec> out;
  for (const auto& [group, names] : groups)
    for (const char* n : names)
      for (ParamSpec& p : render.params)
        if (p.name == n) {
          p.group = group;
          out.push_back(std::move(p));
        }
  if (out.size() != render.params.size()) throw std::logic_error("a render key is in no help group");
  render.params = std::move(out);
}

const std::vector<ComponentSpec>& components() {
  static const std::vector<ComponentSpec> c = [] {
    std::vector<ComponentSpec> all = make_components();
    for (ComponentSpec& cs : all)
      if (cs.name == "render") group_render_keys(cs);
    return all;
  }();
  return c;
}

const ComponentSpec* find_component(const std::string& name) {
  for (const auto& c : components())
    if (c.name == name) return &c;
  return nullptr;
}

std::string help_text(const std::string& name) {
  if (name.empty()) {
    std::string s = "components (optivol help NAME):\n";
    for (const auto& c : components()) s += "  " + c.name + "\n";
    return s;
  }
  const ComponentSpec* c = find_component(name);
  if (!c) fail("", "unknown component '" + name + "' (try 'optivol help')");
  return format_help(*c);
}

}  // namespace optivol

// The render keys of the integration (render/pick.cpp reads them), the
// estimators (render/scattering_render.cpp) and the film (render/film.cpp),
// declared in one unit of their own rather than beside that code, so that
// the scene parser and its fuzz targets (fuzz/) link without the renderers
// (docs/design.md, "Declared parameters").
#include "optivol/render/render_params.h"

#include <cmath>
#include <sstream>

#include "optivol/render.h"

namespace optivol {

bool parse_plane(const std::string& text, float v[4]) {
  std::string t = text;
  for (char& c : t)
    if (c == ',') c = ' ';
  std::istringstream in(t);
  for (int i = 0; i < 4; ++i)
    if (!(in >> v[i]) || !std::isfinite(v[i])) return false;
  std::string rest;
  return !(in >> rest);
}
std::string clip_plane_entry(const nlohmann::json& e) {
  float v[4];
  if (!e.is_string() || !parse_plane(e.get<std::string>(), v))
    return "entries must be strings \"NX,NY,NZ,D\" of four finite numbers";
  if (v[0] == 0 && v[1] == 0 && v[2] == 0) return "a clip plane's normal must not be zero";
  return "";
}

std::vector<ParamSpec> integration_params() {
  using P = ParamSpec;
  using ListForm = ParamSpec::ListForm;
  (void)ListForm::Numbers;
  return in_group(
      {
          member_param(
              P{"scheme", ParamType::Choice,
                "exact (grids), linear (meshes; gauss with tf2d, presence, lighting_tf or vicinity)",
                "segment integration scheme (survey §2.2-2.5; 'optivol help NAME'); grids: riemann, exact, taylor; "
                "meshes: constant, linear, preintegrated, gauss, riemann, exact (sub-stepped by step)"},
              "--scheme", &IntegrationOptions::scheme),
          member_param(
              P{"step", ParamType::Number, "half the smallest spacing (grids), a quarter of the mean edge (meshes)",
                "ray-marching step in world units; on meshes the sub-step of riemann and exact (0: default)", 0, 1e30},
              "--step", &IntegrationOptions::step),
          member_param(
              P{"gauss_points", ParamType::Integer, "4", "scheme gauss: Gauss-Legendre nodes per segment", 1, 16},
              "--gauss-points", &IntegrationOptions::gauss_points),
          member_param(P{"preint_size", ParamType::Integer, "128",
                         "scheme preintegrated: scalar samples per table axis", 2, 1024},
                       "--preint-size", &IntegrationOptions::preint_size),
          member_param(
              P{"preint_lengths", ParamType::Integer, "64", "scheme preintegrated: segment-length samples", 2, 1024},
              "--preint-lengths", &IntegrationOptions::preint_lengths),
          member_param(
              P{"method", ParamType::Choice, "raycast",
                "meshes: raycast (cell traversal) or projected (projected tetrahedra, visibility-sorted, back to "
                "front)"},
              "--method", &IntegrationOptions::method),
          member_param(
              P{"classify", ParamType::Choice, "post",
                "post: interpolate the scalar, then apply the TF; pre: TF at grid points, interpolate tau and C"},
              "--classify", &IntegrationOptions::classify),
          member_param(P{"interpolation", ParamType::Choice, "trilinear",
                         "reconstruction of the grid: trilinear, nearest, or the tricubic bspline (approximating) and "
                         "catmull-rom (interpolating) filters (post-classification)"},
                       "--interpolation", &IntegrationOptions::interpolation),
          member_param(P{"order", ParamType::Choice, "front-to-back",
                         "compositing order (early ray termination needs front-to-back)"},
                       "--order", &IntegrationOptions::order),
          member_param(
              P{"ert_threshold", ParamType::Number, "0.001",
                "early ray termination when the remaining transmittance T drops below this (0: off)", 0, 0.999999},
              "--ert", &IntegrationOptions::ert_threshold),
          listed(items(member_param(P{"crop", ParamType::Array, "[]",
                                      "a crop box X0,X1,Y0,Y1,Z0,Z1 in world units: only the data inside it is "
                                      "rendered, by every estimator (meshes: cut exactly at its faces)"},
                                    "--crop", &IntegrationOptions::crop),
                       6, number_entry),
                 ListForm::Numbers),
          listed(items(member_param(P{"clip_planes", ParamType::Array, "[]",
                                      "clip planes \"NX,NY,NZ,D\" (repeatable, at most 10): only the data where "
                                      "n . x + D >= 0 is rendered"},
                                    "--clip-plane", &IntegrationOptions::clip_planes),
                       10, clip_plane_entry),
                 ListForm::Repeated),
          member_param(
              P{"empty_space_skipping", ParamType::Bool, "true",
                "skip space where the TF is zero (grids: macrocells; meshes: tets); exact: the image is unchanged"},
              "--no-skip", &IntegrationOptions::empty_space_skipping),
          member_param(P{"jitter", ParamType::Bool, "true",
                         "jitter each ray's first sample from (pixel, sample, seed) against wood-grain artefacts"},
                       "--no-jitter", &IntegrationOptions::jitter),
          member_param(
              P{"simd", ParamType::Bool, "true",
                "CPU SIMD packet kernel where it applies (grids: post-classification, trilinear, front to back, the "
                "image equal to the scalar kernel's within float rounding; meshes: the linear scheme's pieces "
                "integrated 16 at a time, the image the same bit for bit)"},
              "--no-simd", &IntegrationOptions::simd),
          member_param(P{"threads", ParamType::Integer, "0",
                         "worker threads (0: all cores); the image does not depend on it", 0, 4096},
                       "--threads", &IntegrationOptions::threads),
      },
      "integration: schemes, sampling, traversal (survey §2)");
}

std::vector<ParamSpec> estimator_params() {
  using P = ParamSpec;
  using ListForm = ParamSpec::ListForm;
  (void)ListForm::Numbers;
  return in_group(
      {
          member_param(
              P{"estimator", ParamType::Choice, "emission",
                "emission: emission-absorption with every local model (survey §2-3); path: unbiased Monte Carlo "
                "solution of eq. 5-6 (delta tracking, NEE + phase sampling by MIS, Russian roulette); single: "
                "shadowed single scattering (survey §4.2). In path and single the TF colour is the single-scattering "
                "albedo and tau the extinction. mip, minip, average: the maximum, minimum or mean value along the "
                "ray (grids: at the lattice samples; meshes: exact on the cells' linear segments) shown in the TF's "
                "colour with opacity 1 - exp(-tau tf_unit_distance) over the background, as VTK's blend modes"},
              "--estimator", &EstimatorOptions::estimator),
          member_param(
              P{"max_depth", ParamType::Integer, "64",
                "path: the most scattering events per path (64: Russian roulette ends nearly every path of an "
                "albedo below 1 sooner; albedo-1 media need long paths, and 64 bounds the cost of a stuck one)",
                0, 100000},
              "--max-depth", &EstimatorOptions::max_depth),
          member_param(P{"phase", ParamType::Choice, "isotropic",
                         "path, single: the phase function (g: hg, schlick; double-hg: g1, g2, hg_weight)"},
                       "--phase", &EstimatorOptions::phase),
          member_param(P{"g1", ParamType::Number, "0", "double-hg: the first lobe's g", -0.999, 0.999}, "--g1",
                       &EstimatorOptions::g1),
          member_param(P{"g2", ParamType::Number, "0", "double-hg: the second lobe's g", -0.999, 0.999}, "--g2",
                       &EstimatorOptions::g2),
          member_param(P{"hg_weight", ParamType::Number, "0.5", "double-hg: the first lobe's weight", 0, 1},
                       "--hg-weight", &EstimatorOptions::hg_weight),
          member_param(P{"emission_scale", ParamType::Number, "1", "path, single: scale of the TF's emission", 0, 1e30},
                       "--emission-scale", &EstimatorOptions::emission_scale),
          member_param(
              P{"light_sampling", ParamType::Choice, "mis",
                "path: mis (NEE and phase sampling, balance heuristic), nee (NEE only), phase (phase sampling only: "
                "delta lights then add nothing)"},
              "--light-sampling", &EstimatorOptions::light_sampling),
      },
      "estimator and film (survey §4)");
}

std::vector<ParamSpec> film_params() {
  using P = ParamSpec;
  using ListForm = ParamSpec::ListForm;
  (void)ListForm::Numbers;
  return in_group(
      {
          member_param(
              P{"samples", ParamType::Integer, "1",
                "samples per pixel: emission on grids: jittered ray starts through pixel centres, averaged; emission "
                "on meshes (raycast): over 1, points jittered in the pixel (a box filter); path, single: the film's "
                "sample count; with time_limit or target_error a cap, when above 1",
                1, 16777216},
              "--samples", &FilmOptions::samples),
          member_param(P{"seed", ParamType::Integer, "0", "seed of the per-pixel jitter", 0, 9.2e18}, "--seed",
                       &FilmOptions::seed),
          member_param(P{"time_limit", ParamType::Number, "0",
                         "stop after the film's pass that crosses this many seconds (0: none); the sample count then "
                         "depends on the machine",
                         0, 1e9},
                       "--time-limit", &FilmOptions::time_limit),
          member_param(P{"target_error", ParamType::Number, "0",
                         "stop once the RMS over pixels of the standard error of the mean (channel-averaged) "
                         "is at most this, checked after each pass from 8 samples per pixel (0: none)",
                         0, 1e30},
                       "--target-error", &FilmOptions::target_error),
          member_param(P{"exposure", ParamType::Number, "1", "path, single: scale of the developed image", 0, 1e30},
                       "--exposure", &FilmOptions::exposure),
      },
      "estimator and film (survey §4)");
}

}  // namespace optivol

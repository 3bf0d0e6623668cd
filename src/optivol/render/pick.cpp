#include "optivol/render/pick.h"

#include <cmath>

#include "optivol/optics/transfer_function.h"
#include "optivol/render/render_params.h"

namespace optivol {

void check_common_options(const RenderOptions& o) {
  if (o.width < 1 || o.height < 1 || o.width > 65536 || o.height > 65536)
    fail("size", "image size must be between 1x1 and 65536x65536");
  if (!(o.ert_threshold >= 0 && o.ert_threshold < 1)) fail("ert_threshold", "must be in [0, 1)");
  if (!std::isfinite(o.step) || o.step < 0) fail("step", "step must be finite and >= 0");
  for (float c : o.background)
    if (!std::isfinite(c) || c < 0) fail("background", "background colour must be finite and >= 0");
  if (o.threads < 0) fail("threads", "threads must be >= 0");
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

}  // namespace optivol

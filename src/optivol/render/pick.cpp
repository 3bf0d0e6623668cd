#include "optivol/render/pick.h"

#include <cmath>
#include <sstream>

#include "optivol/bulk_allocator.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render/render_params.h"

namespace optivol {

void check_common_options(const RenderOptions& o) {
  if (o.width < 1 || o.height < 1 || o.width > 65536 || o.height > 65536)
    fail("size", "image size must be between 1x1 and 65536x65536");
  // The image and the film (mean and variance per pixel, and a pass's
  // buffer) take up to 64 bytes a pixel: refused before allocating when over
  // 2^28 pixels or half this machine's memory.
  const uint64_t pixels = uint64_t(o.width) * uint64_t(o.height);
  if (pixels > (uint64_t(1) << 28))
    fail("size", std::to_string(o.width) + "x" + std::to_string(o.height) + " is " + std::to_string(pixels) +
                     " pixels, over the maximum of 268435456 (16384x16384)");
  if (pixels * 64 > physical_memory_bytes() / 2)
    fail("size", std::to_string(o.width) + "x" + std::to_string(o.height) + " needs about " +
                     std::to_string((pixels * 64) >> 20) +
                     " MiB for the image and its film, over half this machine's " +
                     std::to_string(physical_memory_bytes() >> 20) + " MiB");
  if (!(o.ert_threshold >= 0 && o.ert_threshold < 1)) fail("ert_threshold", "must be in [0, 1)");
  if (!std::isfinite(o.step) || o.step < 0) fail("step", "step must be finite and >= 0");
  for (float c : o.background)
    if (!std::isfinite(c) || c < 0) fail("background", "background colour must be finite and >= 0");
  if (o.threads < 0) fail("threads", "threads must be >= 0");
}

namespace {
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
}  // namespace

ClipRegion decode_clip(const RenderOptions& o) {
  ClipRegion c;
  if (!o.crop.empty()) {
    if (o.crop.size() != 6) fail("crop", "a crop box is six numbers X0,X1,Y0,Y1,Z0,Z1");
    for (int a = 0; a < 3; ++a) {
      const float lo = o.crop[size_t(2 * a)], hi = o.crop[size_t(2 * a + 1)];
      if (!(lo < hi))
        fail("crop", std::string("the box is empty along ") + "xyz"[a] + " (" + std::to_string(lo) + " is not below " +
                         std::to_string(hi) + ")");
      Vec3 n;
      n[a] = 1;
      c.add(n, -lo);  // x_a >= lo
      n[a] = -1;
      c.add(n, hi);  // x_a <= hi
    }
  }
  for (const std::string& p : o.clip_planes) {
    float v[4];
    const std::string err = clip_plane_entry(p);
    if (!err.empty()) fail("clip_planes", "'" + p + "': " + err);
    parse_plane(p, v);
    c.add(Vec3(v[0], v[1], v[2]), v[3]);
  }
  return c;
}

void check_isosurfaces(const RenderOptions& o) {
  if (o.isovalues.empty()) return;
  if (o.isovalues.size() > 8) fail("isovalues", "at most 8 isovalues");
  for (float v : o.isovalues)
    if (!std::isfinite(v)) fail("isovalues", "isovalues must be finite");
  if (!(o.iso_opacity >= 0 && o.iso_opacity <= 1)) fail("iso_opacity", "must be in [0, 1]");
  if (o.tf2d || o.presence != PresenceKind::None)
    fail("isovalues", "exact isosurfaces take their colour from the 1D TF: not with tf2d or presence");
  if (o.shading == ShadingChoice::Vicinity || o.silhouette > 0)
    fail("isovalues", "exact isosurfaces are shaded with surface models, phase functions or gooch");
  if (o.interpolation != Interpolation::Trilinear || o.classify != Classification::Post)
    fail("isovalues",
         "exact isosurfaces are those of the trilinear interpolant: they need interpolation trilinear and "
         "post-classification");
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

}  // namespace optivol

// Image regression: 64x64 renders against stored PFM references. The
// renderer is deterministic, so the tolerance only absorbs float rounding that
// differs between compilers and instruction sets (FMA contraction, libm):
// 2e-4 absolute per channel, ~1/20 of an 8-bit level. A failure writes the
// rendered, reference and difference images next to the test binary.
// References are regenerated only by the explicit target `update-references`
// (OPTIVOL_UPDATE_REFERENCES=1).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "optivol/io/formats.h"
#include "optivol/optics/tf_auto.h"
#include "optivol/optics/transfer_function_2d.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/render/mesh_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

using test::blob_tf;

struct Case {
  const char* name;
  std::function<Image()> render;
  // Pixels allowed above the tolerance, though below 1e-2: where paths are
  // chaotic (rays trapped in glass by total internal reflection bounce many
  // times, and a rounding-level change, a compiler's other contraction of
  // one product, sends a branch of weight 1e-3 elsewhere).
  int chaotic_pixels = 0;
};

RenderOptions options64() {
  RenderOptions o;
  o.width = o.height = 64;
  o.seed = 3;
  o.background = {0.02f, 0.02f, 0.05f};
  return o;
}

std::vector<Case> cases() {
  static auto blobs = test::unit_volume(48, test::blobs);
  std::vector<Case> c;
  for (const char* scheme : {"exact", "riemann", "taylor"})
    c.push_back({scheme, [scheme] {
                   RenderOptions o = options64();
                   o.scheme = scheme;
                   return render(*blobs, blob_tf(), test::oblique_camera(), o);
                 }});
  c.push_back({"blobs_pre_nearest", [] {
                 RenderOptions o = options64();
                 o.classify = "pre";
                 o.interpolation = "nearest";
                 return render(*blobs, blob_tf(), test::oblique_camera(), o);
               }});
  // The MRI head with the demo's TF and camera, read once for its cases.
  struct Head {
    std::shared_ptr<Volume> v = read_volume(test::data("ch2.nii.gz"));
    GridRenderer r{v};
    TransferFunction tf = load_transfer_function(std::string(OPTIVOL_SOURCE_DIR) + "/scenes/tf/mri-head.json");
    Camera cam;
    Head() {
      cam.position = Vec3(380, 380, 160);
      cam.focal_point = Vec3(0, -17, 19);
      cam.view_up = Vec3(0, 0, 1);
    }
  };
  static auto head = [] {
    static Head h;
    return &h;
  };
  c.push_back({"ch2_demo_tf", [] {
                 RenderOptions o = options64();
                 o.samples = 2;
                 return head()->r.render(head()->tf, head()->cam, o);
               }});
  c.push_back(
      {"heart_back_to_front", [] {
         const auto v = read_volume(test::data("heart.vti"));
         TransferFunction tf({{0, 0, 0, 0, 0}, {40, 0.8f, 0.2f, 0.2f, 0.05f}, {255, 1, 0.9f, 0.8f, 0.5f}}, false);
         Camera cam;
         cam.position = Vec3(15.5f, -90, 60);
         cam.focal_point = Vec3(15.5f, 15.5f, 22);
         cam.view_up = Vec3(0, 0, 1);
         RenderOptions o = options64();
         o.order = "back-to-front";
         return render(*v, tf, cam, o);
       }});
  // Local illumination (issue 4): every model on the head, 64x64, with a
  // key light and a headlight.
  auto shaded = [](const char* shading, std::function<void(RenderOptions&)> extra = {}) {
    return [shading, extra] {
      RenderOptions o = options64();
      o.shading = shading;
      o.lights = {"directional:-1,-0.4,-0.5", "headlight:0.3"};
      if (extra) extra(o);
      return head()->r.render(head()->tf, head()->cam, o);
    };
  };
  const char* models[][2] = {{"lambert", "lambert"},
                             {"phong", "phong"},
                             {"blinn_phong", "blinn-phong"},
                             {"cook_torrance", "cook-torrance"},
                             {"isotropic", "isotropic"},
                             {"hg", "hg"},
                             {"schlick", "schlick"},
                             {"rayleigh", "rayleigh"},
                             {"lambert_sphere", "lambert-sphere"}};
  for (const auto& m : models) c.push_back({m[0], shaded(m[1], [](RenderOptions& o) { o.g = 0.5f; })});
  c.push_back({"cook_torrance_beckmann", shaded("cook-torrance", [](RenderOptions& o) { o.microfacet = "beckmann"; })});
  c.push_back({"brdf_table_hanrahan_krueger", shaded("brdf-table", [](RenderOptions& o) {
                 o.brdf = "hanrahan-krueger";
                 o.btdf = "hanrahan-krueger";
                 o.brdf_samples = 6;
               })});
  c.push_back({"bspline_gradient_catmull_rom", shaded("blinn-phong", [](RenderOptions& o) {
                 o.gradient = "bspline";
                 o.interpolation = "catmull-rom";
               })});
  c.push_back({"regression_gradient_bspline", shaded("blinn-phong", [](RenderOptions& o) {
                 o.gradient = "regression";
                 o.interpolation = "bspline";
               })});
  c.push_back({"presence_boundary", shaded("blinn-phong", [](RenderOptions& o) { o.presence = "boundary"; })});
  c.push_back({"presence_iso_opacity", shaded("lambert", [](RenderOptions& o) {
                 o.presence = "iso";
                 o.presence_value = 60;
                 o.presence_width = 2;
                 o.presence_opacity = true;
               })});
  c.push_back({"tf2d", shaded("blinn-phong", [](RenderOptions& o) {
                 o.tf2d = std::make_shared<TransferFunction2D>(parse_transfer_function_2d(
                     R"({"primitives": [{"shape": "gaussian", "center": [50, 25], "sigma": [15, 10],
                         "color": [1, 0.8, 0.7], "tau": 0.3},
                        {"shape": "rectangle", "value": [95, 140], "gradient": [0, 200], "color": [1, 1, 0.9],
                         "tau": 0.2}]})",
                     "regression tf2d"));
               })});
  c.push_back({"iso_exact_blinn_phong", shaded("blinn-phong", [](RenderOptions& o) {
                 o.isovalues = {40, 100};
                 o.iso_opacity = 0.6f;
               })});
  // Refraction (§3.4): glass blobs (Snell interfaces at 0.3, n = 1.5) and a
  // graded index n = 1 + 0.5 f, under a faint TF so the bent paths show.
  auto refracted = [](std::function<void(RenderOptions&)> set) {
    return [set] {
      const TransferFunction tf(
          {{0, 0, 0, 0, 0}, {0.2f, 0, 0, 0, 0}, {0.3f, 0.2f, 0.5f, 0.9f, 0.6f}, {1, 0.9f, 0.5f, 0.2f, 2.0f}}, false);
      RenderOptions o = options64();
      set(o);
      return render(*blobs, tf, test::oblique_camera(), o);
    };
  };
  // (Measured after rounding-level changes of the tracer: 1 to 248 pixels
  // above 1e-5, at most 4.3e-4: 16 of 4096 may pass 2e-4.)
  c.push_back({"refraction_snell", refracted([](RenderOptions& o) {
                 o.refraction = "snell";
                 o.isovalues = {0.3f};
                 o.refraction_indices = {1.0f, 1.5f};
               }),
               16});
  c.push_back({"refraction_continuous", refracted([](RenderOptions& o) {
                 o.refraction = "continuous";
                 o.refraction_index = {{0.0f, 1.0f}, {1.0f, 1.5f}};
                 o.gradient = "bspline";
               })});
  c.push_back({"tf_auto", [] {
                 const TfAuto a = tf_auto(*head()->v, {}, "ch2");
                 RenderOptions o = options64();
                 o.shading = "blinn-phong";
                 return head()->r.render(a.tf, head()->cam, o);
               }});
  // disk_out_ref's temperature, shaded (issue 4 on meshes): each model on
  // the ray caster, projected tetrahedra shaded, and refraction.
  auto disk = [](std::function<void(RenderOptions&)> set) {
    return [set] {
      static const MeshRenderer r(read_mesh(test::data("disk_out_ref.ex2")));
      const auto tf = load_transfer_function(std::string(OPTIVOL_SOURCE_DIR) + "/scenes/tf/disk-temperature.json");
      Camera cam;
      cam.position = Vec3(34, -30, 14);
      cam.focal_point = Vec3(0, 0, 0.5f);
      cam.view_up = Vec3(0, 0, 1);
      RenderOptions o = options64();
      o.field = "Temp";
      o.lights = {"directional:-1,-0.5,-0.6"};
      set(o);
      return r.render(tf, cam, o);
    };
  };
  c.push_back({"mesh_shaded_vertex", disk([](RenderOptions& o) {
                 o.scheme = "linear";
                 o.shading = "blinn-phong";
                 o.gradient = "vertex";
               })});
  c.push_back({"mesh_projected_shaded", disk([](RenderOptions& o) {
                 o.method = "projected";
                 o.shading = "blinn-phong";
               })});
  c.push_back({"mesh_tf2d_presence", disk([](RenderOptions& o) {
                 o.tf2d = std::make_shared<TransferFunction2D>(parse_transfer_function_2d(
                     R"({"primitives": [
                       {"shape": "gaussian", "center": [700, 250], "sigma": [150, 120], "color": [1, 0.6, 0.2], "tau": 1},
                       {"shape": "rectangle", "value": [800, 914], "gradient": [0, 60], "color": [0.9, 0.9, 1], "tau": 0.5}]})",
                     "mesh_tf2d"));
                 o.presence = "boundary";
                 o.shading = "blinn-phong";
                 o.gradient = "vertex";
               })});
  c.push_back({"mesh_vicinity", disk([](RenderOptions& o) {
                 o.shading = "vicinity";
                 o.vicinity_radius = 2;
               })});
  c.push_back({"mesh_lighting_tf", disk([](RenderOptions& o) {
                 o.shading = "lambert";
                 // The cool side of the disk's hot boundary keeps a fifth of kd.
                 o.lighting_tf = std::make_shared<TransferFunction2D>(parse_lighting_transfer_function(
                     R"({"distance": 0.5, "primitives": [{"shape": "rectangle", "value": [250, 500],
                         "gradient": [600, 1000], "diffuse": 0.2, "specular": 0}]})",
                     "mesh_ltf", o.lighting_tf_distance));
               })});
  c.push_back({"mesh_refraction_snell", disk([](RenderOptions& o) {
                 o.scheme = "linear";
                 o.refraction = "snell";
                 o.isovalues = {600};
                 o.refraction_indices = {1.0f, 1.4f};
               })});
  return c;
}

class Regression : public ::testing::TestWithParam<size_t> {};

TEST_P(Regression, MatchesReference) {
  const Case c = cases()[GetParam()];
  const Image img = c.render();
  const std::string ref_path = std::string(OPTIVOL_SOURCE_DIR) + "/tests/render/references/" + c.name + ".pfm";
  if (std::getenv("OPTIVOL_UPDATE_REFERENCES")) {
    write_image(img, ref_path);
    GTEST_SKIP() << "reference written: " << ref_path;
  }
  ASSERT_TRUE(std::ifstream(ref_path).good()) << "no reference " << ref_path << " (build target update-references)";
  const Image ref = read_pfm(ref_path);
  ASSERT_EQ(ref.width, img.width);
  ASSERT_EQ(ref.height, img.height);
  double worst = 0, worst_chaotic = 0;
  int over = 0;
  Image diff(img.width, img.height);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      double m = 0;
      for (int ch = 0; ch < 3; ++ch) {
        const double d = std::fabs(double(img.pixel(x, y)[ch]) - double(ref.pixel(x, y)[ch]));
        diff.pixel(x, y)[ch] = float(d);
        m = std::fmax(m, d);
      }
      worst_chaotic = std::fmax(worst_chaotic, m);
      if (m > 2e-4 && over < c.chaotic_pixels) {
        ++over;  // one of the chaotic pixels allowed
        continue;
      }
      worst = std::fmax(worst, m);
    }
  EXPECT_LT(worst_chaotic, 1e-2) << c.name;
  if (worst > 2e-4) {
    write_image(img, std::string(c.name) + ".rendered.pfm");
    write_image(ref, std::string(c.name) + ".reference.pfm");
    write_image(diff, std::string(c.name) + ".difference.pfm");
  }
  EXPECT_LE(worst, 2e-4) << c.name << ": images written to the test's working directory";
}

INSTANTIATE_TEST_SUITE_P(Images, Regression, ::testing::Range<size_t>(0, cases().size()),
                         [](const ::testing::TestParamInfo<size_t>& i) { return std::string(cases()[i.param].name); });

}  // namespace
}  // namespace optivol

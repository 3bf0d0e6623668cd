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
#include "test_util.h"

namespace optivol {
namespace {

using test::blob_tf;

struct Case {
  const char* name;
  std::function<Image()> render;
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
  c.push_back({"ch2_demo_tf", [] {
                 const auto v = read_volume(test::data_dir() + "/ch2.nii.gz");
                 const auto tf = load_transfer_function(std::string(OPTIVOL_SOURCE_DIR) + "/scenes/tf/mri-head.json");
                 Camera cam;
                 cam.position = Vec3(380, 380, 160);
                 cam.focal_point = Vec3(0, -17, 19);
                 cam.view_up = Vec3(0, 0, 1);
                 RenderOptions o = options64();
                 o.samples = 2;
                 return render(*v, tf, cam, o);
               }});
  c.push_back(
      {"heart_back_to_front", [] {
         const auto v = read_volume(test::data_dir() + "/heart.vti");
         TransferFunction tf({{0, 0, 0, 0, 0}, {40, 0.8f, 0.2f, 0.2f, 0.05f}, {255, 1, 0.9f, 0.8f, 0.5f}}, false);
         Camera cam;
         cam.position = Vec3(15.5f, -90, 60);
         cam.focal_point = Vec3(15.5f, 15.5f, 22);
         cam.view_up = Vec3(0, 0, 1);
         RenderOptions o = options64();
         o.order = "back-to-front";
         return render(*v, tf, cam, o);
       }});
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
  double worst = 0;
  Image diff(img.width, img.height);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int ch = 0; ch < 3; ++ch) {
        const double d = std::fabs(double(img.pixel(x, y)[ch]) - double(ref.pixel(x, y)[ch]));
        diff.pixel(x, y)[ch] = float(d);
        worst = std::fmax(worst, d);
      }
  if (worst > 2e-4) {
    write_image(img, std::string(c.name) + ".rendered.pfm");
    write_image(ref, std::string(c.name) + ".reference.pfm");
    write_image(diff, std::string(c.name) + ".difference.pfm");
  }
  EXPECT_LE(worst, 2e-4) << c.name << ": images written to the test's working directory";
}

INSTANTIATE_TEST_SUITE_P(Images, Regression, ::testing::Range<size_t>(0, 6),
                         [](const ::testing::TestParamInfo<size_t>& i) { return std::string(cases()[i.param].name); });

}  // namespace
}  // namespace optivol

// Scene files: declared parameters, overrides, relative paths (scene/scene.h).
#include "optivol/scene/scene.h"

#include <gtest/gtest.h>

#include <fstream>

#include "optivol/error.h"
#include "test_util.h"

namespace optivol {
namespace {

std::string write(const std::string& name, const std::string& text) {
  const std::string p = ::testing::TempDir() + "/" + name;
  std::ofstream(p) << text;
  return p;
}

std::string error_of(const SceneInput& in) {
  try {
    load_scene(in);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Scene, KeysFlagsAndRelativePaths) {
  // The scene names its TF relative to itself; a flag overrides the scheme.
  write("scene_tf.json", R"({"points": [[0, 1, 1, 1, 0], [255, 1, 1, 1, 1]]})");
  SceneInput in;
  in.path = write("scene_ok.json", R"({"volume": ")" + test::data_dir() + R"(/heart.vti", "tf": "scene_tf.json",
      "scheme": "riemann", "size": [40, 30], "camera": {"view_angle": 20, "position": [1, 2, 3]}})");
  in.overrides["scheme"] = "taylor";
  in.override_origin["scheme"] = "--scheme";
  const Scene s = load_scene(in);
  EXPECT_EQ(s.options.scheme, "taylor");
  EXPECT_EQ(s.options.width, 40);
  EXPECT_EQ(s.options.height, 30);
  EXPECT_FLOAT_EQ(s.camera.view_angle, 20);
  EXPECT_FLOAT_EQ(s.camera.position.z, 3);
  // Unspecified camera keys come from the framing of the volume's box.
  const Bbox b = s.volume->bounds();
  EXPECT_FLOAT_EQ(s.camera.focal_point.x, 0.5f * (b.lo.x + b.hi.x));
}

TEST(Scene, ErrorsNameTheKeyAndWhereItCameFrom) {
  SceneInput in;
  in.path = write("scene_bad.json", R"({"volume": "x.nrrd", "tf": "t.json", "step": -1})");
  EXPECT_NE(error_of(in).find("scene_bad.json: key 'step'"), std::string::npos) << error_of(in);
  in.path = write("scene_bad2.json", R"({"volume": "x.nrrd", "camera": {"fov": 30}})");
  EXPECT_NE(error_of(in).find("unknown key 'fov'"), std::string::npos) << error_of(in);
  in.path = write("scene_bad3.json", R"({"volume": 3})");
  EXPECT_NE(error_of(in).find("key 'volume': must be a string"), std::string::npos) << error_of(in);
  SceneInput flags;
  flags.overrides["samples"] = 0;
  flags.override_origin["samples"] = "--samples";
  EXPECT_NE(error_of(flags).find("command line (--samples)"), std::string::npos) << error_of(flags);
  in.path = write("scene_bad4.json", "[1, 2]");
  EXPECT_NE(error_of(in).find("must be a JSON object"), std::string::npos) << error_of(in);
}

}  // namespace
}  // namespace optivol

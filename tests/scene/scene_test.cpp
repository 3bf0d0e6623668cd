// Scene files: declared parameters, overrides, relative paths (scene/scene.h).
#include "optivol/scene/scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "optivol/error.h"
#include "optivol/scene/params.h"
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
  EXPECT_EQ(s.options.scheme.value(), SchemeChoice::Taylor);  // decoded at load
  EXPECT_EQ(s.options.width, 40);
  EXPECT_EQ(s.options.height, 30);
  EXPECT_FLOAT_EQ(s.camera.view_angle, 20);
  EXPECT_FLOAT_EQ(s.camera.position.z, 3);
  // Unspecified camera keys come from the framing of the volume's box.
  const Bbox b = s.volume->bounds();
  EXPECT_FLOAT_EQ(s.camera.focal_point.x, 0.5f * (b.lo.x + b.hi.x));
}

// Each render key fills its own component's part of RenderOptions
// (util/params.h: options_type, render_options_part), and the keys that are
// paths are resolved against the scene file before they fill it: the
// environment, and a measured BRDF after its "merl:" prefix (a built-in BRDF
// name stays as it is). Lists (lights, isovalues, refraction pairs) fill
// their members from the one declaration, which also checks each entry.
TEST(Scene, EveryKeyFillsItsComponentsOptions) {
  RenderOptions o;
  std::vector<std::string> read_by_loader;
  for (const ParamSpec& p : find_component("render")->params) {
    if (!p.assign) {
      read_by_loader.push_back(p.name);
      continue;
    }
    ASSERT_NE(p.options_type, nullptr) << p.name;
    EXPECT_NE(render_options_part(o, *p.options_type), nullptr) << p.name << ": not a part of RenderOptions";
  }
  // Only the files to load (and the TF's unit and ParaView options, which the
  // TF loader takes, and the world frame and the DICOM series, which the
  // volume loader takes).
  std::sort(read_by_loader.begin(), read_by_loader.end());
  EXPECT_EQ(read_by_loader,
            (std::vector<std::string>{"camera", "lighting_tf", "output", "series", "tf", "tf2d", "tf_opacity",
                                      "tf_preset", "tf_rescale", "tf_unit_distance", "volume", "world"}));
  write("scene_tf2.json", R"({"points": [[0, 1, 1, 1, 0], [255, 1, 1, 1, 1]]})");
  SceneInput in;
  in.path = write("scene_paths.json", R"({"volume": ")" + test::data_dir() + R"(/heart.vti", "tf": "scene_tf2.json",
      "environment": "sky.pfm", "brdf": "merl:gold.binary", "lights": ["headlight", "point:1,2,3:0.5"],
      "isovalues": [10, 20], "refraction_index": [[0, 1], [255, 1.3]], "refraction_indices": [1, 1.2, 1.5]})");
  const Scene s = load_scene(in);
  const std::string dir = in.path.substr(0, in.path.rfind('/') + 1);
  EXPECT_EQ(s.options.environment, dir + "sky.pfm");
  EXPECT_EQ(s.options.brdf, "merl:" + dir + "gold.binary");
  ASSERT_EQ(s.options.lights.size(), 2u);
  EXPECT_EQ(s.options.lights[1], "point:1,2,3:0.5");
  EXPECT_EQ(s.options.isovalues, (std::vector<float>{10, 20}));
  ASSERT_EQ(s.options.refraction_index.size(), 2u);
  EXPECT_FLOAT_EQ(s.options.refraction_index[1][1], 1.3f);
  EXPECT_EQ(s.options.refraction_indices.size(), 3u);
  SceneInput flags;
  flags.path =
      write("scene_builtin.json", R"({"volume": ")" + test::data_dir() + R"(/heart.vti", "tf": "scene_tf2.json",
      "brdf": "phong"})");
  flags.overrides["environment"] = "rel/sky.pfm";  // a flag's path is the working directory's
  EXPECT_EQ(load_scene(flags).options.brdf, "phong");
  EXPECT_EQ(load_scene(flags).options.environment, "rel/sky.pfm");
  // Entries are checked by the declaration, naming the key and the file.
  SceneInput bad = in;
  bad.path = write("scene_bad_light.json", R"({"volume": "x.nrrd", "tf": "t.json", "lights": ["sun:1"]})");
  std::string e = error_of(bad);
  EXPECT_NE(e.find("scene_bad_light.json"), std::string::npos) << e;
  EXPECT_NE(e.find("lights"), std::string::npos) << e;
  bad.path = write("scene_bad_iso.json", R"({"volume": "x.nrrd", "tf": "t.json", "isovalues": [1, "two"]})");
  e = error_of(bad);
  EXPECT_NE(e.find("entries must be numbers"), std::string::npos) << e;
  bad.path = write("scene_bad_pairs.json", R"({"volume": "x.nrrd", "tf": "t.json", "refraction_index": [[1, 2, 3]]})");
  e = error_of(bad);
  EXPECT_NE(e.find("pairs"), std::string::npos) << e;
}

// Every mode's names (optivol/modes.h) decode to distinct enum values and
// back, and the scene parser's choices for the key are exactly those names
// (one table serves the loader, the CLI and `optivol help`); an unknown name
// is an error naming the key, the file and the valid names.
template <class E>
void check_mode_table(const char* key) {
  const std::vector<std::string> names = Mode<E>::names();
  ASSERT_FALSE(names.empty()) << key;
  std::vector<E> seen;
  for (const std::string& n : names) {
    const Mode<E> m(n);
    EXPECT_EQ(std::string(m.name()), n) << key;
    for (E e : seen) EXPECT_NE(e, m.value()) << key << ": " << n;
    seen.push_back(m.value());
  }
  EXPECT_STREQ(ModeNames<E>::key, key);
  bool declared = false;
  for (const ComponentSpec& c : components())
    for (const ParamSpec& p : c.params)
      if (c.name == "render" && p.name == key) {
        declared = true;
        EXPECT_EQ(p.choices, names) << key;
        EXPECT_EQ(p.type, ParamType::Choice) << key;
      }
  EXPECT_TRUE(declared) << key;
}
TEST(Scene, ModesAreDecodedOnceFromOneTable) {
  check_mode_table<EstimatorKind>("estimator");
  check_mode_table<SchemeChoice>("scheme");
  check_mode_table<Interpolation>("interpolation");
  check_mode_table<Classification>("classify");
  check_mode_table<Order>("order");
  check_mode_table<ShadingChoice>("shading");
  check_mode_table<GradientChoice>("gradient");
  check_mode_table<GradientStorage>("gradient_storage");
  check_mode_table<Microfacet>("microfacet");
  check_mode_table<PresenceKind>("presence");
  check_mode_table<MeshMethod>("method");
  check_mode_table<RefractionMode>("refraction");
  check_mode_table<PhaseKind>("phase");
  check_mode_table<LightSampling>("light_sampling");
  SceneInput in;
  in.path = write("scene_mode.json", R"({"volume": "x.nrrd", "tf": "t.json", "interpolation": "cubic"})");
  const std::string e = error_of(in);
  EXPECT_NE(e.find("scene_mode.json"), std::string::npos) << e;
  EXPECT_NE(e.find("interpolation"), std::string::npos) << e;
  EXPECT_NE(e.find("catmull-rom"), std::string::npos) << e;  // the valid names are listed
}

TEST(Scene, ErrorsNameTheKeyAndWhereItCameFrom) {
  SceneInput in;
  in.path = write("scene_bad.json", R"({"volume": "x.nrrd", "tf": "t.json", "step": -1})");
  EXPECT_NE(error_of(in).find("scene_bad.json: key 'step'"), std::string::npos) << error_of(in);
  in.path = write("scene_bad2.json", R"({"volume": "x.nrrd", "camera": {"fov": 30}})");
  EXPECT_NE(error_of(in).find("unknown key 'fov'"), std::string::npos) << error_of(in);
  in.path = write("scene_bad3.json", R"({"volume": 3})");
  EXPECT_NE(error_of(in).find("key 'volume': must be a file path or a non-empty array"), std::string::npos)
      << error_of(in);
  in.path = write("scene_bad3b.json", R"({"volume": ["a.dcm", 2]})");
  EXPECT_NE(error_of(in).find("key 'volume': must be a file path or a non-empty array"), std::string::npos)
      << error_of(in);
  in.path = write("scene_bad3c.json", R"({"volume": []})");
  EXPECT_NE(error_of(in).find("key 'volume'"), std::string::npos) << error_of(in);
  SceneInput flags;
  flags.overrides["samples"] = 0;
  flags.override_origin["samples"] = "--samples";
  EXPECT_NE(error_of(flags).find("command line (--samples)"), std::string::npos) << error_of(flags);
  in.path = write("scene_bad4.json", "[1, 2]");
  EXPECT_NE(error_of(in).find("must be a JSON object"), std::string::npos) << error_of(in);
}

}  // namespace
}  // namespace optivol

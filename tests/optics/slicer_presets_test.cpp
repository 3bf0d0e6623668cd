// 3D Slicer's volume-rendering presets (.vp, issue 14, part 4) as npm's
// @cornerstonejs/core ships Slicer's strings (scripts/derive-slicer-presets.py),
// against the colours and opacities VTK's vtkColorTransferFunction and
// vtkPiecewiseFunction give the same points.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "optivol/error.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/scene/scene.h"
#include "optivol/util/mapped_file.h"
#include "test_util.h"

namespace optivol {
namespace {

std::string data(const std::string& name) { return test::data_dir() + "/" + name; }

// Every preset at 401 values across its points: the colour (RGB, linear
// between the points like optivol's TF: float rounding, 1e-5) and the
// opacity 1 - exp(-tau u) against VTK's linear opacity times the constant
// gradient opacity (the tau pieces subdivided until within 2e-4: bound
// 1e-3), u = 1 and u = 2.5 (the unit distance only rescales tau).
TEST(SlicerPresets, ColourAndOpacityMatchVtk) {
  const std::string rp = data("presets/slicer/reference.json");
  if (!std::ifstream(rp).good()) GTEST_FAIL() << "missing " << rp << ": run scripts/fetch-data.sh";
  const auto ref = nlohmann::json::parse(read_text_file(rp));
  int checked = 0;
  for (const auto& [name, e] : ref.items()) {
    for (float u : {1.0f, 2.5f}) {
      const SlicerPreset p = load_slicer_preset(data("presets/slicer/" + name + ".vp"), u);
      EXPECT_EQ(p.shade, e["shade"].get<bool>()) << name;
      EXPECT_FLOAT_EQ(p.diffuse, e["diffuse"].get<float>()) << name;
      EXPECT_FLOAT_EQ(p.specular_power, e["specular_power"].get<float>()) << name;
      const TransferFunctionView v = p.tf.view();
      const double g = e["gradient_opacity"];
      for (size_t k = 0; k < e["x"].size(); ++k) {
        const float x = e["x"][k];
        const Rgb c = v.color(x);
        for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(c[ch], e["rgb"][k][ch].get<double>(), 1e-5) << name << " at " << x;
        const double want = std::fmin(1.0, e["opacity"][k].get<double>() * g);
        ASSERT_NEAR(1 - std::exp(-double(v(x).tau) * u), std::fmin(want, 0.999999), 1e-3) << name << " at " << x;
      }
    }
    ++checked;
  }
  EXPECT_EQ(checked, 26);
}

// A .vp as the scene's TF sets the shading keys not given: VTK's ambient,
// diffuse, specular and power as Blinn-Phong's glow, kd, ks and shininess,
// kd + ks scaled to 1 where they exceed it (CT-Bone: 0.9 + 0.2); a key given
// on the command line wins; a gradient opacity that varies is an error.
TEST(SlicerPresets, SceneTakesTheShadingOfThePreset) {
  const std::string vp = data("presets/slicer/CT-Bone.vp");
  if (!std::ifstream(vp).good()) GTEST_FAIL() << "run scripts/fetch-data.sh";
  SceneInput in;
  in.overrides = {{"volume", data("heart.vti")}, {"tf", vp}};
  Scene s = load_scene(in);
  EXPECT_EQ(s.options.shading, ShadingChoice::BlinnPhong);
  EXPECT_NEAR(s.options.kd, 0.9 / 1.1, 1e-6);
  EXPECT_NEAR(s.options.ks, 0.2 / 1.1, 1e-6);
  EXPECT_FLOAT_EQ(s.options.shininess, 10);
  EXPECT_FLOAT_EQ(s.options.glow, 0.1f);
  in.overrides["shininess"] = 40;
  EXPECT_FLOAT_EQ(load_scene(in).options.shininess, 40);
  const std::string text = "1\n1\n0.9\n0.1\n0.2\n10\n4 0 0 100 1\n6 0 0.2 50 1 100 1\n8 0 0 0 0 100 1 1 1\n";
  EXPECT_THROW(parse_slicer_preset(text, "varying.vp"), Error);
  EXPECT_THROW(parse_slicer_preset("1\n1\n", "short.vp"), Error);
}

}  // namespace
}  // namespace optivol

// 3D Slicer's volume-rendering presets (.vp, issue 14, part 4) as npm's
// @cornerstonejs/core ships Slicer's strings (scripts/derive-slicer-presets.py),
// against the colours and opacities VTK's vtkColorTransferFunction and
// vtkPiecewiseFunction give the same points.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "json_file.h"
#include "optivol/error.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/optics/transfer_function_2d.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/scene/scene.h"
#include "test_util.h"

namespace optivol {
namespace {

using test::data;

// Every preset at 401 values across its points: the colour (RGB, linear
// between the points like optivol's TF: float rounding, 1e-5) and the
// opacity 1 - exp(-tau u) against VTK's linear opacity times the constant
// gradient opacity (the tau pieces subdivided until within 2e-4: bound
// 1e-3), u = 1 and u = 2.5 (the unit distance only rescales tau).
TEST(SlicerPresets, ColourAndOpacityMatchVtk) {
  const std::string rp = data("presets/slicer/reference.json");
  if (!std::ifstream(rp).good()) GTEST_FAIL() << "missing " << rp << ": run scripts/fetch-data.sh";
  const auto ref = test::json_file(rp);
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
// on the command line wins; a gradient opacity that varies makes the TF the
// separable 2D TF.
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
  EXPECT_TRUE(parse_slicer_preset(text, "varying.vp").tf2d) << "a varying gradient opacity gives a 2D TF";
  EXPECT_FALSE(load_slicer_preset(vp).tf2d) << "a constant one folds into the 1D TF";
  in.overrides["tf"] = data("presets/slicer/varying/CT-Bone-ramp.vp");
  EXPECT_TRUE(load_scene(in).options.tf2d) << "the scene renders the separable 2D TF";
  EXPECT_THROW(parse_slicer_preset("1\n1\n", "short.vp"), Error);
}

// A gradient opacity that varies (CT-Bone with a ramp, as Slicer's editor
// makes one, with a repeated point: VTK keeps the later): the separable 2D
// TF, whose opacity per unit distance u, 1 - exp(-tau u), is VTK's scalar
// opacity times its gradient opacity, and whose colour C / tau is VTK's, at
// 301 values by 91 gradient magnitudes. Both are evaluated exactly (the
// breakpoints merged), so the bound is float rounding: 1e-5.
TEST(SlicerPresets, VaryingGradientOpacityIsTheSeparable2dTfVtkDefines) {
  const std::string rp = data("presets/slicer/varying/reference.json");
  if (!std::ifstream(rp).good()) GTEST_FAIL() << "missing " << rp << ": run scripts/fetch-data.sh";
  const auto ref = test::json_file(rp);
  for (float u : {1.0f, 2.5f}) {
    const SlicerPreset p = load_slicer_preset(data("presets/slicer/varying/CT-Bone-ramp.vp"), u);
    ASSERT_TRUE(p.tf2d);
    const TransferFunction2DView t = p.tf2d->view();
    for (size_t i = 0; i < ref["x"].size(); i += 3)
      for (size_t j = 0; j < ref["g"].size(); ++j) {
        const float x = ref["x"][i], g = ref["g"][j];
        const Optical o = t(x, g);
        const double want =
            std::fmin(ref["opacity"][i].get<double>() * ref["gradient_opacity"][j].get<double>(), 0.999999);
        ASSERT_NEAR(1 - std::exp(-double(o.tau) * u), want, 1e-5) << "at " << x << ", " << g;
        if (o.tau > 1e-3f) {
          for (int c = 0; c < 3; ++c) ASSERT_NEAR(o.C[c] / o.tau, ref["rgb"][i][c].get<double>(), 1e-5) << x;
        }
      }
    EXPECT_TRUE(p.tf2d->is_zero(-3024, -20)) << "zero scalar opacity below -16";
    EXPECT_FALSE(p.tf2d->is_zero(-3024, 0));
  }
}

// The separable 2D TF in a render, on the field f = 80 x over the unit cube
// (gradient magnitude 80 per world unit everywhere; the on-the-fly central
// differences are exact for a linear field): with a constant scalar opacity
// 0.5 and the gradient opacity 0.3 + 0.6 (g - 40) / 80 between 40 and 120,
// tau = -ln(1 - 0.5 b(80)) = -ln(0.7) along the whole unit chord, so a ray
// along x has opacity 0.3 exactly (constant tau: the exact scheme is exact);
// on f = 20 x, b(20) = 0.15 and the opacity 0.075.
TEST(SlicerPresets, SeparableTfRendersTheOpacityOfTheGradientMagnitude) {
  const std::vector<double> ramp = {0, 0, 40, 0.3, 120, 0.9, 400, 1};
  const auto tf2d = separable_slicer_tf({0, 0.5, 1000, 0.5}, ramp, {0, 1, 1, 1, 1000, 1, 1, 1}, 1.0f, "test");
  for (float k : {80.0f, 20.0f}) {
    const auto v = test::unit_volume(33, [k](float x, float, float) { return k * x; });
    RenderOptions o = test::exact_options();
    o.tf2d = tf2d;
    o.gradient_storage = "on-the-fly";
    const TransferFunction unused({{0, 0, 0, 0, 0}}, false);
    const Image img = GridRenderer(v).render(unused, test::x_axis_camera(), o);
    const double b = k == 80.0f ? 0.6 : 0.15;
    EXPECT_NEAR(img.pixel(0, 0)[3], 1 - (1 - 0.5 * b), 1e-5) << k;
  }
}

}  // namespace
}  // namespace optivol

// ParaView colour-map presets (issue 14, part 4) as vtk.js ships them
// (scripts/derive-presets.py), against the colours VTK's own
// vtkColorTransferFunction computes for each preset in its colour space.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "json_file.h"
#include "optivol/error.h"
#include "optivol/optics/transfer_function.h"
#include "test_util.h"

namespace optivol {
namespace {

using test::data;
const std::string kMaps = "presets/vtkjs-colormaps.json";

#define REQUIRE_PRESETS()                                          \
  if (!std::ifstream(data("presets/vtkjs-reference.json")).good()) \
  GTEST_FAIL() << "missing " << data("presets/vtkjs-reference.json") << ": run scripts/fetch-data.sh"

TfLoadOptions with_opacity(const std::string& name, float lo, float hi) {
  TfLoadOptions o;
  o.preset = name;
  o.opacity = {{lo, 0.5f}, {hi, 0.5f}};
  return o;
}

// Every preset with RGBPoints (124: RGB, HSV, Lab/CIELAB, Diverging) at 201
// values across its range. RGB presets are piecewise linear like optivol's
// TF: float rounding, 1e-5. The other spaces are resampled into RGB pieces,
// each halved until its midpoint lies within 2e-4 of the chord; a smooth
// curve's chord error is largest mid-piece, so about that, a little more
// where the midpoint test undersamples a kink (the gamut clip): measured
// 4e-4 over every preset. Bound 1e-3, far below a colour space mistaken for
// another (0.05 and more, checked below).
TEST(ParaViewPresets, ColoursMatchVtkColorTransferFunction) {
  REQUIRE_PRESETS();
  const auto ref = test::json_file(data("presets/vtkjs-reference.json"));
  int checked = 0;
  double worst_space = 0;
  for (const auto& [name, e] : ref.items()) {
    const auto& xs = e["x"];
    const float lo = xs.front(), hi = xs.back();
    const TransferFunction tf = load_transfer_function(data(kMaps), with_opacity(name, lo, hi));
    const TransferFunctionView v = tf.view();
    const bool rgb = e["space"] == "RGB";
    double worst = 0;
    for (size_t k = 0; k < xs.size(); ++k) {
      const Rgb c = v.color(xs[k].get<float>());
      for (int ch = 0; ch < 3; ++ch) worst = std::fmax(worst, std::fabs(c[ch] - e["rgb"][k][ch].get<double>()));
    }
    EXPECT_LE(worst, rgb ? 1e-5 : 1e-3) << name << " (" << e["space"].get<std::string>() << ")";
    if (!rgb) worst_space = std::fmax(worst_space, worst);
    ++checked;
  }
  EXPECT_EQ(checked, 124);
  std::printf("worst colour-space resampling error over the presets: %.3g\n", worst_space);
  // A diverging preset read as plain RGB is visibly another map.
  TfLoadOptions o = with_opacity("Cool to Warm", 0, 1);
  const TransferFunction div = load_transfer_function(data(kMaps), o);
  auto maps = test::json_file(data(kMaps));
  for (auto& m : maps)
    if (m.value("Name", "") == "Cool to Warm") m["ColorSpace"] = "RGB";
  const TransferFunction lin = parse_transfer_function(maps.dump(), "rgb copy", o);
  double d = 0;
  for (int k = 0; k <= 100; ++k) {
    const float x = float(k) / 100;
    for (int ch = 0; ch < 3; ++ch) d = std::fmax(d, std::fabs(div.view().color(x)[ch] - lin.view().color(x)[ch]));
  }
  EXPECT_GT(d, 0.05);
}

// A file of many maps: no name is an error listing some; an unknown name is
// an error; a colour-only preset without an opacity names tf_opacity; the
// given opacity becomes tau = -ln(1 - a)/u at its points.
TEST(ParaViewPresets, PickedByNameWithTheirOpacity) {
  REQUIRE_PRESETS();
  auto error = [&](const TfLoadOptions& o) {
    try {
      load_transfer_function(data(kMaps), o);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string m = error(TfLoadOptions{});
  EXPECT_NE(m.find("colour maps; choose one by name"), std::string::npos) << m;
  EXPECT_NE(m.find("Cool to Warm"), std::string::npos) << m;
  m = error(with_opacity("No Such Map", 0, 1));
  EXPECT_NE(m.find("no colour map named 'No Such Map'"), std::string::npos) << m;
  TfLoadOptions bare;
  bare.preset = "Viridis (matplotlib)";
  m = error(bare);
  EXPECT_NE(m.find("tf_opacity"), std::string::npos) << m;
  TfLoadOptions o = with_opacity("Viridis (matplotlib)", 0, 1);
  o.opacity = {{0.0f, 0.0f}, {1.0f, 0.75f}};
  o.unit_distance = 2;
  const TransferFunction tf = load_transfer_function(data(kMaps), o);
  EXPECT_NEAR(tf.view()(1.0f).tau, -std::log(0.25) / 2, 1e-5);
  EXPECT_NEAR(tf.view()(0.0f).tau, 0, 1e-7);
  EXPECT_EQ(tf.unit_distance(), 2.0f);
}

// Rescaled to the data's range [100, 300]: the colour at 100 + 200 (x - x0) /
// (xN - x0) is VTK's colour at x (the same bounds as above: 1e-3 for the
// Lab, HSV and diverging maps, 1e-5 for an RGB one).
TEST(ParaViewPresets, RescaledToTheDataRange) {
  REQUIRE_PRESETS();
  const auto ref = test::json_file(data("presets/vtkjs-reference.json"));
  for (const char* name : {"Viridis (matplotlib)", "Black-Body Radiation", "Blue to Red Rainbow", "Cool to Warm"}) {
    const auto& e = ref[name];
    TfLoadOptions o = with_opacity(name, 100, 300);
    o.rescale = true;
    o.range_lo = 100;
    o.range_hi = 300;
    const TransferFunction tf = load_transfer_function(data(kMaps), o);
    const auto& xs = e["x"];
    const double x0 = xs.front(), xn = xs.back();
    const bool rgb = e["space"] == "RGB";
    for (size_t k = 0; k < xs.size(); k += 10) {
      const float v = float(100 + 200 * (xs[k].get<double>() - x0) / (xn - x0));
      const Rgb c = tf.view().color(v);
      for (int ch = 0; ch < 3; ++ch)
        EXPECT_NEAR(c[ch], e["rgb"][k][ch].get<double>(), rgb ? 1e-5 : 1e-3) << name << " at " << v;
    }
  }
}

}  // namespace
}  // namespace optivol

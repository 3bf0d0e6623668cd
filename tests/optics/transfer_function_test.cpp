#include "optivol/optics/transfer_function.h"

#include <gtest/gtest.h>

#include <random>

#include "optivol/error.h"

namespace optivol {
namespace {

// Direct piecewise-linear evaluation in double, independent of the bin table.
double direct_tau(const std::vector<TfPoint>& p, double v) {
  if (v < p.front().value) return p.front().tau;
  if (v >= p.back().value) return p.back().tau;
  size_t k = 0;
  while (k + 1 < p.size() && p[k + 1].value <= v) ++k;
  const TfPoint &a = p[k], &b = p[k + 1];
  return a.tau + (v - a.value) / (double(b.value) - a.value) * (double(b.tau) - a.tau);
}

TEST(TransferFunction, ExactPiecewiseLinearEvaluationIncludingSteps) {
  std::vector<TfPoint> pts = {{-1, 0, 0, 0, 0},         {0.1f, 1, 0, 0, 2}, {0.1f, 0, 1, 0, 7},
                              {0.1000001f, 0, 0, 1, 1}, {0.5f, 1, 1, 1, 3}, {2, 0.5f, 0.5f, 0.5f, 0}};
  TransferFunction tf(pts, false);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-2, 3);
  for (int i = 0; i < 200000; ++i) {
    const float v = u(rng);
    // float evaluation of a + b v: error a few ulps of the largest term.
    EXPECT_NEAR(tf(v).tau, direct_tau(pts, v), 2e-5) << v;
  }
  for (const TfPoint& p : pts)
    EXPECT_NEAR(tf(std::nextafter(p.value, 10.f)).tau, direct_tau(pts, std::nextafter(p.value, 10.f)), 2e-4);
  // Clamped outside, the step is right-continuous.
  EXPECT_FLOAT_EQ(tf(-5).tau, 0);
  EXPECT_FLOAT_EQ(tf(9).tau, 0);
  EXPECT_FLOAT_EQ(tf(0.1f).tau, 7);
}

TEST(TransferFunction, SourceTermIsTauTimesColourOrPremultiplied) {
  TransferFunction particle({{0, 0.5f, 0.25f, 1, 2}, {1, 0.5f, 0.25f, 1, 4}}, false);
  const Optical o = particle(0.5f);
  EXPECT_FLOAT_EQ(o.tau, 3);
  EXPECT_FLOAT_EQ(o.C.x, 1.5f);  // C = tau c (eq. 2 -> eq. 3)
  TransferFunction premul({{0, 0.5f, 0.25f, 1, 0}, {1, 0.5f, 0.25f, 1, 0}}, true);
  EXPECT_FLOAT_EQ(premul(0.5f).C.x, 0.5f);  // emission without absorption
}

TEST(TransferFunction, IsZeroFindsEveryNonZeroPiece) {
  TransferFunction tf({{0, 1, 1, 1, 0}, {0.4f, 1, 1, 1, 0}, {0.5f, 1, 1, 1, 1}, {0.6f, 1, 1, 1, 0}}, false);
  EXPECT_TRUE(tf.is_zero(0, 0.4f));
  EXPECT_FALSE(tf.is_zero(0, 0.45f));
  EXPECT_FALSE(tf.is_zero(0.41f, 0.59f));
  EXPECT_TRUE(tf.is_zero(0.6f, 5));
  TransferFunction premul({{0, 0, 0, 0, 0}, {1, 0.2f, 0, 0, 0}}, true);
  EXPECT_FALSE(premul.is_zero(0.5f, 0.6f));  // glows with tau = 0
}

TEST(TransferFunction, ParaViewOpacityBecomesTauPerUnitDistance) {
  const std::string pv = R"([{"Name":"t","ColorSpace":"RGB","RGBPoints":[0,1,0,0, 10,0,0,1],
                              "Points":[0,0,0.5,0, 5,0.5,0.5,0, 10,0.9,0.5,0]}])";
  const float u = 2.0f;
  TransferFunction tf = parse_transfer_function(pv, "pv.json", u);
  // VTK's image-data convention (NOTES.md): tau = -ln(1 - a) / u at each breakpoint.
  EXPECT_NEAR(tf(5).tau, -std::log(0.5) / u, 1e-6);
  EXPECT_NEAR(tf(10).tau, -std::log(0.1) / u, 1e-5);
  EXPECT_NEAR(tf(5).C.x / tf(5).tau, 0.5, 1e-6);  // colour exact at the union breakpoint
}

TEST(TransferFunction, BadFilesNameTheProblem) {
  auto msg = [](const std::string& text) {
    try {
      parse_transfer_function(text, "tf.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(msg(R"({"points": [[0,1,1,1,1]], "colour": "x"})").find("unknown key 'colour'"), std::string::npos);
  EXPECT_NE(msg(R"({"points": [[1,1,1,1,1],[0,1,1,1,1]]})").find("sorted"), std::string::npos);
  EXPECT_NE(msg(R"({"points": [[0,1,1,1,-1]]})").find("tau must be >= 0"), std::string::npos);
  EXPECT_NE(msg(R"({"points": [[0,1,1]]})").find("points[0]"), std::string::npos);
  EXPECT_NE(msg("{nope").find("tf.json: invalid JSON"), std::string::npos);
  // Per-channel tau: one width for every point, particle colour only, tau >= 0.
  EXPECT_NE(msg(R"({"points": [[0,1,1,1,1,1,1],[1,1,1,1,1]]})").find("points[1]' must have 7"), std::string::npos);
  EXPECT_NE(msg(R"({"points": [[0,1,1,1,1,2,3]], "color": "premultiplied"})").find("particle colour"),
            std::string::npos);
  EXPECT_NE(msg(R"({"points": [[0,1,1,1,1,-2,3]]})").find("tau must be finite and >= 0"), std::string::npos);
}

// [v, r, g, b, tau_r, tau_g, tau_b]: the per-channel extinction, exact at and
// between the breakpoints, and a grey tau that is the channels' maximum at
// each breakpoint, so that it bounds every channel everywhere (the majorant)
// and is zero exactly where all are (empty space).
TEST(TransferFunction, PerChannelTau) {
  const TransferFunction tf = parse_transfer_function(
      R"({"points": [[0, 0.5, 0.6, 0.7, 1, 2, 0], [1, 0.5, 0.6, 0.7, 4, 0, 3], [2, 0, 0, 0, 0, 0, 0]]})", "tf.json");
  ASSERT_NE(tf.extinction(), nullptr);
  const TransferFunction& e = *tf.extinction();
  for (float v : {0.0f, 0.25f, 0.5f, 1.0f, 1.5f, 2.0f}) {
    const float w = v <= 1 ? v : v - 1;
    const float r = v <= 1 ? 1 + 3 * w : 4 * (1 - w), g = v <= 1 ? 2 * (1 - w) : 0, b = v <= 1 ? 3 * w : 3 * (1 - w);
    const Rgb t = e.view().color(v);
    EXPECT_NEAR(t.x, r, 1e-6f) << v;
    EXPECT_NEAR(t.y, g, 1e-6f) << v;
    EXPECT_NEAR(t.z, b, 1e-6f) << v;
    EXPECT_GE(tf(v).tau + 1e-6f, std::fmax(r, std::fmax(g, b))) << v;
  }
  EXPECT_FLOAT_EQ(tf(0).tau, 2);
  EXPECT_FLOAT_EQ(tf(1).tau, 4);
  EXPECT_FLOAT_EQ(tf.max_tau(0, 0.5f), 3);
  EXPECT_TRUE(tf.is_zero(2, 3));
  EXPECT_FALSE(tf.is_zero(1.5f, 3));
  // A grey TF has no extinction table.
  EXPECT_EQ(parse_transfer_function(R"({"points": [[0, 1, 1, 1, 1]]})", "tf.json").extinction(), nullptr);
}

}  // namespace
}  // namespace optivol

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

// The prefix count against the definition: zero over [lo, hi] iff both ends
// and every breakpoint strictly inside are zero (each piece is linear), the
// ends by direct evaluation in double. Random TFs of 2-60 points with zero
// runs and steps, particle and premultiplied; lo and hi drawn from the
// breakpoints themselves (the edge cases), midpoints and uniform values.
TEST(TransferFunction, IsZeroByPrefixCountMatchesTheDefinition) {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<float> u(0, 1);
  int checked = 0, zero = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const bool premul = trial % 3 == 0;
    const int n = 2 + int(rng() % 59);
    std::vector<TfPoint> pts;
    float x = u(rng);
    bool dark = true;
    for (int i = 0; i < n; ++i) {
      if (u(rng) < 0.25f) dark = !dark;  // runs of dark and lit points
      const bool step = u(rng) < 0.15f;
      if (!step) x += 0.01f + u(rng);
      const float c = premul && u(rng) < 0.3f ? u(rng) : 0.0f;
      pts.push_back({x, dark ? c : u(rng), u(rng), u(rng), dark ? 0.0f : u(rng) * 5});
    }
    const TransferFunction tf(pts, premul);
    auto point_zero = [&](const TfPoint& p) { return p.tau == 0 && (!premul || (p.r == 0 && p.g == 0 && p.b == 0)); };
    auto end_zero = [&](float v) {
      const Optical o = tf(v);
      return o.tau == 0 && o.C.x == 0 && o.C.y == 0 && o.C.z == 0 && direct_tau(pts, v) == 0;
    };
    auto pick = [&]() {
      const int k = int(rng() % 4);
      const size_t i = rng() % pts.size();
      if (k == 0) return pts[i].value;
      if (k == 1 && i + 1 < pts.size()) return 0.5f * (pts[i].value + pts[i + 1].value);
      return pts.front().value - 1 + u(rng) * (pts.back().value - pts.front().value + 2);
    };
    for (int q = 0; q < 50; ++q) {
      float lo = pick(), hi = pick();
      if (hi < lo) std::swap(lo, hi);
      bool expect = end_zero(lo) && end_zero(hi);
      for (const TfPoint& p : pts)
        if (p.value > lo && p.value < hi && !point_zero(p)) expect = false;
      ASSERT_EQ(tf.is_zero(lo, hi), expect) << "trial " << trial << " [" << lo << ", " << hi << "]";
      ++checked;
      zero += expect ? 1 : 0;
    }
  }
  // Both answers occur often enough for the comparison to mean something.
  EXPECT_GT(zero, checked / 20);
  EXPECT_LT(zero, checked * 19 / 20);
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
  // Between breakpoints ParaView's opacity is linear, tau = -ln(1 - a)/u is
  // not: the intervals are subdivided until the opacity of tau's chord is
  // within 2e-4 of the linear one (a tau chord alone gave 0.293 at x = 2.5
  // where a = 0.25). Bound 5e-4 (the subdivision's own rounding).
  for (float x = 0; x <= 10; x += 0.37f) {
    const double a = x <= 5 ? 0.1 * x : 0.5 + 0.08 * (x - 5);
    EXPECT_NEAR(1 - std::exp(-tf(x).tau * u), a, 5e-4) << x;
  }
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

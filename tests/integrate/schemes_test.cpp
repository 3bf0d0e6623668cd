// Known answers for the segment schemes of survey §2.2-2.3, through the whole
// render pipeline (traversal, scheme, compositing).
#include <gtest/gtest.h>

#include "test_util.h"

namespace optivol {
namespace {

using test::axis_camera;
using test::exact_options;
using test::unit_volume;

// Homogeneous medium: tau and c constant over the unit cube (D = 1 along the ray).
constexpr float kTau = 2.0f;
const Rgb kC(0.8f, 0.5f, 0.2f);
const std::array<float, 3> kB{0.1f, 0.2f, 0.3f};

TransferFunction constant_tf() {
  return TransferFunction({{0, kC.x, kC.y, kC.z, kTau}, {1, kC.x, kC.y, kC.z, kTau}}, false);
}

Rgb render_box(const std::string& scheme, float step, bool jitter, const std::string& order = "front-to-back",
               uint64_t seed = 0) {
  auto v = unit_volume(5, [](float, float, float) { return 0.5f; });
  RenderOptions o = exact_options();
  o.scheme = scheme;
  o.step = step;
  o.jitter = jitter;
  o.seed = seed;
  o.order = order;
  o.background = kB;
  const Image img = render(*v, constant_tf(), axis_camera(), o);
  return Rgb(img.rgba[0], img.rgba[1], img.rgba[2]);
}

double closed_form(int ch, double D = 1.0) {
  const double c[3] = {kC.x, kC.y, kC.z};
  return c[ch] * (1 - std::exp(-kTau * D)) + std::exp(-kTau * D) * kB[ch];
}

TEST(Schemes, ExactIsExactForHomogeneousBoxWhateverTheStep) {
  // Iteration B integrates piecewise-constant media exactly; what remains is
  // float rounding: ~1 ulp (6e-8) per step for the product T and the sum E,
  // so up to ~400 steps the relative error stays below 1e-6 + 400 * 6e-8 / 4.
  for (float step : {1.0f, 0.37f, 0.1f, 0.0123f, 0.0025f}) {
    for (bool jitter : {false, true}) {
      const Rgb e = render_box("exact", step, jitter);
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(e[c], closed_form(c), 1e-6 * closed_form(c) + 6e-6 * closed_form(c) * (step < 0.005f))
            << "step " << step << " jitter " << jitter << " channel " << c;
    }
  }
}

TEST(Schemes, RiemannConvergesAtFirstOrder) {
  // Iteration A with the sample at the left end: E(ds) = tau c ds (1 - e^{-tau D}) / (1 - e^{-tau ds}) + ...
  // whose error is (tau ds / 2) c (1 - e^{-tau D}) + O(ds^2): halving ds halves it.
  double prev = 0;
  for (float step : {0.04f, 0.02f, 0.01f, 0.005f}) {
    const Rgb e = render_box("riemann", step, false);
    const double err = std::fabs(e[0] - closed_form(0));
    const double leading = 0.5 * kTau * step * kC.x * (1 - std::exp(-kTau));
    EXPECT_NEAR(err, leading, 0.15 * leading) << "step " << step;
    if (prev > 0) {
      EXPECT_NEAR(err / prev, 0.5, 0.05) << "step " << step;
    }
    prev = err;
  }
}

TEST(Schemes, TaylorMatchesItsOwnClosedFormAndConvergesAtFirstOrder) {
  // With T_step = 1 - tau ds and E_step = c tau ds (eq. 4), n full steps give
  // E = c (1 - (1 - tau ds)^n) + (1 - tau ds)^n B exactly.
  double prev = 0;
  for (int n : {25, 50, 100, 200}) {
    const float step = 1.0f / float(n);
    const Rgb e = render_box("taylor", step, false);
    const double Tn = std::pow(1.0 - double(kTau) * step, n);
    EXPECT_NEAR(e[0], kC.x * (1 - Tn) + Tn * kB[0], 2e-5) << "n " << n;
    const double err = std::fabs(e[0] - closed_form(0));
    if (prev > 0) {
      EXPECT_NEAR(err / prev, 0.5, 0.05) << "n " << n;
    }
    prev = err;
  }
}

// The grid kernels are instantiated once for the three schemes and switch
// per segment on the frame's (integrate/any_scheme.h): every path must take
// the frame's scheme, not the default (exact). The homogeneous box through
// each path that is not the packet kernel of the tests above: the scalar
// kernel (--no-simd), back to front, per-channel tau, the continuous
// refraction tracer in a uniform index (a straight path), and a sheared grid
// (the lattice estimator in index space; the shear mixes x and y only, so the
// ray along z still crosses D = 1). Each path's steps are ds apart but for
// the partial ones at the box faces, so each scheme's error is its leading
// term: Riemann (tau ds / 2) c (1 - e^{-tau D}) (its T per step is exact),
// Taylor (c - B) e^{-tau D} tau^2 D ds / 2 (its T is low: (1 - x)^n =
// e^{-n x} (1 - n x^2 / 2 + ...), so more of c and less of B), within 15 %
// at ds = 0.02 as in
// RiemannConvergesAtFirstOrder, where the exact scheme's error is under 1e-5.
TEST(Schemes, EveryGridPathIntegratesWithTheFramesScheme) {
  const float step = 0.02f;
  const auto box = unit_volume(5, [](float, float, float) { return 0.5f; });
  GridGeometry sheared = box->geometry();
  sheared.direction = {1, 0.3f, 0, 0, 1, 0, 0, 0, 1};
  sheared.origin = Vec3(-0.15f, 0, 0);
  const auto sheared_box =
      make_float_volume(sheared, std::make_shared<std::vector<float>>(box->sample_count(), 0.5f), "sheared box");
  TransferFunction chromatic = constant_tf();
  chromatic.set_extinction(std::make_shared<TransferFunction>(
      std::vector<TfPoint>{{0, kTau, kTau, kTau, 0}, {1, kTau, kTau, kTau, 0}}, false));
  struct Path {
    const char* name;
    std::function<void(RenderOptions&)> set;
    const Volume* v;
    const TransferFunction* tf;
  };
  const TransferFunction grey = constant_tf();
  const std::vector<Path> paths = {
      {"scalar", [](RenderOptions& o) { o.simd = false; }, box.get(), &grey},
      {"back to front", [](RenderOptions& o) { o.order = "back-to-front"; }, box.get(), &grey},
      {"per-channel tau", [](RenderOptions&) {}, box.get(), &chromatic},
      {"refraction",
       [](RenderOptions& o) {
         o.refraction = "continuous";
         o.refraction_index = {{0.0f, 1.33f}};
       },
       box.get(), &grey},
      {"sheared", [](RenderOptions&) {}, sheared_box.get(), &grey},
  };
  const double D = 1, T = std::exp(-kTau * D);
  const double riemann = 0.5 * kTau * step * kC.x * (1 - T);
  const double taylor = (kC.x - kB[0]) * T * kTau * kTau * D * step / 2;
  for (const Path& p : paths) {
    for (const char* scheme : {"exact", "riemann", "taylor"}) {
      RenderOptions o = exact_options();
      o.scheme = scheme;
      o.step = step;
      o.background = kB;
      p.set(o);
      const double err = render(*p.v, *p.tf, axis_camera(), o).rgba[0] - closed_form(0);
      const std::string s = scheme;
      if (s == "exact")
        EXPECT_NEAR(err, 0.0, 1e-5) << p.name;
      else
        EXPECT_NEAR(err, s == "riemann" ? riemann : taylor, 0.15 * std::fabs(s == "riemann" ? riemann : taylor))
            << p.name << " " << scheme;
    }
  }
}

TEST(Schemes, TaylorClampsOpacityForLargeSteps) {
  // tau ds = 2 > 1: alpha is clamped to 1, so the first segment is opaque and E = c.
  const Rgb e = render_box("taylor", 1.0f, false);
  EXPECT_NEAR(e[0], kC.x, 1e-6);
}

TEST(Schemes, BackToFrontEqualsFrontToBack) {
  for (const char* scheme : {"riemann", "exact", "taylor"})
    for (float step : {0.3f, 0.01f}) {
      const Rgb f = render_box(scheme, step, true, "front-to-back", 7);
      const Rgb b = render_box(scheme, step, true, "back-to-front", 7);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(f[c], b[c], 2e-6) << scheme << " " << step;
    }
}

// tau(s) = a + b s and c(s) = c0 + c1 s along the ray (s = z in [0, 1]),
// through a TF linear in the value f = z.
constexpr double kA = 0.5, kBslope = 3.0, kC0 = 0.2, kC1 = 0.6;

// Closed form: integrating by parts, ∫ T tau c = c0 - T(D) c(D) + c1 ∫ T, with
// T(s) = exp(-(a s + b s^2 / 2)) and ∫_0^D T ds an error-function expression.
double linear_closed_form(double D = 1.0) {
  const double b2 = kBslope / 2;
  const double sq = std::sqrt(b2);
  const double intT = std::sqrt(M_PI) / (2 * sq) * std::exp(kA * kA / (4 * b2)) *
                      (std::erf(sq * (D + kA / (2 * b2))) - std::erf(kA / (2 * sq)));
  const double TD = std::exp(-(kA * D + b2 * D * D));
  return kC0 - TD * (kC0 + kC1 * D) + kC1 * intT;
}

double render_linear(const std::string& scheme, float step) {
  auto v = unit_volume(9, [](float, float, float z) { return z; });
  TransferFunction tf({{0, float(kC0), float(kC0), float(kC0), float(kA)},
                       {1, float(kC0 + kC1), float(kC0 + kC1), float(kC0 + kC1), float(kA + kBslope)}},
                      false);
  RenderOptions o = exact_options();
  o.scheme = scheme;
  o.step = step;
  return render(*v, tf, axis_camera(), o).rgba[0];
}

TEST(Schemes, LinearTauAndColourAgainstClosedForm) {
  const double truth = linear_closed_form();
  // exact (segment means, trapezoid-like): second order, error ratio ~1/4 per halving.
  double prev = 0;
  for (float step : {0.1f, 0.05f, 0.025f}) {
    const double err = std::fabs(render_linear("exact", step) - truth);
    if (prev > 0) {
      EXPECT_NEAR(err / prev, 0.25, 0.06) << "step " << step;
    }
    prev = err;
  }
  EXPECT_LT(std::fabs(render_linear("exact", 0.005f) - truth), 1e-4);
  // riemann: first order.
  const double e1 = std::fabs(render_linear("riemann", 0.02f) - truth);
  const double e2 = std::fabs(render_linear("riemann", 0.01f) - truth);
  EXPECT_NEAR(e2 / e1, 0.5, 0.06);
}

}  // namespace
}  // namespace optivol

// Tabulated BRDFs and BTDFs (issue 4 §2, survey §3.2): the n x n table
// against the models it samples (exact at the nodes, second-order
// convergence between them), the MERL reader against a file of known
// content, Hanrahan–Krueger's layer against reciprocity and its thin-layer
// limit, and the BTDF lighting a sample from behind.
#include "optivol/optics/brdf_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include "optivol/error.h"
#include "optivol/optics/brdf.h"
#include "optivol/render/grid_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3 dir(double theta, double phi) {
  return Vec3(float(std::sin(theta) * std::cos(phi)), float(std::sin(theta) * std::sin(phi)), float(std::cos(theta)));
}

TEST(BrdfTable, ExactAtNodesAndSecondOrderBetween) {
  BrdfParams p;
  p.kd = 0.3f;
  p.ks = 0.5f;
  p.shininess = 8;
  const Vec3 n(0, 0, 1);
  // Lambert is constant: the table returns it everywhere.
  const auto lam = tabulate("lambert", false, p, 0, 1, 0, 4, "test");
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 100; ++i) {
    const Vec3 l = dir(u(rng) * kPi / 2, u(rng) * 2 * kPi), v = dir(u(rng) * kPi / 2, u(rng) * 2 * kPi);
    EXPECT_NEAR(lam->view().lookup(l, v).x, 0.3 / kPi, 1e-6);
  }
  // Blinn–Phong: at the sample directions the lookup is the model; between
  // them bilinear interpolation errs by O(h^2): halving the angular step
  // divides the RMS error by about 4 (3 allowing for the curvature of the
  // lobe varying across cells). Pairs inside the sampled theta range, where
  // the lookup interpolates rather than clamps: theta in [pi/32, 15 pi/32].
  const auto t8 = tabulate("blinn-phong", false, p, 0, 1, 0, 8, "test");
  const auto t16 = tabulate("blinn-phong", false, p, 0, 1, 0, 16, "test");
  for (int k = 0; k < 8 * 32; k += 7) {  // n = 8 x 32 directions
    const Vec3 l = t8->direction(k), v = t8->direction((k * 13) % (8 * 32));
    EXPECT_NEAR(t8->view().lookup(l, v).x, brdf(ShadingModel::BlinnPhong, p, n, l, v), 2e-5);
  }
  double e8 = 0, e16 = 0;
  const int N = 4000;
  for (int i = 0; i < N; ++i) {
    const double lo = kPi / 32, hi = 15 * kPi / 32;
    const Vec3 l = dir(lo + (hi - lo) * u(rng), u(rng) * 2 * kPi), v = dir(lo + (hi - lo) * u(rng), u(rng) * 2 * kPi);
    const double f = brdf(ShadingModel::BlinnPhong, p, n, l, v);
    e8 += std::pow(t8->view().lookup(l, v).x - f, 2);
    e16 += std::pow(t16->view().lookup(l, v).x - f, 2);
  }
  e8 = std::sqrt(e8 / N);
  e16 = std::sqrt(e16 / N);
  EXPECT_GT(e8 / e16, 3.0) << e8 << " " << e16;
  EXPECT_LT(e8 / e16, 6.0) << e8 << " " << e16;
}

// A MERL file whose red plane is (theta_h index + 1) / 90 in 1/sr, and
// whose green and blue are constant 0.2 and 0.1 (1/sr) after the scales.
std::string write_merl(const std::string& name, bool truncate) {
  const std::string path = std::string(::testing::TempDir()) + name;
  std::ofstream f(path, std::ios::binary);
  const int32_t dims[3] = {90, 90, 180};
  f.write(reinterpret_cast<const char*>(dims), sizeof dims);
  const size_t plane = size_t(90) * 90 * 180;
  std::vector<double> d(3 * plane);
  for (size_t i = 0; i < plane; ++i) {
    const size_t ih = i / (90 * 180);
    d[i] = double(ih + 1) / 90 * 1500;
    d[plane + i] = 0.2 * 1500 / 1.15;
    d[2 * plane + i] = 0.1 * 1500 / 1.66;
  }
  f.write(reinterpret_cast<const char*>(d.data()), std::streamsize(d.size() * sizeof(double) - (truncate ? 800 : 0)));
  return path;
}

TEST(Merl, ReadsTheBinaryFormatAndIndexesByHalfAngle) {
  const std::string path = write_merl("optivol_merl.binary", false);
  const MerlBrdf m(path);
  // l = v: the half vector is l, theta_h = theta_l, theta_d = 0; the red
  // plane gives back the theta_h bin, sqrt(theta_h / (pi/2)) * 90.
  for (double th : {0.05, 0.3, 0.7, 1.2}) {
    const Vec3 l = dir(th, 0.4);
    const Rgb f = m(l, l);
    const int ih = int(std::sqrt(th / (kPi / 2)) * 90);
    EXPECT_NEAR(f.x, double(ih + 1) / 90, 1e-6) << th;
    EXPECT_NEAR(f.y, 0.2, 1e-6);
    EXPECT_NEAR(f.z, 0.1, 1e-6);
  }
  // Tabulated through the n x n matrix: green is constant, so exact.
  BrdfParams p;
  const auto t = tabulate("merl:" + path, false, p, 0, 1, 0, 6, "test");
  EXPECT_NEAR(t->view().lookup(dir(0.4, 0), dir(0.9, 2)).y, 0.2, 1e-6);
  // A truncated file, a wrong header: errors naming the file.
  for (const std::string& bad : {write_merl("optivol_merl_short.binary", true)}) {
    try {
      MerlBrdf b(bad);
      ADD_FAILURE();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("optivol_merl_short.binary"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    }
  }
  const std::string wrong = std::string(::testing::TempDir()) + "optivol_merl_wrong.binary";
  {
    std::ofstream f(wrong, std::ios::binary);
    const int32_t dims[3] = {90, 90, 360};
    f.write(reinterpret_cast<const char*>(dims), sizeof dims);
  }
  EXPECT_THROW(MerlBrdf{wrong}, Error);
}

TEST(HanrahanKrueger, ReciprocalBoundedAndThinLayerLimit) {
  // Reciprocity of both lobes; single scattering returns at most the albedo
  // (integral of (f_r + f_t) cos over both hemispheres <= omega, by a
  // 2D midpoint rule fine enough for the smooth lobes: 1% slack); for a thin
  // layer f_r -> omega p tau / (mu_l mu_v).
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.05, 1.5);
  for (int i = 0; i < 100; ++i) {
    const Vec3 a = dir(u(rng), 3 * u(rng)), b = dir(u(rng), 3 * u(rng));
    EXPECT_NEAR(hanrahan_krueger_reflect(a, b, 0.8f, 1.0f, 0.3f), hanrahan_krueger_reflect(b, a, 0.8f, 1.0f, 0.3f),
                1e-5);
    const Vec3 bb(b.x, b.y, -b.z);  // below
    EXPECT_NEAR(hanrahan_krueger_transmit(a, bb, 0.8f, 1.0f, 0.3f),
                hanrahan_krueger_transmit(Vec3(-bb.x, -bb.y, -bb.z), Vec3(-a.x, -a.y, -a.z), 0.8f, 1.0f, 0.3f), 1e-5);
  }
  for (double thl : {0.2, 0.8, 1.3}) {
    const Vec3 l = dir(thl, 0);
    double sum = 0;
    const int M = 200;
    for (int a = 0; a < M; ++a)
      for (int b = 0; b < 2 * M; ++b) {
        const double th = (a + 0.5) * (kPi / 2) / M, ph = (b + 0.5) * kPi / M;
        const double dw = std::sin(th) * (kPi / 2 / M) * (kPi / M);
        const Vec3 v = dir(th, ph), vb(v.x, v.y, -v.z);
        sum += (hanrahan_krueger_reflect(l, v, 0.8f, 1.0f, 0.0f) + hanrahan_krueger_transmit(l, vb, 0.8f, 1.0f, 0.0f)) *
               std::cos(th) * dw;
      }
    EXPECT_LE(sum, 0.8 * 1.01) << thl;
    EXPECT_GT(sum, 0.1) << thl;
  }
  const Vec3 l = dir(0.5, 0), v = dir(0.9, 2.0);
  const double p = 1 / (4 * kPi), tau = 1e-3;
  EXPECT_NEAR(hanrahan_krueger_reflect(l, v, 0.5f, float(tau), 0.0f), 0.5 * p * tau / (l.z * v.z),
              2e-3 * 0.5 * p * tau / (l.z * v.z));
}

TEST(BrdfTable, BtdfLightsASampleFromBehind) {
  // f = x seen along +x: the normal faces the eye, and a light travelling
  // toward the eye is behind every surface. A BRDF returns nothing (glow 0:
  // black); Lambertian transmission k_t / pi returns k_t of the unshaded
  // emission (pi f cos, cos = 1).
  const auto v = test::unit_volume(17, [](float x, float, float) { return x; });
  const GridRenderer r(v);
  const TransferFunction tf = test::grey_slab_tf();
  const Camera cam = test::x_axis_camera();
  RenderOptions o = test::exact_options();
  const Image plain = r.render(tf, cam, o);
  o.shading = "brdf-table";
  o.brdf = "lambert";
  o.glow = 0;
  o.lights = {"directional:-1,0,0"};
  o.brdf_samples = 4;
  EXPECT_LT(r.render(tf, cam, o).pixel(0, 0)[0], 1e-7f);
  o.btdf = "lambert";
  o.kt = 0.4f;
  EXPECT_NEAR(r.render(tf, cam, o).pixel(0, 0)[0], 0.4f * plain.pixel(0, 0)[0], 1e-5f);
  o.brdf = "velvet";
  EXPECT_THROW(r.render(tf, cam, o), Error);
}

}  // namespace
}  // namespace optivol

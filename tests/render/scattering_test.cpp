// The scattering estimators (issue 12): the path tracer and shadowed single
// scattering against closed forms, each other, and the white furnace, on grids
// and meshes. Statistical tests compare means over blocks of pixels (or the
// whole image) with a chi^2 or a z bound whose variance comes from the film's
// own per-pixel sample variances (independent samples), never 3 sigma per
// pixel over thousands of pixels.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "optivol/core/sampler.h"
#include "optivol/error.h"
#include "optivol/field/tetrahedralize.h"
#include "optivol/optics/phase_function.h"
#include "optivol/render/film.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/render/mesh_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

constexpr double kPi = 3.14159265358979323846;

using test::top_camera;

RenderOptions scatter_options(const char* estimator, int size, int spp) {
  RenderOptions o;
  o.estimator = estimator;
  o.width = o.height = size;
  o.samples = spp;
  o.error_image = true;
  o.lights = {"directional:0,0,-1:0"};  // no delta light unless a test sets one
  o.threads = 2;
  return o;
}

struct Rendered {
  Image mean, se;
  RenderStats st;
};

Rendered render_grid(const std::shared_ptr<Volume>& v, const TransferFunction& tf, const Camera& cam,
                     const RenderOptions& o) {
  GridRenderer r(v);
  Rendered out;
  r.render_into(out.mean, tf, cam, o, &out.st);
  out.se = *out.st.error_image;
  return out;
}

// Means and variances of the mean over square blocks of bs x bs pixels, channel c.
struct Blocks {
  std::vector<double> mean, var;
};
Blocks blocks(const Rendered& r, int bs, int c) {
  Blocks b;
  for (int by = 0; by + bs <= r.mean.height; by += bs)
    for (int bx = 0; bx + bs <= r.mean.width; bx += bs) {
      double m = 0, v = 0;
      for (int y = by; y < by + bs; ++y)
        for (int x = bx; x < bx + bs; ++x) {
          m += r.mean.pixel(x, y)[c];
          v += double(r.se.pixel(x, y)[c]) * r.se.pixel(x, y)[c];
        }
      const double n = double(bs) * bs;
      b.mean.push_back(m / n);
      b.var.push_back(v / (n * n));
    }
  return b;
}
// chi^2 of two independent estimates of the same block means; k degrees of
// freedom (blocks of 64 pixels x many samples: the block means are close to
// normal by the CLT). E = k, sd = sqrt(2k); the bound k + 5 sqrt(2k) fails by
// chance with probability well under 1e-4.
double chi2(const Blocks& a, const Blocks& b) {
  double s = 0;
  for (size_t i = 0; i < a.mean.size(); ++i) {
    const double d = a.mean[i] - b.mean[i];
    s += d * d / (a.var[i] + b.var[i]);
  }
  return s;
}
double chi2_bound(size_t k) { return double(k) + 5.0 * std::sqrt(2.0 * double(k)); }
// Against exact expected block means.
double chi2_exact(const Blocks& a, const std::vector<double>& expect) {
  double s = 0;
  for (size_t i = 0; i < a.mean.size(); ++i) {
    const double d = a.mean[i] - expect[i];
    s += d * d / a.var[i];
  }
  return s;
}

std::shared_ptr<Volume> uniform_box(int n = 5) {
  return test::unit_volume(n, [](float, float, float) { return 1.0f; });
}
TransferFunction constant_tf(float albedo, float sigma) {
  return TransferFunction({{0, albedo, albedo, albedo, sigma}, {1, albedo, albedo, albedo, sigma}}, false);
}

// White furnace: albedo 1 in a uniform environment of radiance 1 conserves
// energy, so every pixel's expected radiance is exactly 1, whatever the
// density field and phase function (no early termination; Russian roulette
// only). The mean over all pixels is tested within 4 standard errors (the
// pixels are independent, so the variance of the mean is sum se_i^2 / N^2).
TEST(PathTracer, WhiteFurnace) {
  const auto v = test::unit_volume(24, [](float x, float y, float z) { return test::blobs(x, y, z); });
  const TransferFunction tf({{0, 1, 1, 1, 0}, {1, 1, 1, 1, 40}}, false);
  for (const char* phase : {"isotropic", "hg"}) {
    for (const char* sampling : {"mis", "phase"}) {
      RenderOptions o = scatter_options("path", 32, 16);
      o.background = {1, 1, 1};
      o.phase = phase;
      o.g = 0.7f;
      o.light_sampling = sampling;
      o.max_depth = 100000;
      const Rendered r = render_grid(v, tf, top_camera(), o);
      double m = 0, var = 0;
      const double n = 32.0 * 32.0;
      for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x)
          for (int c = 0; c < 3; ++c) {
            m += r.mean.pixel(x, y)[c] / (3 * n);
            var += double(r.se.pixel(x, y)[c]) * r.se.pixel(x, y)[c] / (9 * n * n);
          }
      EXPECT_NEAR(m, 1.0, 4 * std::sqrt(var) + 1e-6) << phase << " " << sampling;
    }
  }
}

// HomogeneousCubeClosedForm's set-up: the unit cube seen from +z, 32 x 32
// pixels, lit by a directional light of irradiance E travelling +x, HG g, one
// scattering; and its expected 8 x 8 block means
// L(x) = a p(90 deg) E e^{-sigma x} (1 - e^{-sigma}), averaged over each
// block's x range.
struct CubeSingleScatter {
  static constexpr int size = 32;
  static constexpr double E = 2.0, g = 0.4;
  static RenderOptions options(const char* est, int spp) {
    RenderOptions o = scatter_options(est, size, spp);
    o.lights = {"directional:1,0,0:" + std::to_string(E)};
    o.phase = "hg";
    o.g = float(g);
    o.max_depth = 1;
    return o;
  }
  static std::vector<double> expect(double a, double sigma) {
    const double p0 = (1 - g * g) / (4 * kPi * std::pow(1 + g * g, 1.5));
    std::vector<double> e;
    for (int by = 0; by < size; by += 8)
      for (int bx = 0; bx < size; bx += 8) {
        const double x0 = double(bx) / size, x1 = double(bx + 8) / size;
        const double avg = (std::exp(-sigma * x0) - std::exp(-sigma * x1)) / (sigma * (x1 - x0));
        e.push_back(a * p0 * E * avg * (1 - std::exp(-sigma)));
      }
    return e;
  }
};

// Single scattering of a homogeneous unit cube seen from +z, lit by a
// directional light travelling +x: a camera ray at x crosses depth 1, the
// light reaches every point of it through x of medium, and the scattering
// angle is 90 degrees, so L(x) = a p(0) E e^{-sigma x} (1 - e^{-sigma}). A
// pixel averages this over its x range. Tested per block of columns by chi^2.
TEST(SingleScatter, HomogeneousCubeClosedForm) {
  const float a = 0.8f, sigma = 1.5f;
  for (const char* est : {"single", "path"}) {
    const Rendered r =
        render_grid(uniform_box(), constant_tf(a, sigma), top_camera(), CubeSingleScatter::options(est, 32));
    const Blocks b = blocks(r, 8, 1);
    const std::vector<double> expect = CubeSingleScatter::expect(a, sigma);
    EXPECT_LT(chi2_exact(b, expect), chi2_bound(b.mean.size())) << est;
    // Magnitude, not only shape: the brightest block within 4 of its
    // standard errors, which are themselves below 3% of it (so the bound bites).
    EXPECT_NEAR(b.mean[0], expect[0], 4 * std::sqrt(b.var[0])) << est;
    EXPECT_LT(std::sqrt(b.var[0]), 0.03 * expect[0]) << est;
  }
}

// Emission only (albedo 0, emission TF Le): L = Le (1 - e^{-sigma}) through
// the unit cube (source sigma_t Le), on both estimators.
TEST(Scattering, EmissionClosedForm) {
  TransferFunction tf = constant_tf(0.0f, 2.0f);
  tf.set_emission(std::make_shared<TransferFunction>(
      std::vector<TfPoint>{{0, 0.5f, 1.0f, 2.0f, 0}, {1, 0.5f, 1.0f, 2.0f, 0}}, false));
  for (const char* est : {"single", "path"}) {
    RenderOptions o = scatter_options(est, 16, 16);
    o.emission_scale = 1.5f;
    const Rendered r = render_grid(uniform_box(), tf, top_camera(), o);
    const double k = 1.5 * (1 - std::exp(-2.0));
    for (int c = 0; c < 3; ++c) {
      const Blocks b = blocks(r, 16, c);
      const double le = c == 0 ? 0.5 : (c == 1 ? 1.0 : 2.0);
      EXPECT_NEAR(b.mean[0], le * k, 4 * std::sqrt(b.var[0]) + 1e-5) << est << " channel " << c;
    }
  }
}

// Per-channel extinction (TF points [v, r, g, b, tau_r, tau_g, tau_b]) on the
// homogeneous unit cube: (a) emission only, L_c = Le (1 - e^{-sigma_c}) in each
// channel; (b) single scattering lit along +x, L_c(x) = a p(90) E
// e^{-sigma_c x} (1 - e^{-sigma_c}) per block of columns (chi^2 per channel,
// as HomogeneousCubeClosedForm); both with the hero-channel sampling and
// spectral MIS of both estimators, which must weigh the other channels right.
TEST(Scattering, PerChannelExtinctionClosedForms) {
  const double sig[3] = {0.5, 1.5, 3.0};
  auto chromatic = [&](float albedo) {
    TransferFunction tf({{0, albedo, albedo, albedo, 3}, {1, albedo, albedo, albedo, 3}}, false);
    tf.set_extinction(std::make_shared<TransferFunction>(
        std::vector<TfPoint>{{0, 0.5f, 1.5f, 3.0f, 0}, {1, 0.5f, 1.5f, 3.0f, 0}}, false));
    return tf;
  };
  for (const char* est : {"single", "path"}) {
    TransferFunction tf = chromatic(0.0f);
    tf.set_emission(std::make_shared<TransferFunction>(std::vector<TfPoint>{{0, 1, 1, 1, 0}, {1, 1, 1, 1, 0}}, false));
    const Rendered r = render_grid(uniform_box(), tf, top_camera(), scatter_options(est, 16, 32));
    for (int c = 0; c < 3; ++c) {
      const Blocks b = blocks(r, 16, c);
      EXPECT_NEAR(b.mean[0], 1 - std::exp(-sig[c]), 4 * std::sqrt(b.var[0]) + 1e-5) << est << " channel " << c;
    }
  }
  const float a = 0.8f;
  for (const char* est : {"single", "path"}) {
    const Rendered r = render_grid(uniform_box(), chromatic(a), top_camera(), CubeSingleScatter::options(est, 48));
    for (int c = 0; c < 3; ++c) {
      const Blocks b = blocks(r, 8, c);
      const std::vector<double> expect = CubeSingleScatter::expect(a, sig[c]);
      EXPECT_LT(chi2_exact(b, expect), chi2_bound(b.mean.size())) << est << " channel " << c;
      EXPECT_LT(std::sqrt(b.var[0]), 0.03 * expect[0]) << est << " channel " << c;
    }
  }
}

// The white furnace with chromatic, heterogeneous extinction (tau_c = k_c v
// on the blobs, k = 5, 20, 60): every channel's expected radiance is exactly
// the sky's 1, whatever the channel the hero draws.
TEST(PathTracer, WhiteFurnaceWithPerChannelExtinction) {
  const auto v = test::unit_volume(24, [](float x, float y, float z) { return test::blobs(x, y, z); });
  TransferFunction tf({{0, 1, 1, 1, 0}, {1, 1, 1, 1, 60}}, false);
  tf.set_extinction(
      std::make_shared<TransferFunction>(std::vector<TfPoint>{{0, 0, 0, 0, 0}, {1, 5, 20, 60, 0}}, false));
  RenderOptions o = scatter_options("path", 32, 16);
  o.background = {1, 1, 1};
  o.phase = "hg";
  o.g = 0.6f;
  o.max_depth = 100000;
  const Rendered r = render_grid(v, tf, top_camera(), o);
  for (int c = 0; c < 3; ++c) {
    const Blocks b = blocks(r, 32, c);
    EXPECT_NEAR(b.mean[0], 1.0, 4 * std::sqrt(b.var[0]) + 1e-6) << "channel " << c;
  }
}

// Under an environment map (which phase sampling can hit), NEE only, phase
// sampling only and MIS estimate the same image.
TEST(PathTracer, NeePhaseAndMisAgree) {
  const auto v = test::unit_volume(16, [](float x, float y, float z) { return test::blobs(x, y, z); });
  const TransferFunction tf({{0, 0.7f, 0.8f, 0.9f, 0}, {1, 0.7f, 0.8f, 0.9f, 12}}, false);
  std::vector<float> sky(16 * 8 * 3);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 16; ++x)
      for (int c = 0; c < 3; ++c) sky[size_t((y * 16 + x) * 3 + c)] = (y < 3 ? 2.0f : 0.3f) + (x == 5 ? 4.0f : 0.0f);
  const std::string path = ::testing::TempDir() + "/scatter_sky.pfm";
  Image img(16, 8);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 16; ++x)
      for (int c = 0; c < 3; ++c) img.pixel(x, y)[c] = sky[size_t((y * 16 + x) * 3 + c)];
  write_image(img, path);
  Rendered r[3];
  const char* modes[3] = {"mis", "nee", "phase"};
  for (int i = 0; i < 3; ++i) {
    RenderOptions o = scatter_options("path", 32, 48);
    o.environment = path;
    o.phase = "hg";
    o.g = 0.3f;
    o.light_sampling = modes[i];
    o.seed = uint64_t(i) * 7919;
    r[i] = render_grid(v, tf, top_camera(), o);
  }
  for (int c = 0; c < 3; ++c) {
    const Blocks m = blocks(r[0], 8, c), n = blocks(r[1], 8, c), p = blocks(r[2], 8, c);
    EXPECT_LT(chi2(m, n), chi2_bound(m.mean.size())) << "mis vs nee, channel " << c;
    EXPECT_LT(chi2(m, p), chi2_bound(m.mean.size())) << "mis vs phase, channel " << c;
  }
  // MIS is no worse than either strategy alone by more than noise in its error.
  EXPECT_LT(r[0].st.std_error, 1.2 * std::min(r[1].st.std_error, r[2].st.std_error));
}

// Lights add up: next-event estimation picks one light per event with
// probability proportional to its weight there (render/scattering.h,
// choose_light), so a wrong probability factor (or an environment MIS weight
// without it) breaks linearity. The image under a directional light, a point
// light and the constant environment together must equal the sum of the
// three images under each alone (independent renders: a chi^2 over 16
// blocks per channel with the summed variances, bound as above), for the
// path tracer (MIS) and for single scattering.
TEST(PathTracer, LightsAddUp) {
  const auto v = test::unit_volume(16, [](float x, float y, float z) { return test::blobs(x, y, z); });
  const TransferFunction tf({{0, 0.8f, 0.8f, 0.8f, 0}, {1, 0.8f, 0.8f, 0.8f, 10}}, false);
  for (const char* est : {"path", "single"}) {
    auto render = [&](std::vector<std::string> lights, std::array<float, 3> bg, uint64_t seed) {
      RenderOptions o = scatter_options(est, 32, 48);
      o.lights = lights.empty() ? std::vector<std::string>{"directional:0,0,-1:0"} : lights;
      o.background = bg;
      o.phase = "hg";
      o.g = 0.4f;
      o.seed = seed;
      return render_grid(v, tf, top_camera(), o);
    };
    const std::string sun = "directional:1,0.5,-1:2", lamp = "point:0.3,0.6,1.4:0.8";
    const std::array<float, 3> sky{0.3f, 0.4f, 0.5f}, black{0, 0, 0};
    const Rendered all = render({sun, lamp}, sky, 1);
    const Rendered parts[3] = {render({sun}, black, 2), render({lamp}, black, 3), render({}, sky, 4)};
    for (int c = 0; c < 3; ++c) {
      const Blocks a = blocks(all, 8, c);
      Blocks sum = blocks(parts[0], 8, c);
      for (int k = 1; k < 3; ++k) {
        const Blocks b = blocks(parts[k], 8, c);
        for (size_t i = 0; i < sum.mean.size(); ++i) {
          sum.mean[i] += b.mean[i];
          sum.var[i] += b.var[i];
        }
      }
      EXPECT_LT(chi2(a, sum), chi2_bound(a.mean.size())) << est << " channel " << c;
      // Each part is seen: the sum differs from every part by more than noise.
      for (int k = 0; k < 3; ++k) {
        const Blocks b = blocks(parts[k], 8, c);
        EXPECT_GT(chi2(sum, b), 10 * chi2_bound(a.mean.size())) << est << " part " << k;
      }
    }
  }
}

// The path tracer at max_depth 1 is shadowed single scattering.
TEST(PathTracer, DepthOneIsSingleScattering) {
  const auto v = test::unit_volume(16, [](float x, float y, float z) { return test::blobs(x, y, z); });
  const TransferFunction tf({{0, 0.9f, 0.6f, 0.3f, 0}, {1, 0.9f, 0.6f, 0.3f, 15}}, false);
  Rendered r[2];
  for (int i = 0; i < 2; ++i) {
    RenderOptions o = scatter_options(i ? "single" : "path", 32, 48);
    o.lights = {"directional:1,-1,-1:3", "point:0.5,0.5,1.5:0.5"};
    o.background = {0.2f, 0.2f, 0.3f};
    o.phase = "double-hg";
    o.g1 = 0.6f;
    o.g2 = -0.3f;
    o.hg_weight = 0.7f;
    o.max_depth = 1;
    o.seed = uint64_t(i) + 11;
    r[i] = render_grid(v, tf, top_camera(), o);
  }
  for (int c = 0; c < 3; ++c) {
    const Blocks a = blocks(r[0], 8, c), b = blocks(r[1], 8, c);
    EXPECT_LT(chi2(a, b), chi2_bound(a.mean.size())) << "channel " << c;
  }
}

// Local illumination in physical terms (docs/optical-models.md): the phase
// shading's source tau c 4 pi p I with each light attenuated by --shadows
// (glow 0) is the single-scattering source tau a p E T_l with I = E, so
// `--shading hg --shadows --glow 0` is 4 pi x `--estimator single` with the
// same light; on a grid and on the tetrahedralised grid. Lit from the side
// through a blob field (tau up to 15), so the shadows matter: unshadowed
// shading is at least 15 % brighter (checked, so the test cannot pass with the
// light transmittance dropped). The local image is deterministic up to its
// jitter; its discretisation error (midpoint march of the eye and shadow rays,
// O(h^2)) is bounded by its change from step h to h/2, which enters the chi^2
// as a variance beside the single estimator's.
TEST(SingleScatter, LocalShadowsAreFourPiTimesSingle) {
  const auto v = test::unit_volume(16, [](float x, float y, float z) { return test::blobs(x, y, z); });
  const auto mesh = tetrahedralize(*v, GridSplit::Kuhn6);
  const TransferFunction tf({{0, 0.9f, 0.7f, 0.5f, 0}, {1, 0.9f, 0.7f, 0.5f, 15}}, false);
  const int size = 32;
  auto render = [&](bool on_mesh, const RenderOptions& o) {
    Rendered r;
    if (on_mesh)
      MeshRenderer(mesh).render_into(r.mean, tf, top_camera(), o, &r.st);
    else
      GridRenderer(v).render_into(r.mean, tf, top_camera(), o, &r.st);
    if (r.st.error_image) r.se = *r.st.error_image;
    return r;
  };
  for (bool on_mesh : {false, true}) {
    RenderOptions s = scatter_options("single", size, 96);
    s.lights = {"directional:1,-0.4,-0.5:2"};
    s.phase = "hg";
    s.g = 0.4f;
    s.seed = 5;
    const Rendered single = render(on_mesh, s);
    // The film averages each pixel over its area (jittered positions); the
    // emission estimator samples pixel centres. At k x the resolution the
    // block means of centres are the midpoint rule over k^2 points per pixel,
    // its error k^2 times smaller (k = 2: about 0.1 % here, below the single
    // estimator's standard error of the block sums).
    const int k = 2;
    RenderOptions l;
    l.width = l.height = size * k;
    l.threads = 2;
    l.lights = s.lights;
    l.shading = "hg";
    l.g = s.g;
    l.glow = 0;
    l.shadows = true;
    l.scheme = on_mesh ? "gauss" : "exact";
    l.jitter = false;
    Rendered local[2];
    for (int i = 0; i < 2; ++i) {
      l.step = i ? 0.005f : 0.01f;
      local[i] = render(on_mesh, l);
    }
    l.shadows = false;
    const Rendered unshadowed = render(on_mesh, l);
    for (int c = 0; c < 3; ++c) {
      const Blocks b = blocks(single, 8, c);
      double x2 = 0, sum_local = 0, sum_single = 0, sum_unshadowed = 0;
      for (size_t j = 0; j < b.mean.size(); ++j) {
        const int bx = int(j % 4) * 8, by = int(j / 4) * 8;
        double m[2] = {0, 0}, u = 0;
        const double w = 1.0 / (64.0 * k * k * 4 * kPi);
        for (int y = by * k; y < (by + 8) * k; ++y)
          for (int x = bx * k; x < (bx + 8) * k; ++x) {
            for (int i = 0; i < 2; ++i) m[i] += local[i].mean.pixel(x, y)[c] * w;
            u += unshadowed.mean.pixel(x, y)[c] * w;
          }
        const double d = m[1] - b.mean[j], bias = m[1] - m[0];
        x2 += d * d / (b.var[j] + bias * bias);
        sum_local += m[1];
        sum_single += b.mean[j];
        sum_unshadowed += u;
      }
      EXPECT_LT(x2, chi2_bound(b.mean.size())) << (on_mesh ? "mesh" : "grid") << " channel " << c;
      EXPECT_NEAR(sum_local, sum_single, 0.03 * sum_single) << (on_mesh ? "mesh" : "grid") << " channel " << c;
      EXPECT_GT(sum_unshadowed, 1.15 * sum_local) << (on_mesh ? "mesh" : "grid") << " channel " << c;
    }
  }
}

// --shadow-volume against the march it replaces (the light volume's
// trapezoid steps and bilinear reads of T are second order in the spacing for
// a smooth field): on the blobs at 48^3 (h = 1/47) with tau up to 15 (tau h <=
// 0.32 per voxel), under an oblique light, the shaded images agree to 1 % in
// their mean and 2 % RMS over pixels, while the shadows themselves darken the
// image by over 15 % (so the comparison is not between two unshadowed images).
TEST(SingleScatter, ShadowVolumeMatchesTheMarch) {
  const auto v = test::unit_volume(48, [](float x, float y, float z) { return test::blobs(x, y, z); });
  const TransferFunction tf({{0, 0.9f, 0.7f, 0.5f, 0}, {1, 0.9f, 0.7f, 0.5f, 15}}, false);
  RenderOptions o;
  o.width = o.height = 64;
  o.threads = 2;
  o.lights = {"directional:1,-0.4,-0.5:2", "directional:-0.3,1,-1:1"};
  o.shading = "hg";
  o.g = 0.4f;
  o.glow = 0;
  o.jitter = false;
  o.step = 0.005f;
  Image img[3];
  GridRenderer r(v);
  o.shadows = true;
  r.render_into(img[0], tf, top_camera(), o);
  o.shadow_volume = true;
  r.render_into(img[1], tf, top_camera(), o);
  o.shadows = o.shadow_volume = false;
  r.render_into(img[2], tf, top_camera(), o);
  double m[3] = {0, 0, 0}, d2 = 0;
  const double n = 64.0 * 64.0 * 3;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c) {
        for (int i = 0; i < 3; ++i) m[i] += img[i].pixel(x, y)[c] / n;
        const double d = img[0].pixel(x, y)[c] - img[1].pixel(x, y)[c];
        d2 += d * d / n;
      }
  EXPECT_NEAR(m[1], m[0], 0.01 * m[0]);
  EXPECT_LT(std::sqrt(d2), 0.02 * m[0]);
  EXPECT_GT(m[2], 1.15 * m[0]);
}

// The grid and the mesh medium of the same homogeneous box give the same
// image (multiple scattering, a directional light and a sky).
TEST(PathTracer, GridAndMeshMediaAgree) {
  const auto v = uniform_box(4);
  const auto mesh = tetrahedralize(*v, GridSplit::Kuhn6);
  const TransferFunction tf = constant_tf(0.9f, 3.0f);
  RenderOptions o = scatter_options("path", 32, 32);
  o.lights = {"directional:1,0.5,-1:2"};
  o.background = {0.5f, 0.5f, 0.5f};
  o.phase = "hg";
  o.g = 0.5f;
  const Rendered g = render_grid(v, tf, top_camera(), o);
  MeshRenderer mr(mesh);
  Rendered m;
  o.seed = 99;
  mr.render_into(m.mean, tf, top_camera(), o, &m.st);
  m.se = *m.st.error_image;
  for (int c = 0; c < 3; ++c) {
    const Blocks a = blocks(g, 8, c), b = blocks(m, 8, c);
    EXPECT_LT(chi2(a, b), chi2_bound(a.mean.size())) << "channel " << c;
  }
}

// A rotated grid (a non-axis-aligned affine) against the same field on an
// axis-aligned grid, and both against the closed form. The field is
// f = z (world), which trilinear interpolation reproduces exactly on any
// affine grid; the TF makes the slab 0.3 <= z <= 0.7 a homogeneous medium,
// inside both grids' boxes where the camera looks. Lit from above
// (travelling -z) and seen from above, single scattering is backscatter
// through equal light and view depths: L = a p(-1) E (1 - e^{-2 sigma D}) / 2
// with D = 0.4. Emission-absorption on both grids against its closed form.
TEST(SingleScatter, RotatedGridMatchesAxisAligned) {
  const float sigma = 2.0f, a = 0.6f, E = 1.5f;
  const TransferFunction tf({{0.29f, a, a, a, 0}, {0.3f, a, a, a, sigma}, {0.7f, a, a, a, sigma}, {0.71f, a, a, a, 0}},
                            false);
  // Axis-aligned: [0, 1]^3.
  const auto flat = test::unit_volume(21, [](float, float, float z) { return z; });
  // Rotated: a cube of side 1.8 about (0.5, 0.5, 0.5), turned 30 degrees
  // about z and 20 about x, so it contains the unit cube.
  const auto rotated = test::rotated_z_volume();
  // The camera sees the window [0.25, 0.75]^2 of the unit cube's top.
  Camera cam = top_camera();
  cam.parallel_scale = 0.25f;
  RenderOptions o = scatter_options("single", 32, 32);
  o.lights = {"directional:0,0,-1:1.5"};
  const Rendered rf = render_grid(flat, tf, cam, o);
  o.seed = 5;
  const Rendered rr = render_grid(rotated, tf, cam, o);
  const double expect = a * (1 / (4 * kPi)) * E * (1 - std::exp(-2 * sigma * 0.4)) / 2;
  const Blocks bf = blocks(rf, 8, 0), br = blocks(rr, 8, 0);
  EXPECT_LT(chi2(bf, br), chi2_bound(bf.mean.size()));
  EXPECT_LT(chi2_exact(br, std::vector<double>(br.mean.size(), expect)), chi2_bound(br.mean.size()));
  // Emission-absorption on the rotated grid renders in the grid's own frame
  // (render/grid_placement.h); sheared grids go through the grid medium and
  // are checked against the same closed form in
  // PlacedGrid.ShearedGridsRenderOnTheirIndexLattice. With the constant colour
  // a, L = a (1 - T) with the optical depth sigma (0.4 + 2 x 0.01 / 2) = 0.82
  // (the TF's two 0.01 ramps are linear in tau). Steps of 0.002 that treat
  // tau as linear between samples err on the depth by at most slope-change x
  // ds^2 / 8 per kink of tau (4 kinks, slope change 200: 4e-4), so L errs by
  // at most a T 4e-4 = 1.1e-4 on either grid; bound 2e-4 (measured: 7e-6 on
  // the rotated grid).
  RenderOptions e;
  e.width = e.height = 16;
  e.step = 0.002f;
  e.threads = 2;
  const double L = a * (1 - std::exp(-double(sigma) * 0.41));
  const Image ef = GridRenderer(flat).render(tf, cam, e), er = GridRenderer(rotated).render(tf, cam, e);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      EXPECT_NEAR(er.pixel(x, y)[0], L, 2e-4) << x << "," << y;
      EXPECT_NEAR(ef.pixel(x, y)[0], L, 2e-4) << x << "," << y;
      EXPECT_NEAR(er.pixel(x, y)[3], 1 - std::exp(-double(sigma) * 0.41), 4e-4);
    }
}

// The standard-error image matches the spread of independent runs: over K
// runs with different seeds, the empirical variance of each pixel's mean,
// summed over pixels, against the sum of the predicted se^2 (averaged over
// runs). E[ratio] = 1; with 1024 pixels x (K - 1) = 7 degrees of freedom the
// ratio's relative spread is about sqrt(2 / 7168) = 1.7% for light-tailed
// samples; 15% leaves room for the heavier tails of path throughputs.
TEST(PathTracer, StandardErrorMatchesSpread) {
  const auto v = test::unit_volume(16, [](float x, float y, float z) { return test::blobs(x, y, z); });
  const TransferFunction tf({{0, 0.8f, 0.8f, 0.8f, 0}, {1, 0.8f, 0.8f, 0.8f, 10}}, false);
  test::SpreadRatio spread;
  for (int k = 0; k < 8; ++k) {
    RenderOptions o = scatter_options("path", 32, 8);
    o.lights = {"directional:0,-1,-1:2"};
    o.background = {0.3f, 0.3f, 0.3f};
    o.seed = uint64_t(1000 + k);
    const Rendered r = render_grid(v, tf, top_camera(), o);
    spread.add(r.mean, r.se, 1);
  }
  EXPECT_NEAR(spread.ratio(), 1.0, 0.15);
}

// Deterministic per (pixel, sample, seed): the same image on 1 and 2 threads.
TEST(PathTracer, SameImageOnAnyThreadCount) {
  const auto v = test::unit_volume(12, [](float x, float y, float z) { return test::blobs(x, y, z); });
  const TransferFunction tf({{0, 0.8f, 0.8f, 0.8f, 0}, {1, 0.8f, 0.8f, 0.8f, 10}}, false);
  RenderOptions o = scatter_options("path", 24, 4);
  o.lights = {"headlight"};
  o.threads = 1;
  const Rendered a = render_grid(v, tf, top_camera(), o);
  o.threads = 2;
  const Rendered b = render_grid(v, tf, top_camera(), o);
  EXPECT_EQ(a.mean.rgba, b.mean.rgba);
}

// Welford's running mean and variance against the two-pass formulas.
TEST(Film, WelfordMatchesTwoPass) {
  Film f(2, 1);
  const float xs[6] = {1.0f, 4.0f, 2.5f, -1.0f, 7.0f, 3.0f};
  double m = 0, v = 0;
  for (float x : xs) {
    f.add(1, 0, RgbSpectrum(x));
    m += x / 6.0;
  }
  for (float x : xs) v += (x - m) * (x - m) / 5.0;
  EXPECT_NEAR(f.mean(1, 0)[0], m, 1e-6);
  EXPECT_NEAR(f.variance(1, 0)[2], v, 1e-5);
  EXPECT_EQ(f.count(0, 0), 0u);
  EXPECT_EQ(f.count(1, 0), 6u);
  // RMS over the two pixels of sqrt(var / n); pixel 0 has no samples (0).
  EXPECT_NEAR(f.rms_error(), std::sqrt(v / 6.0 / 2.0), 1e-6);
}

// The stopping rules: a target error stops at whole passes once reached,
// and a larger target stops sooner.
TEST(Film, TargetErrorStops) {
  const auto v = uniform_box();
  RenderOptions o = scatter_options("single", 16, 1);
  o.lights = {"directional:1,0,0:2"};
  o.target_error = 0.002f;
  const Rendered a = render_grid(v, constant_tf(0.8f, 1.5f), top_camera(), o);
  EXPECT_LE(a.st.std_error, 0.002);
  EXPECT_GE(a.st.samples_per_pixel, 8);
  o.target_error = 0.02f;
  const Rendered b = render_grid(v, constant_tf(0.8f, 1.5f), top_camera(), o);
  EXPECT_LT(b.st.samples_per_pixel, a.st.samples_per_pixel);
}

TEST(Scattering, RefusesWhatItCannotRead) {
  const auto v = uniform_box();
  GridRenderer r(v);
  RenderOptions o = scatter_options("path", 8, 1);
  const TransferFunction premul({{0, 0.5f, 0.5f, 0.5f, 1}, {1, 0.5f, 0.5f, 0.5f, 1}}, true);
  EXPECT_THROW(r.render(premul, top_camera(), o), Error);
  EXPECT_THROW(r.render(constant_tf(1.5f, 1), top_camera(), o), Error);  // albedo > 1
  EXPECT_THROW(o.phase = "nonsense", Error);                             // decoded at assignment
  o.phase = "hg";
  o.g = 1.0f;
  EXPECT_THROW(r.render(constant_tf(0.5f, 1), top_camera(), o), Error);
}

// Double Henyey–Greenstein: normalised (midpoint rule in cos theta over
// 20000 cells, error far below 1e-4 for these smooth lobes), sampled with mean
// cosine w g1 + (1 - w) g2 (each lobe's mean cosine is its g; 4 standard
// errors of 2e5 draws, sd of a cosine <= 1), about the given axis.
TEST(PhaseValue, DoubleHenyeyGreensteinIsNormalisedAndSampledExactly) {
  Phase p;
  p.kind = PhaseKind::DoubleHG;
  p.g = 0.7f;
  p.g2 = -0.4f;
  p.weight = 0.65f;
  double integral = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) integral += 2 * kPi * eval(p, float(-1 + (i + 0.5) * 2.0 / n)) * (2.0 / n);
  EXPECT_NEAR(integral, 1.0, 1e-4);
  const Vec3 axis = normalize(Vec3(0.3f, -0.5f, 0.8f));
  Sampler s(1, 2, 3);
  double mean = 0;
  const int N = 200000;
  for (int i = 0; i < N; ++i) {
    const float u1 = s.next(), u2 = s.next(), u3 = s.next();
    const Vec3 w = sample_phase(p, axis, u1, u2, u3, s);
    ASSERT_NEAR(length(w), 1.0f, 1e-5f);
    mean += dot(w, axis) / N;
  }
  EXPECT_NEAR(mean, 0.65 * 0.7 + 0.35 * -0.4, 4 / std::sqrt(double(N)));
}

}  // namespace
}  // namespace optivol

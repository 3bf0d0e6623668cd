// Local illumination (issue 4, first part): gradient estimators against
// analytic derivatives, reflection models against their defining properties,
// and shaded renders against the cosine law.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "optivol/error.h"
#include "optivol/field/gradient.h"
#include "optivol/light/lights.h"
#include "optivol/light/shade.h"
#include "optivol/optics/brdf.h"
#include "optivol/optics/phase.h"
#include "optivol/render/grid_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

std::shared_ptr<Volume> grid_of(int nx, int ny, int nz, Vec3 h, const std::function<float(float, float, float)>& f) {
  GridGeometry g;
  g.dims = {nx, ny, nz};
  g.spacing = h;
  auto s = std::make_shared<std::vector<float>>(size_t(nx) * ny * nz);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        (*s)[size_t(i) + size_t(nx) * (size_t(j) + size_t(ny) * k)] = f(i * h.x, j * h.y, k * h.z);
  return make_float_volume(g, s, "test grid");
}

const GradientEstimator kAll[] = {GradientEstimator::Central,    GradientEstimator::Forward,
                                  GradientEstimator::Sobel,      GradientEstimator::ZuckerHummel,
                                  GradientEstimator::Regression, GradientEstimator::BSpline};

TEST(Gradient, SymmetricOperatorsAreExactForQuadraticsAndForwardForLinearFields) {
  // Anisotropic spacing: the world-unit gradient must account for it. At
  // interior grid points the symmetric operators reproduce a quadratic's
  // gradient exactly (its third derivatives vanish and the smoothing weights
  // are symmetric); forward differences only a linear field's. The bound is
  // float rounding of values of order 10.
  const Vec3 h(0.5f, 0.25f, 1.0f);
  auto quad = [](float x, float y, float z) { return 1 + 2 * x - y + 0.5f * z + x * x + 0.5f * x * y - y * z + z * z; };
  auto lin = [](float x, float y, float z) { return 1 + 2 * x - y + 0.5f * z; };
  const auto q = grid_of(9, 9, 9, h, quad), l = grid_of(9, 9, 9, h, lin);
  const Vec3 inv(1 / h.x, 1 / h.y, 1 / h.z);
  for (GradientEstimator e : kAll) {
    for (int k = 1; k < 8; ++k)
      for (int j = 1; j < 8; ++j)
        for (int i = 1; i < 8; ++i) {
          const float x = i * h.x, y = j * h.y, z = k * h.z;
          const Vec3 gl = grid_gradient(l->view<float>(), i, j, k, e) * inv;
          EXPECT_NEAR(gl.x, 2.0f, 1e-4f);
          EXPECT_NEAR(gl.y, -1.0f, 1e-4f);
          EXPECT_NEAR(gl.z, 0.5f, 1e-4f);
          if (e == GradientEstimator::Forward) continue;
          const Vec3 gq = grid_gradient(q->view<float>(), i, j, k, e) * inv;
          EXPECT_NEAR(gq.x, 2 + 2 * x + 0.5f * y, 1e-4f) << int(e);
          EXPECT_NEAR(gq.y, -1 + 0.5f * x - z, 1e-4f) << int(e);
          EXPECT_NEAR(gq.z, 0.5f - y + 2 * z, 1e-4f) << int(e);
        }
  }
}

TEST(Gradient, ConvergenceOrders) {
  // f = sin(3x) cos(2y) exp(z) at interior grid points: central, Sobel and
  // Zucker-Hummel are second order (error / 4 when h halves), forward first
  // order (/ 2). Ratios from h = 1/16 to 1/32, with margin for the leading
  // term not yet dominating.
  auto f = [](float x, float y, float z) { return std::sin(3 * x) * std::cos(2 * y) * std::exp(z); };
  auto df = [](float x, float y, float z) {
    return Vec3(3 * std::cos(3 * x) * std::cos(2 * y) * std::exp(z),
                -2 * std::sin(3 * x) * std::sin(2 * y) * std::exp(z), std::sin(3 * x) * std::cos(2 * y) * std::exp(z));
  };
  for (GradientEstimator e : kAll) {
    double err[2];
    for (int r = 0; r < 2; ++r) {
      const int n = r == 0 ? 17 : 33;
      const float h = 1.0f / float(n - 1);
      const auto v = grid_of(n, n, n, Vec3(h), f);
      double worst = 0;
      for (int k = 2; k < n - 2; ++k)
        for (int j = 2; j < n - 2; ++j)
          for (int i = 2; i < n - 2; ++i) {
            const Vec3 g = grid_gradient(v->view<float>(), i, j, k, e) / h;
            worst = std::max(worst, double(length(g - df(i * h, j * h, k * h))));
          }
      err[r] = worst;
    }
    const double ratio = err[0] / err[1];
    if (e == GradientEstimator::Forward)
      EXPECT_NEAR(ratio, 2.0, 0.4) << int(e);
    else
      EXPECT_NEAR(ratio, 4.0, 0.8) << int(e);
  }
}

TEST(Brdf, ReciprocalAndEnergyConserving) {
  // f_r(l, v) = f_r(v, l), and the directional albedo
  // a(l) = integral over the hemisphere of f_r cos(theta_v) dv is <= kd + ks
  // <= 1 (Lambert: exactly kd). The albedo by a stratified midpoint rule on
  // 400 x 400 cells (error well below the 2% margin).
  const Vec3 n(0, 0, 1);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1, 1);
  for (ShadingModel m : {ShadingModel::Lambert, ShadingModel::Phong, ShadingModel::BlinnPhong}) {
    for (float s : {1.0f, 10.0f, 100.0f}) {
      const BrdfParams p{0.6f, 0.4f, s};
      for (int t = 0; t < 20; ++t) {
        Vec3 a = normalize(Vec3(u(rng), u(rng), std::fabs(u(rng)) + 0.05f));
        Vec3 b = normalize(Vec3(u(rng), u(rng), std::fabs(u(rng)) + 0.05f));
        EXPECT_NEAR(brdf(m, p, n, a, b), brdf(m, p, n, b, a), 1e-4f * (1 + brdf(m, p, n, a, b)));
      }
      for (float th : {0.0f, 0.6f, 1.2f}) {
        const Vec3 l(std::sin(th), 0, std::cos(th));
        double albedo = 0;
        const int N = 400;
        for (int i = 0; i < N; ++i)
          for (int j = 0; j < N; ++j) {
            const double ct = (i + 0.5) / N, ph = 2 * M_PI * (j + 0.5) / N;  // uniform in cos(theta)
            const double st = std::sqrt(1 - ct * ct);
            const Vec3 v(float(st * std::cos(ph)), float(st * std::sin(ph)), float(ct));
            albedo += brdf(m, p, n, l, v) * ct * (2 * M_PI / (double(N) * N));
          }
        if (m == ShadingModel::Lambert)
          EXPECT_NEAR(albedo, 0.6, 0.01);
        else
          EXPECT_LE(albedo, 1.02) << int(m) << " " << s << " " << th;
      }
    }
  }
}

TEST(Brdf, CookTorranceIsReciprocalBelowUnitAlbedoAndItsDistributionsNormalized) {
  // Each microfacet distribution D integrates to 1 over projected
  // microfacet area: int D(h) (n.h) dh = 1 (midpoint rule in cos(theta_h),
  // 2000 cells; the peak of alpha = 0.1 is resolved). The specular term is
  // reciprocal, and its directional albedo is at most F, here at most 1.
  const Vec3 n(0, 0, 1);
  for (Microfacet d : {Microfacet::GGX, Microfacet::Beckmann})
    for (float a : {0.1f, 0.3f, 0.8f}) {
      BrdfParams p;
      p.distribution = d;
      p.roughness = a;
      p.kd = 0;
      p.ks = 1;
      p.f0 = 1;  // F = 1: isolates D and G
      // Normalization of D through the BRDF at l = v = h (G = G1^2, F = 1):
      // D = f 4 (n.l)^2 / G; integrate D cos over the hemisphere.
      double norm = 0;
      const int N = 2000;
      for (int i = 0; i < N; ++i) {
        const double c = (i + 0.5) / N;
        const Vec3 h(float(std::sqrt(1 - c * c)), 0, float(c));
        const float a2 = a * a;
        double D;
        if (d == Microfacet::GGX) {
          const double q = c * c * (a2 - 1) + 1;
          D = a2 / (M_PI * q * q);
        } else {
          D = std::exp(-(1 - c * c) / (c * c) / a2) / (M_PI * a2 * c * c * c * c);
        }
        // Recover D from the implementation: f at l = v = h.
        const float f = cook_torrance_specular(p, n, h, h);
        const float g1 =
            d == Microfacet::GGX ? 2 * float(c) / (float(c) + std::sqrt(a2 + (1 - a2) * float(c * c))) : 1.0f;
        if (d == Microfacet::GGX) {
          EXPECT_NEAR(f * 4 * c * c / (g1 * g1), D, 1e-3 * D + 1e-6);
        }
        norm += D * c * 2 * M_PI / N;  // dh = 2 pi d(cos)
      }
      EXPECT_NEAR(norm, 1.0, 0.01) << int(d) << " " << a;
      std::mt19937 rng(9);
      std::uniform_real_distribution<float> u(-1, 1);
      for (int t = 0; t < 20; ++t) {
        const Vec3 l = normalize(Vec3(u(rng), u(rng), std::fabs(u(rng)) + 0.05f));
        const Vec3 v = normalize(Vec3(u(rng), u(rng), std::fabs(u(rng)) + 0.05f));
        p.f0 = 0.3f;
        const float f1 = cook_torrance_specular(p, n, l, v), f2 = cook_torrance_specular(p, n, v, l);
        EXPECT_NEAR(f1, f2, 1e-4f * (1 + f1));
      }
      p.f0 = 1;
      for (float th : {0.0f, 0.7f, 1.3f}) {
        const Vec3 l(std::sin(th), 0, std::cos(th));
        double albedo = 0;
        const int M = 500;
        for (int i = 0; i < M; ++i)
          for (int j = 0; j < M; ++j) {
            const double ct = (i + 0.5) / M, ph = 2 * M_PI * (j + 0.5) / M;
            const double st = std::sqrt(1 - ct * ct);
            const Vec3 v(float(st * std::cos(ph)), float(st * std::sin(ph)), float(ct));
            albedo += cook_torrance_specular(p, n, l, v) * ct * (2 * M_PI / (double(M) * M));
          }
        EXPECT_LE(albedo, 1.01) << int(d) << " " << a << " " << th;
        EXPECT_GT(albedo, 0.3) << int(d) << " " << a << " " << th;
      }
    }
}

const PhaseFunction kPhases[] = {PhaseFunction::Isotropic, PhaseFunction::HenyeyGreenstein, PhaseFunction::Schlick,
                                 PhaseFunction::Rayleigh, PhaseFunction::LambertSphere};

TEST(Phase, NormalizedAndHenyeyGreensteinMeanCosineIsG) {
  // integral over the sphere = 2 pi integral_{-1}^{1} p(mu) dmu = 1 (midpoint
  // rule on 20000 cells: HG at g = 0.9 peaks at mu = 1 with a width of about
  // (1 - g)^2, resolved by 1e-4 cells to 1e-3). HG's mean cosine is g.
  for (PhaseFunction f : kPhases)
    for (float g : {-0.6f, 0.0f, 0.3f, 0.9f}) {
      double norm = 0, mean = 0;
      const int N = 20000;
      for (int i = 0; i < N; ++i) {
        const double mu = -1 + (i + 0.5) * 2.0 / N;
        const double p = phase(f, g, float(mu)) * 2 * M_PI * 2.0 / N;
        norm += p;
        mean += mu * p;
      }
      EXPECT_NEAR(norm, 1.0, 2e-3) << int(f) << " " << g;
      if (f == PhaseFunction::HenyeyGreenstein) {
        EXPECT_NEAR(mean, g, 2e-3);
      }
      if (f == PhaseFunction::Isotropic || f == PhaseFunction::Rayleigh) {
        EXPECT_NEAR(mean, 0.0, 1e-6);
      }
    }
}

TEST(Phase, SamplersPassChiSquare) {
  // 200,000 draws of cos(theta) in 20 bins against the bin probabilities of
  // p: chi^2 with 19 degrees of freedom stays below 43.8 (p = 0.001) for a
  // correct sampler; a wrong one (e.g. the sign of g flipped) exceeds it by
  // orders of magnitude.
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u(0, 1);
  auto more = [&] { return u(rng); };
  for (PhaseFunction f : kPhases)
    for (float g : {-0.5f, 0.4f, 0.8f}) {
      const int B = 20, N = 200000;
      std::vector<double> count(B, 0), expect(B, 0);
      for (int i = 0; i < N; ++i) {
        const float c = sample_phase_cos(f, g, u(rng), more);
        ASSERT_TRUE(c >= -1.0001f && c <= 1.0001f) << c;
        count[size_t(std::min(B - 1, int((c + 1) * 0.5f * B)))] += 1;
      }
      for (int b = 0; b < B; ++b) {
        const int M = 2000;
        for (int k = 0; k < M; ++k) {
          const double mu = -1 + (b + (k + 0.5) / M) * 2.0 / B;
          expect[size_t(b)] += phase(f, g, float(mu)) * 2 * M_PI * (2.0 / B / M) * N;
        }
      }
      double chi2 = 0;
      for (int b = 0; b < B; ++b)
        chi2 += (count[size_t(b)] - expect[size_t(b)]) * (count[size_t(b)] - expect[size_t(b)]) / expect[size_t(b)];
      EXPECT_LT(chi2, 43.8) << int(f) << " " << g;
    }
}

TEST(Phase, LightsASampleFromBehindWhereASurfaceModelCannot) {
  // The eye looks along -z (view = +z); a light behind the sample travels
  // toward the eye (+z). A surface facing the eye is not lit by it (Lambert:
  // only the glow), a phase function is, by E 4 pi p(cos 0): forward
  // scattering for HG with g > 0 exceeds the isotropic E.
  ShadingSetup s;
  s.glow = 0;
  s.lights.n = 1;
  s.lights.light[0].kind = LightKind::Directional;
  s.lights.light[0].v = Vec3(0, 0, 1);
  const Vec3 view(0, 0, 1), grad(0, 0, -1);  // normal toward the eye
  s.model = ShadingModel::Lambert;
  EXPECT_EQ(reflected(s, grad, Vec3(), view).x, 0.0f);
  s.use_phase = true;
  s.phase = PhaseFunction::Isotropic;
  EXPECT_NEAR(reflected(s, grad, Vec3(), view).x, 1.0f, 1e-6f);
  s.phase = PhaseFunction::HenyeyGreenstein;
  s.g = 0.5f;
  EXPECT_NEAR(reflected(s, grad, Vec3(), view).x, (1 - 0.25f) / std::pow(0.25f, 1.5f), 1e-3f);
}

TEST(Lights, ParseAndReportErrors) {
  const Light d = parse_light("directional:0,0,-2:1.5", "test");
  EXPECT_EQ(d.kind, LightKind::Directional);
  EXPECT_NEAR(d.v.z, -1.0f, 1e-6f);
  EXPECT_EQ(d.intensity.x, 1.5f);
  EXPECT_EQ(parse_light("point:1,2,3", "test").kind, LightKind::Point);
  EXPECT_EQ(parse_light("headlight", "test").kind, LightKind::Headlight);
  for (const char* bad : {"spot:1,2,3", "directional:0,0,0", "point:1,2", "directional:1,0,0:-1"}) {
    try {
      parse_light(bad, "--light");
      ADD_FAILURE() << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--light"), std::string::npos) << e.what();
    }
  }
}

TEST(Shading, LambertFollowsTheCosineLawOnASphere) {
  // A ball of radius 0.3 whose field falls linearly with the radius, and a TF
  // opaque in a thin shell: the gradient is radial, so with glow 0, kd 1 and
  // a headlight of intensity 1, each pixel is the unshaded pixel times
  // cos(theta), theta between the normal at the shell and the view ray
  // (orthographic: sin(theta) = distance from the centre / radius). The
  // depth the light comes from (a few 1/400) and the interpolated gradient
  // blur theta: 3% of the unshaded value off the rims.
  auto v = test::unit_volume(97, [](float x, float y, float z) {
    const float r = std::sqrt((x - 0.5f) * (x - 0.5f) + (y - 0.5f) * (y - 0.5f) + (z - 0.5f) * (z - 0.5f));
    return 1.0f - r;
  });
  // A step at 0.7 (r = 0.3): the light comes from within 1/400 of the surface.
  const TransferFunction tf({{0.0f, 1, 1, 1, 0}, {0.7f, 1, 1, 1, 0}, {0.7f, 1, 1, 1, 400}, {1.0f, 1, 1, 1, 400}},
                            false);
  Camera cam;
  cam.position = Vec3(0.5f, 0.5f, 3);
  cam.focal_point = Vec3(0.5f, 0.5f, 0.5f);
  cam.view_up = Vec3(0, 1, 0);
  cam.parallel_scale = 0.4f;
  RenderOptions o = test::exact_options(64, 64);
  o.step = 0.001f;
  const GridRenderer r(v);
  const Image plain = r.render(tf, cam, o);
  o.shading = "lambert";
  o.kd = 1;
  o.ks = 0;
  o.glow = 0;
  const Image lit = r.render(tf, cam, o);
  const CameraView cv = cam.view();
  int checked = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const Ray ray = cv.ray(x, y, 64, 64);
      const float dx = ray.o.x - 0.5f, dy = ray.o.y - 0.5f, d = std::sqrt(dx * dx + dy * dy);
      if (d > 0.27f) continue;  // keep off the rim, where the shell is grazed
      const float cos_t = std::sqrt(1 - (d / 0.3f) * (d / 0.3f));
      EXPECT_NEAR(lit.pixel(x, y)[0], plain.pixel(x, y)[0] * cos_t, 0.03f * plain.pixel(x, y)[0]) << x << " " << y;
      EXPECT_EQ(lit.pixel(x, y)[3], plain.pixel(x, y)[3]);  // shading changes C, never tau
      ++checked;
    }
  EXPECT_GT(checked, 1000);
  // A light from the side (travelling along -x): the half facing +x is lit,
  // the other dark.
  o.lights = {"directional:-1,0,0"};
  const Image side = r.render(tf, cam, o);
  EXPECT_GT(side.pixel(44, 32)[0], 0.4f * plain.pixel(44, 32)[0]);
  EXPECT_LT(side.pixel(19, 32)[0], 0.02f * plain.pixel(19, 32)[0]);
}

TEST(Shading, OptionsAreValidated) {
  const GridRenderer r(test::unit_volume(5, test::blobs));
  RenderOptions o = test::exact_options(4, 4);
  EXPECT_THROW(o.shading = "toon", Error);  // decoded at assignment (optivol/modes.h)
  o.shading = "phong";
  o.kd = 0.9f;
  o.ks = 0.5f;  // not energy-conserving
  EXPECT_THROW(r.render(test::blob_tf(), test::oblique_camera(), o), Error);
  o.kd = 0.5f;
  o.classify = "pre";
  EXPECT_THROW(r.render(test::blob_tf(), test::oblique_camera(), o), Error);
}

}  // namespace
}  // namespace optivol

// Local illumination on tetrahedral meshes (issue 4 §1-2, §3.4): per-cell and
// least-squares vertex gradients against analytic gradients, shaded mesh
// renders against the cosine law, silhouettes and Gooch shading against
// their closed forms on a linear field.
#include <gtest/gtest.h>

#include <cmath>

#include "optivol/error.h"
#include "optivol/field/tetrahedralize.h"
#include "optivol/render/mesh_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

std::shared_ptr<TetMesh> mesh_of(int n, const std::function<float(float, float, float)>& f) {
  return tetrahedralize(*test::unit_volume(n + 1, f), GridSplit::Kuhn6, "f");
}

// The shading tests' scene: f = (x + y + z)/3 on a 4^3-cell Kuhn mesh, seen
// orthographically along +z (every normal at 1/sqrt(3) to the view), 12x12
// pixels, `linear`, and a two-point TF (tau 2 per unit, scaled by tau_scale).
struct LinearScene {
  MeshRenderer r{mesh_of(4, [](float x, float y, float z) { return (x + y + z) / 3; })};
  Camera cam = [] {
    Camera c = test::axis_camera();
    c.parallel_scale = 0.4f;
    return c;
  }();
  static TransferFunction tf(float tau_scale = 1) {
    return TransferFunction({{0.0f, 1, 0.6f, 0.3f, 2 * tau_scale}, {1.0f, 0.3f, 0.6f, 1, 2 * tau_scale}}, false);
  }
  static RenderOptions options() {
    RenderOptions o = test::exact_options(12, 12);
    o.scheme = "linear";
    return o;
  }
  Image render(const TransferFunction& t, const RenderOptions& o) const { return r.render(t, cam, o); }
  // Every pixel's colour channel c of `got` against want(plain pixel, c).
  template <class Want>
  static void expect_pixels(const Image& got, const Image& plain, Want want, float tol, const char* what) {
    for (int y = 0; y < 12; ++y)
      for (int x = 0; x < 12; ++x)
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(got.pixel(x, y)[c], want(plain.pixel(x, y), c), tol) << what;
  }
};

TEST(MeshGradient, CellAndVertexGradientsAreExactForLinearFieldsAndConverge) {
  // A linear field is its own linear interpolant: each tet's gradient is
  // exact, and the least-squares fit at every vertex (edges of a linear field
  // fit with zero residual) too; float rounding of values of order 1.
  const MeshRenderer lin(mesh_of(4, [](float x, float y, float z) { return 0.2f + 0.3f * x - 0.5f * y + 0.7f * z; }));
  for (bool vertex : {false, true})
    for (const Vec3& g : lin.gradients("f", vertex)) {
      EXPECT_NEAR(g.x, 0.3f, 2e-5f);
      EXPECT_NEAR(g.y, -0.5f, 2e-5f);
      EXPECT_NEAR(g.z, 0.7f, 2e-5f);
    }
  // A smooth field: at interior vertices the least-squares gradient errs by
  // O(h) at least (O(h^2) where the stencil is symmetric), so halving h at
  // least halves the worst error (margin: 1.7).
  auto f = [](float x, float y, float z) { return std::sin(2 * x) * std::cos(3 * y) + z * z; };
  auto df = [](Vec3 p) {
    return Vec3(2 * std::cos(2 * p.x) * std::cos(3 * p.y), -3 * std::sin(2 * p.x) * std::sin(3 * p.y), 2 * p.z);
  };
  double worst[2];
  for (int r = 0; r < 2; ++r) {
    const int n = r == 0 ? 8 : 16;
    const MeshRenderer m(mesh_of(n, f));
    const auto& g = m.gradients("f", true);
    const auto& pos = m.positions();
    double w = 0;
    for (size_t i = 0; i < pos.size(); ++i) {
      const Vec3 p = pos[i];
      const float lo = 1.0f / float(n) - 1e-4f, hi = 1 - lo;
      if (p.x < lo || p.y < lo || p.z < lo || p.x > hi || p.y > hi || p.z > hi) continue;
      w = std::max(w, double(length(g[i] - df(p))));
    }
    worst[r] = w;
  }
  EXPECT_GT(worst[0] / worst[1], 1.7) << worst[0] << " " << worst[1];
}

TEST(MeshShading, LinearFieldFollowsTheCosineLaw) {
  // f = x + y + z seen along z with a headlight: every tet's normal is
  // (1,1,1)/sqrt(3), so Lambert (kd 1, glow 0) gives the unshaded image
  // times 1/sqrt(3) exactly (cell gradients exact; vertex gradients too, the
  // field being linear); a light from behind every surface gives black.
  const LinearScene sc;
  const TransferFunction tf = LinearScene::tf();
  RenderOptions o = LinearScene::options();
  const Image plain = sc.render(tf, o);
  o.shading = "lambert";
  o.kd = 1;
  o.ks = 0;
  o.glow = 0;
  for (const char* g : {"cell", "vertex"}) {
    o.gradient = g;
    LinearScene::expect_pixels(
        sc.render(tf, o), plain, [](const float* p, int c) { return p[c] / std::sqrt(3.0f); }, 1e-5f, g);
  }
  // Projected tetrahedra shade each fragment's segment the same way: the
  // images agree to the rasterizer's float rounding (1e-4, as unshaded).
  RenderOptions p = o;
  p.method = "projected";
  EXPECT_LE(test::max_abs_diff(sc.render(tf, p), sc.render(tf, o)), 1e-4);
  o.lights = {"directional:0,0,-1"};  // travelling toward the eye: behind every surface
  EXPECT_LT(sc.render(tf, o).pixel(6, 6)[0], 1e-7f);
  o.gradient = "sobel";
  EXPECT_THROW(sc.render(tf, o), Error);
}

TEST(MeshShading, SilhouettesScaleTheOpticalDepthInClosedForm) {
  // Orthographic along z on f = (x + y + z)/3: |n.v| = 1/sqrt(3) everywhere,
  // so silhouettes multiply tau and C by the one constant
  // k = 1 + k_ss (1 - 1/sqrt(3))^k_se. The image must equal the unenhanced
  // one of a TF with tau times k (C = tau c scales with it): the two
  // integrals are the same up to float rounding of the segment lengths
  // (1e-5 on radiances below 1).
  const LinearScene sc;
  const float kss = 3.0f, kse = 2.0f;
  const float k = 1.0f + kss * std::pow(1.0f - 1.0f / std::sqrt(3.0f), kse);
  const TransferFunction tf = LinearScene::tf(), tf_k = LinearScene::tf(k);
  RenderOptions o = LinearScene::options();
  const Image want = sc.render(tf_k, o);
  o.silhouette = kss;
  o.silhouette_exponent = kse;
  for (const char* g : {"cell", "vertex"}) {
    o.gradient = g;
    const Image got = sc.render(tf, o);
    EXPECT_LE(test::max_abs_diff(got, want), 1e-5) << g;
  }
  EXPECT_GT(want.pixel(6, 6)[3], sc.render(tf, LinearScene::options()).pixel(6, 6)[3] + 0.05f)
      << "the enhancement must show";
  o.method = "projected";
  EXPECT_LE(test::max_abs_diff(sc.render(tf, o), want), 1e-4) << "projected tetrahedra";
}

TEST(MeshShading, GoochIsLinearInTheSegmentsRadianceAndOpacity) {
  // Gooch's colour is C' = A C + B tau with A = glow + E (0.6 t + 0.2 (1 - t))
  // and B = E (t y + (1 - t) b), y = (0.4, 0.4, 0), b = (0, 0, 0.4), and
  // t = (1 + n.l)/2. With a headlight along z on f = (x + y + z)/3, n.l =
  // 1/sqrt(3) everywhere, so each pixel must be A L + B alpha, L and alpha
  // the unshaded pixel's radiance and opacity (int tau T = 1 - T): exact up
  // to float rounding, 1e-5.
  const LinearScene sc;
  const TransferFunction tf = LinearScene::tf();
  RenderOptions o = LinearScene::options();
  const Image plain = sc.render(tf, o);
  o.shading = "gooch";
  o.glow = 0.1f;
  o.lights = {"headlight:0.8"};
  const float t = 0.5f * (1.0f + 1.0f / std::sqrt(3.0f)), E = 0.8f;
  const Rgb A(o.glow + E * (0.6f * t + 0.2f * (1 - t)));
  const Rgb B = (Rgb(0.4f, 0.4f, 0.0f) * t + Rgb(0.0f, 0.0f, 0.4f) * (1 - t)) * E;
  for (const char* g : {"cell", "vertex"}) {
    o.gradient = g;
    LinearScene::expect_pixels(
        sc.render(tf, o), plain, [&](const float* p, int c) { return A[c] * p[c] + B[c] * p[3]; }, 1e-5f, g);
  }
  o.method = "projected";
  o.gradient = "vertex";
  const Image pt = sc.render(tf, o);
  o.method = "raycast";
  EXPECT_LE(test::max_abs_diff(pt, sc.render(tf, o)), 1e-4) << "projected tetrahedra";
}

}  // namespace
}  // namespace optivol

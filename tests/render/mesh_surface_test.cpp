// The sampled local-illumination models on tetrahedral meshes (issue 4 §2,
// §3.4): 2D transfer functions, surface presence, lighting transfer functions
// and vicinity shading, each against its closed form along a ray through a
// linear field, plus the point location they rely on.
#include <gtest/gtest.h>

#include <cmath>

#include "optivol/error.h"
#include "optivol/field/tetrahedralize.h"
#include "optivol/optics/transfer_function_2d.h"
#include "optivol/render/mesh_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

std::shared_ptr<TetMesh> mesh_of(int n, const std::function<float(float, float, float)>& f) {
  return tetrahedralize(*test::unit_volume(n + 1, f), GridSplit::Kuhn6, "f");
}

// One ray along +x through (0.43, 0.37) of a 4^3-cell Kuhn mesh of f = a x:
// the ray meets f = a s at depth s in [0, 1] (|grad f| = a), and crosses tet
// faces at least at the cube planes x = 0.25 k. TF: grey c = 0.8, tau0 per
// unit, constant over [lo, hi].
struct XRay {
  float a;
  MeshRenderer r;
  Camera cam = test::x_axis_camera(0.43f, 0.37f);
  explicit XRay(float slope = 1) : a(slope), r(mesh_of(4, [slope](float x, float, float) { return slope * x; })) {}
  static TransferFunction tf(float tau0, float lo = -4, float hi = 4) {
    return TransferFunction({{lo, 0.8f, 0.8f, 0.8f, tau0}, {hi, 0.8f, 0.8f, 0.8f, tau0}}, false);
  }
  Image render(const TransferFunction& t, const RenderOptions& o) const { return r.render(t, cam, o); }
};

RenderOptions gauss_options(int n = 8) {
  RenderOptions o = test::exact_options();
  o.scheme = "gauss";
  o.gauss_points = n;
  return o;
}

TEST(MeshSurface, PointLocationWalksToTheTetHoldingThePoint) {
  // The walk from tet 0 reaches the tet of p, where the linear field's
  // interpolant is the field itself (float rounding of order-1 values, 1e-5);
  // outside the cube it reports false.
  const MeshRenderer r(mesh_of(5, [](float x, float y, float z) { return 0.2f + 0.3f * x - 0.5f * y + 0.7f * z; }));
  uint32_t seed = 7;
  auto u = [&] { return float((seed = seed * 1664525u + 1013904223u) >> 8) / float(1 << 24); };
  for (int i = 0; i < 200; ++i) {
    const Vec3 p(u(), u(), u());
    float f = -1;
    ASSERT_TRUE(r.value_at("f", p, f)) << p.x << " " << p.y << " " << p.z;
    EXPECT_NEAR(f, 0.2f + 0.3f * p.x - 0.5f * p.y + 0.7f * p.z, 1e-5f);
  }
  float f;
  EXPECT_FALSE(r.value_at("f", Vec3(1.3f, 0.5f, 0.5f), f));
  EXPECT_FALSE(r.value_at("f", Vec3(0.5f, -0.2f, 0.5f), f));
}

TEST(MeshSurface, ValuesAcrossTheSurfaceStopAtTheBoundary) {
  // The lighting TF's neighbour values: inside the mesh the field there
  // (f = x: 1e-5); beyond the face x = 1 the value where the segment leaves
  // the mesh, 1, whatever tet the visibility walk starts from (it stops at
  // the boundary; the exact walk along the segment decides).
  const MeshRenderer r(mesh_of(4, [](float x, float, float) { return x; }));
  MeshShading s;
  s.mesh = r.view("f");
  s.loc = {s.mesh.tets, s.mesh.points};
  const Vec3 p(0.8f, 0.43f, 0.37f);
  int32_t t = 0;
  float f;
  ASSERT_TRUE(s.loc.value(p, t, f));
  for (int32_t start : {t, int32_t(0), s.mesh.ntets - 1}) {
    int32_t hint = start;
    EXPECT_NEAR(s.value_toward(p, t, Vec3(-1, 0, 0), 0.5f, hint), 0.3f, 1e-5f);
    hint = start;
    EXPECT_NEAR(s.value_toward(p, t, Vec3(1, 0, 0), 0.5f, hint), 1.0f, 1e-5f) << start;
    hint = start;
    EXPECT_NEAR(s.value_toward(p, t, normalize(Vec3(1, 1, 0)), 2.0f, hint), 1.0f, 1e-5f) << start;
  }
}

TEST(MeshSurface, TwoDimensionalTfClassifiesByValueAndGradientMagnitude) {
  // A Gaussian in (v, g) centred on (0.5, 1), sigma (1/6, 0.2), cut at 3
  // sigma: on f = x (g = 1) its weight along the ray is exp(-(s - 1/2)^2 /
  // (2 sigma^2)) over exactly [0, 1], so the optical depth is
  // tau0 sigma sqrt(2 pi) erf(3 / sqrt 2) and the radiance c (1 - T). The
  // weight is smooth in each segment: 8-point Gauss errs far below float
  // rounding (1e-5). On f = 2x (g = 2, five sigma off in g) the weight is 0
  // at every sample and the ray sees nothing: T = 1 exactly.
  const float tau0 = 1.5f, sv = 1.0f / 6;
  RenderOptions o = gauss_options();
  o.tf2d = std::make_shared<TransferFunction2D>(parse_transfer_function_2d(
      R"({"primitives": [{"shape": "gaussian", "center": [0.5, 1], "sigma": [0.16666667, 0.2],
          "color": [0.6, 0.3, 0.9], "tau": 1.5}]})",
      "tf2d"));
  const double depth = tau0 * sv * std::sqrt(2 * M_PI) * std::erf(3 / std::sqrt(2.0));
  const double T = std::exp(-depth);
  const XRay one(1), two(2);
  for (const char* g : {"cell", "vertex"}) {
    o.gradient = g;
    const Image img = one.render(XRay::tf(0), o);
    const float* p = img.pixel(0, 0);
    EXPECT_NEAR(p[3], 1 - T, 1e-5) << g;
    EXPECT_NEAR(p[0], 0.6 * (1 - T), 1e-5) << g;
    EXPECT_NEAR(p[2], 0.9 * (1 - T), 1e-5) << g;
    EXPECT_EQ(two.render(XRay::tf(0), o).pixel(0, 0)[3], 0.0f) << g;
  }
  // The 2D TF's samples are not a 1D TF of the scalar: linear refuses.
  o.scheme = "linear";
  EXPECT_THROW(one.render(XRay::tf(0), o), Error);
  o.scheme = "auto";  // default: gauss
  EXPECT_NEAR(one.render(XRay::tf(0), o).pixel(0, 0)[3], 1 - T, 1e-4);
}

TEST(MeshSurface, IsoPresenceAsOpacityIntegratesToTheHatsArea) {
  // Levoy's iso presence p = max(0, 1 - |f_v - f| / (r |g|)) on f = x is a
  // hat of half-width r about s = f_v, so with presence as opacity the
  // optical depth is tau0 r. The exact scheme's trapezoid errs at the hat's
  // three kinks by at most tau0 h^2 / (2 r) together (slope jumps tau0/r,
  // 2 tau0/r, tau0/r, each costing |jump| h^2 / 8): 8e-5 at h = 0.004; the
  // radiance is c (1 - T) to the float rounding of 250 sub-steps (2e-5).
  const float tau0 = 2, r = 0.2f;
  RenderOptions o = test::exact_options();
  o.scheme = "exact";
  o.step = 0.004f;
  o.presence = "iso";
  o.presence_value = 0.5f;
  o.presence_width = r;
  o.presence_opacity = true;
  const XRay x;
  const double T = std::exp(-double(tau0) * r);
  Image img = x.render(XRay::tf(tau0), o);
  const float* p = img.pixel(0, 0);
  EXPECT_NEAR(p[3], 1 - T, 1e-4);
  EXPECT_NEAR(p[0], 0.8 * (1 - T), 1e-4);
  // Boundary presence p = min(1, |g| / g_ref): with g_ref 4 the constant
  // p = 1/4 scales tau, T = exp(-tau0 / 4) (Gauss exact for constants).
  o.scheme = "gauss";
  o.presence = "boundary";
  o.presence_gradient = 4;
  EXPECT_NEAR(x.render(XRay::tf(tau0), o).pixel(0, 0)[3], 1 - std::exp(-tau0 / 4.0), 1e-5);
  // g_ref defaults to the largest gradient magnitude over the mesh, 1: p = 1.
  o.presence_gradient = 0;
  EXPECT_NEAR(x.render(XRay::tf(tau0), o).pixel(0, 0)[3], 1 - std::exp(-tau0), 1e-5);
  // Presence weights the shading: C ((1 - p) + p L). With p = 1/4 and
  // Lambert under a light at 60 degrees to the normal (L = kd cos = 1/2),
  // C' = 7/8 C: the radiance is 7/8 c (1 - T), opacity unchanged.
  o.presence_gradient = 4;
  o.presence_opacity = false;
  o.shading = "lambert";
  o.kd = 1;
  o.ks = 0;
  o.glow = 0;
  o.lights = {"directional:1,1.7320508,0"};
  img = x.render(XRay::tf(tau0), o);
  p = img.pixel(0, 0);
  EXPECT_NEAR(p[3], 1 - std::exp(-tau0), 1e-5);
  EXPECT_NEAR(p[0], 0.875 * 0.8 * (1 - std::exp(-tau0)), 1e-5);
  // Exact isosurfaces take their colour from the 1D TF: not with presence.
  o.isovalues = {0.5f};
  EXPECT_THROW(x.render(XRay::tf(tau0), o), Error);
}

TEST(MeshSurface, ContourPresenceMarksTheSamplesNextToTheContour) {
  // Kraus' table (256 bins over the data range [0, 1]) marks a sample when
  // the bins of f -+ h/2 (h the step) span f_v = 0.5, a bin boundary: that
  // holds for s in [127/256 - h/2, 129/256 + h/2), so the optical depth is
  // tau0 (h + 1/128), up to the trapezoid's error at the two jumps (at most
  // tau0 h/2 each): a bound, not a closed form, as the marked set is a step
  // function the sub-steps straddle. A contour outside the data marks nothing.
  const float tau0 = 2, h = 0.002f;
  RenderOptions o = test::exact_options();
  o.scheme = "exact";
  o.step = h;
  o.presence = "contour";
  o.presence_value = 0.5f;
  o.presence_opacity = true;
  const XRay x;
  const double depth = -std::log(1 - x.render(XRay::tf(tau0), o).pixel(0, 0)[3]);
  EXPECT_NEAR(depth, tau0 * (h + 1.0 / 128), tau0 * h + 1e-6);
  o.presence_value = 3;
  EXPECT_EQ(x.render(XRay::tf(tau0), o).pixel(0, 0)[3], 0.0f);
}

TEST(MeshSurface, LightingTfWeightsTheDiffuseTermByTheValuesAcrossTheSurface) {
  // Lum & Ma: the values at -+d along the gradient, here (s - d, s + d) on
  // f = x, pick kd's weight: 0.2 where f_low = s - d <= 0.5, else 1. With
  // d = 0.25 the switch is at s = 0.75, a tet face, so kd is constant in
  // each segment; Lambert at 60 degrees gives L = kd / 2, so the radiance is
  //   c/2 [0.2 (1 - e^{-0.75 tau0}) + e^{-0.75 tau0} - e^{-tau0}]
  // (8-point Gauss on smooth segments: float rounding, 1e-5). The samples
  // at s + d beyond the mesh take the last tet's clamped value; only f_low
  // decides here, and it lies inside.
  const float tau0 = 1.2f;
  RenderOptions o = gauss_options();
  o.shading = "lambert";
  o.kd = 1;
  o.ks = 0;
  o.glow = 0;
  o.lights = {"directional:1,1.7320508,0"};
  float d = 0;
  o.lighting_tf = std::make_shared<TransferFunction2D>(parse_lighting_transfer_function(
      R"({"distance": 0.25, "primitives": [{"shape": "rectangle", "value": [-1, 0.5], "gradient": [-1, 2],
          "diffuse": 0.2, "specular": 0}]})",
      "ltf", d));
  o.lighting_tf_distance = d;
  const XRay x;
  const double e75 = std::exp(-0.75 * tau0), e1 = std::exp(-double(tau0));
  const double want = 0.4 * (0.2 * (1 - e75) + e75 - e1);
  for (const char* g : {"cell", "vertex"}) {
    o.gradient = g;
    const Image img = x.render(XRay::tf(tau0), o);
    const float* p = img.pixel(0, 0);
    EXPECT_NEAR(p[0], want, 1e-5) << g;
    EXPECT_NEAR(p[3], 1 - e1, 1e-5) << g;
  }
}

TEST(MeshSurface, VicinityCountsTheOpenLatticeDirections) {
  // On f = x every direction with dx > 0 meets denser samples and every
  // other direction does not (equal values within rounding are not denser):
  // 17 of 26 open wherever the samples stay in the mesh. A point on the face
  // x = 1 sends its dx > 0 directions out of the mesh at once: all open. At
  // the bottom of the bowl |p - c|^2 all are occluded, at the top of the
  // cap -|p - c|^2 none.
  const int radius = 2;
  const MeshRenderer lin(mesh_of(8, [](float x, float, float) { return x; }));
  const float h = lin.mean_edge(), reach = radius * h;
  const auto& v = lin.vicinity("f", radius);
  const auto& pos = lin.positions();
  int interior = 0, face = 0;
  for (size_t i = 0; i < pos.size(); ++i) {
    const Vec3 p = pos[i];
    auto in = [&](float a) { return a >= reach && a <= 1 - reach; };
    if (in(p.x) && in(p.y) && in(p.z)) {
      EXPECT_FLOAT_EQ(v[i], 17.0f / 26) << p.x << " " << p.y << " " << p.z;
      ++interior;
    }
    if (p.x == 1 && in(p.y) && in(p.z)) {
      EXPECT_FLOAT_EQ(v[i], 1.0f);
      ++face;
    }
  }
  EXPECT_GT(interior, 0);
  EXPECT_GT(face, 0);
  for (float sign : {1.0f, -1.0f}) {
    const MeshRenderer bowl(mesh_of(8, [sign](float x, float y, float z) {
      return sign * ((x - 0.5f) * (x - 0.5f) + (y - 0.5f) * (y - 0.5f) + (z - 0.5f) * (z - 0.5f));
    }));
    const auto& b = bowl.vicinity("f", radius);
    const auto& bp = bowl.positions();
    for (size_t i = 0; i < bp.size(); ++i)
      if (length(bp[i] - Vec3(0.5f)) < 1e-6f) {
        EXPECT_EQ(b[i], sign > 0 ? 0.0f : 1.0f);
      }
  }
}

TEST(MeshSurface, VicinityShadingScalesTheEmissionByTheInterpolatedVicinity) {
  // Vicinity shading with glow 0 and kd 1 makes C' = C V(x), V the points'
  // vicinity interpolated in each tet. Along the ray through (0.43, 0.37)
  // of f = x with radius 1, a point's V is 17/26 where its first sample
  // x + h stays in the mesh and 1 where it leaves, so V(s) is the piecewise
  // linear function of those values at the lattice planes x = k/8 (the
  // ray's tets span one lattice cell in x, and V depends on x alone there).
  // The radiance c int tau0 e^{-tau0 s} V(s) ds is summed independently
  // (midpoint rule, 1e5 pieces); Gauss on linear-times-exponential
  // segments errs below float rounding (1e-5).
  const float tau0 = 1.5f;
  const MeshRenderer r(mesh_of(8, [](float x, float, float) { return x; }));
  const float h = r.mean_edge();
  ASSERT_GT(h, 0.125f);
  ASSERT_LT(h, 0.25f);
  auto V_at_plane = [&](int k) { return float(k) / 8 + h > 1 ? 1.0 : 17.0 / 26; };
  auto V = [&](double s) {
    const int k = std::min(7, int(s * 8));
    const double w = s * 8 - k;
    return (1 - w) * V_at_plane(k) + w * V_at_plane(k + 1);
  };
  double want = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double s = (i + 0.5) / n;
    want += 0.8 * tau0 * std::exp(-tau0 * s) * V(s) / n;
  }
  RenderOptions o = gauss_options();
  o.shading = "vicinity";
  o.vicinity_radius = 1;
  o.kd = 1;
  o.ks = 0;
  o.glow = 0;
  const Camera cam = test::x_axis_camera(0.43f, 0.37f);
  const TransferFunction tf = XRay::tf(tau0);
  const Image img = r.render(tf, cam, o);
  const float* p = img.pixel(0, 0);
  EXPECT_NEAR(p[0], want, 1e-5);
  EXPECT_NEAR(p[3], 1 - std::exp(-double(tau0)), 1e-5);
}

TEST(MeshSurface, ProjectedTetrahedraSampleTheSameModels) {
  // Projected tetrahedra integrate each fragment's segment with the same
  // sampled source term as the ray caster: the images agree to the
  // rasterizer's float rounding (1e-4). A 2D TF and boundary presence with
  // Blinn-Phong on f = (x + y + z)/3 seen along z.
  const MeshRenderer r(mesh_of(4, [](float x, float y, float z) { return (x + y + z) / 3; }));
  Camera cam = test::axis_camera();
  cam.parallel_scale = 0.4f;
  RenderOptions o = test::exact_options(12, 12);
  o.tf2d = std::make_shared<TransferFunction2D>(parse_transfer_function_2d(
      R"({"primitives": [{"shape": "gaussian", "center": [0.5, 0.577], "sigma": [0.2, 0.5], "color": [0.9, 0.5, 0.2],
          "tau": 3}]})",
      "tf2d"));
  o.presence = "boundary";
  o.shading = "blinn-phong";
  RenderOptions p = o;
  p.method = "projected";
  const TransferFunction tf = XRay::tf(1);
  const Image a = r.render(tf, cam, o), b = r.render(tf, cam, p);
  EXPECT_LE(test::max_abs_diff(a, b), 1e-4);
  EXPECT_GT(a.pixel(6, 6)[3], 0.1f) << "the 2D TF must show";
}

}  // namespace
}  // namespace optivol

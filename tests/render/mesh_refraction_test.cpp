// Refraction on tetrahedral meshes (issue 4 §4): Snell's law and the Fresnel
// weights at a planar interface, total internal reflection, the exact
// parabola of the ray equation where n^2 is linear, and the straight-ray
// integral when n is uniform.
#include "optivol/render/mesh_refraction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "optivol/error.h"
#include "optivol/field/tetrahedralize.h"
#include "optivol/render/mesh_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

std::shared_ptr<TetMesh> mesh_of(int n, const std::function<float(float, float, float)>& f) {
  return tetrahedralize(*test::unit_volume(n + 1, f), GridSplit::Kuhn6, "f");
}

// Fresnel's unpolarized reflectance from the angle forms, in double.
double fresnel(double cos_i, double n1, double n2) {
  const double sin_t = n1 / n2 * std::sqrt(1 - cos_i * cos_i);
  if (sin_t >= 1) return 1;
  const double ti = std::acos(cos_i), tt = std::asin(sin_t);
  if (ti == 0) return std::pow((n1 - n2) / (n1 + n2), 2);
  const double rs = std::sin(ti - tt) / std::sin(ti + tt), rp = std::tan(ti - tt) / std::tan(ti + tt);
  return 0.5 * (rs * rs + rp * rp);
}

struct Leaving {
  Vec3 d;
  float w;
};

// A tracer over the renderer's mesh with a transparent TF (the weights are
// the Fresnel factors alone) and cell gradients.
template <MeshScheme S = MeshScheme::Linear>
MeshRefractionTracer<S> tracer(const MeshRenderer& r, const TransferFunction& tf) {
  MeshRefractionTracer<S> tr;
  tr.mesh = r.view("f");
  tr.optics.tf = tf.view();
  tr.geo.loc = {tr.mesh.tets, tr.mesh.points};
  tr.geo.grad = r.gradients("f", false).data();
  tr.diag = std::sqrt(3.0f);
  tr.eps = 1e-5f;
  return tr;
}

std::vector<Leaving> trace(const MeshRefractionTracer<MeshScheme::Linear>& tr, const Ray& ray) {
  std::vector<Leaving> out;
  tr.trace(ray, -1, [&](Vec3 d, float w) {
    out.push_back({d, w});
    return Rgb();
  });
  return out;
}

const TransferFunction kClear({{0.0f, 0, 0, 0, 0}, {2.0f, 0, 0, 0, 0}}, false);

TEST(MeshRefraction, SnellAndFresnelAtAPlanarInterface) {
  // f = x with the interface f = 0.5 between n = 1 and n = 1.5 (normal along
  // x, exact as a cell gradient). A ray at 30 degrees to the normal splits
  // into the mirror direction with weight R and the refracted one, sin t =
  // sin 30 / 1.5, with 1 - R: float rounding of unit vectors (1e-5).
  const MeshRenderer r(mesh_of(4, [](float x, float, float) { return x; }));
  auto tr = tracer(r, kClear);
  tr.mode = RefractionMode::Snell;
  const float iso[1] = {0.5f}, n[2] = {1.0f, 1.5f};
  tr.iso = iso;
  tr.niso = 1;
  tr.region_n = n;
  const double th = M_PI / 6;
  const Vec3 d(float(std::cos(th)), 0, float(std::sin(th)));
  const auto out = trace(tr, Ray{Vec3(0, 0.5f, 0.2f) - d, d});
  ASSERT_EQ(out.size(), 2u);
  const double R = fresnel(std::cos(th), 1, 1.5), st = std::sin(th) / 1.5;
  double total = 0;
  for (const Leaving& l : out) {
    total += l.w;
    if (l.d.x < 0) {  // reflected
      EXPECT_NEAR(l.d.x, -std::cos(th), 1e-5);
      EXPECT_NEAR(l.d.z, std::sin(th), 1e-5);
      EXPECT_NEAR(l.w, R, 1e-5);
    } else {
      EXPECT_NEAR(l.d.x, std::sqrt(1 - st * st), 1e-5);
      EXPECT_NEAR(l.d.z, st, 1e-5);
      EXPECT_NEAR(l.w, 1 - R, 1e-5);
    }
    EXPECT_NEAR(l.d.y, 0, 1e-6);
  }
  EXPECT_NEAR(total, 1, 1e-6) << "energy is kept";
  // From n = 1.5 into n = 1 at 60 degrees (past the critical 41.8): all of
  // it is reflected.
  const float n2[2] = {1.5f, 1.0f};
  tr.region_n = n2;
  const double th2 = M_PI / 3;
  const Vec3 d2(float(std::cos(th2)), 0, float(std::sin(th2)));
  const auto tir = trace(tr, Ray{Vec3(0, 0.5f, 0.05f) - d2 * 0.5f, d2});
  ASSERT_EQ(tir.size(), 1u);
  EXPECT_NEAR(tir[0].w, 1, 1e-6);
  EXPECT_NEAR(tir[0].d.x, -std::cos(th2), 1e-5);
  EXPECT_NEAR(tir[0].d.z, std::sin(th2), 1e-5);
}

TEST(MeshRefraction, AClipRegionCutsTheMediumWithoutAnInterface) {
  // The glass slab x in [0.225, 0.775] (the isosurface 0.45 of f = 1 -
  // |2x - 1|, linear in every tet: the kink x = 0.5 is a lattice plane), n
  // 1.5, met at 35 degrees, the medium cut by a clip plane whose face is no
  // interface (render/mesh_refraction.h). Kept x <= 0.5: the split at the
  // front face only (R mirrored, 1 - R refracted and leaving unbent at the
  // cut); kept x >= 0.5: the path starts in the glass, the split at the back
  // face from 1.5 into 1 (sin t = 1.5 sin 35); kept x <= 0.2: one straight
  // path. Float rounding of unit vectors (1e-5).
  const MeshRenderer r(mesh_of(4, [](float x, float, float) { return 1.0f - std::fabs(2.0f * x - 1.0f); }));
  auto tr = tracer(r, kClear);
  tr.mode = RefractionMode::Snell;
  const float iso[1] = {0.45f}, n[2] = {1.0f, 1.5f};
  tr.iso = iso;
  tr.niso = 1;
  tr.region_n = n;
  const double th = 35 * M_PI / 180;
  const Vec3 d(float(std::cos(th)), float(std::sin(th)), 0);
  const Ray ray{Vec3(0.25f, 0.2f, 0.5f) - d * 2.0f, d};
  struct Case {
    Vec3 n;
    float d;
    double eta_i, eta_t;  // at the one interface left (0: none)
  };
  for (const Case& c :
       {Case{Vec3(-1, 0, 0), 0.5f, 1.0, 1.5}, Case{Vec3(1, 0, 0), -0.5f, 1.5, 1.0}, Case{Vec3(-1, 0, 0), 0.2f, 0, 0}}) {
    tr.clip = {};
    tr.clip.add(c.n, c.d);
    const auto out = trace(tr, ray);
    if (c.eta_i == 0) {
      ASSERT_EQ(out.size(), 1u);
      EXPECT_NEAR(out[0].w, 1, 1e-6);
      EXPECT_NEAR(length(out[0].d - d), 0, 1e-6);
      continue;
    }
    ASSERT_EQ(out.size(), 2u) << c.d;
    const double R = fresnel(std::cos(th), c.eta_i, c.eta_t), st = std::sin(th) * c.eta_i / c.eta_t;
    const Leaving& refl = out[0].d.x < 0 ? out[0] : out[1];
    const Leaving& refr = out[0].d.x < 0 ? out[1] : out[0];
    EXPECT_NEAR(refl.w, R, 1e-5) << c.d;
    EXPECT_NEAR(length(refl.d - Vec3(-d.x, d.y, d.z)), 0, 1e-5) << c.d;
    EXPECT_NEAR(refr.w, 1 - R, 1e-5) << c.d;
    EXPECT_NEAR(refr.d.x, std::sqrt(1 - st * st), 1e-5) << c.d;
    EXPECT_NEAR(refr.d.y, st, 1e-5) << c.d;
  }
}

TEST(MeshRefraction, TheRayEquationGivesTheParabolaWhereNSquaredIsLinear) {
  // f = 1 + x and n(f) = sqrt(f) (4096 points: interpolation error 1e-9), so
  // n^2 = 1 + x and, in sigma (ds = n dsigma), x'' = grad(n^2/2) = x/2: the
  // path is x0 + v0 s + s^2/4 x-hat with v = v0 + s/2 x-hat, which the
  // leapfrog step follows exactly (a constant kick). A ray entering the
  // bottom face at (0.4, 0.5, 0) with direction (0.1, 0, 1)/|.| leaves the
  // top at sigma = 1/v0z (v_z is constant), with v = v0 + x-hat/(2 v0z); the
  // chord there is cut at the same fraction as sigma. Float rounding over
  // the steps: 1e-4.
  const MeshRenderer r(mesh_of(4, [](float x, float, float) { return 1 + x; }));
  std::vector<float> value, index;
  for (int i = 0; i < 4096; ++i) {
    value.push_back(1 + float(i) / 4095);
    index.push_back(std::sqrt(value.back()));
  }
  auto tr = tracer(r, kClear);
  tr.mode = RefractionMode::Continuous;
  tr.index = {value.data(), index.data(), 4096};
  tr.dt = 0.01f;
  const Vec3 d0 = normalize(Vec3(0.1f, 0, 1));
  const auto out = trace(tr, Ray{Vec3(0.4f, 0.5f, 0) - d0 * (1 / d0.z), d0});
  ASSERT_EQ(out.size(), 1u);
  const double n0 = std::sqrt(1.4), v0x = n0 * d0.x, v0z = n0 * d0.z;
  const double vx = v0x + 0.5 / v0z, len = std::hypot(vx, v0z);
  EXPECT_NEAR(out[0].d.x, vx / len, 1e-4);
  EXPECT_NEAR(out[0].d.z, v0z / len, 1e-4);
  EXPECT_NEAR(out[0].w, 1, 1e-6);
  EXPECT_GT(out[0].d.x, 2 * d0.x) << "the path must bend toward higher n";
}

TEST(MeshRefraction, AUniformIndexLeavesTheStraightRayIntegral) {
  // With n the same everywhere nothing bends, and both models must give the
  // ray caster's image: the chords and the interface cut the tet segments
  // into pieces the linear scheme integrates exactly (float rounding, 1e-5).
  const MeshRenderer r(mesh_of(5, test::blobs));
  Camera cam;
  cam.position = Vec3(1.8f, -1.2f, 1.5f);
  cam.focal_point = Vec3(0.5f, 0.5f, 0.5f);
  cam.view_up = Vec3(0, 0, 1);
  const TransferFunction tf({{0.0f, 0.2f, 0.4f, 0.9f, 0.5f}, {0.6f, 0.9f, 0.5f, 0.1f, 6.0f}, {1.2f, 1, 1, 1, 9}},
                            false);
  RenderOptions o = test::exact_options(16, 16);
  o.scheme = "linear";
  const Image want = r.render(tf, cam, o);
  RenderOptions c = o;
  c.refraction = "continuous";
  c.refraction_index = {{0.0f, 1.3f}};
  EXPECT_LE(test::max_abs_diff(r.render(tf, cam, c), want), 1e-5);
  RenderOptions s = o;
  s.refraction = "snell";
  s.isovalues = {0.4f};
  s.refraction_indices = {1.3f, 1.3f};
  EXPECT_LE(test::max_abs_diff(r.render(tf, cam, s), want), 1e-5);
  // And a real index step changes the image.
  s.refraction_indices = {1.0f, 1.6f};
  EXPECT_GT(test::max_abs_diff(r.render(tf, cam, s), want), 1e-3);
  s.method = "projected";
  EXPECT_THROW(r.render(tf, cam, s), Error);
}

}  // namespace
}  // namespace optivol

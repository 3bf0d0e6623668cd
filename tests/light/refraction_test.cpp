// Refraction (survey §3.4): Snell's law, Fresnel weights, the ray equation
// and the grid tracer of both index models, each against a closed form.
#include "optivol/light/refraction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "optivol/core/clip.h"
#include "optivol/integrate/exact.h"
#include "optivol/render/grid_refraction.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/traverse/macrocell.h"
#include "test_util.h"

namespace optivol {
namespace {

constexpr double kPi = 3.14159265358979323846;

// --- Snell and Fresnel ----------------------------------------------------

// The vector form against the scalar law: unit length, in the plane of
// incidence, on the far side, n1 sin(theta_i) = n2 sin(theta_t) to float
// rounding, and total internal reflection exactly beyond the critical angle.
TEST(Refraction, SnellsLawVectorForm) {
  const Vec3 nrm(0, 0, 1);
  for (float n1 : {1.0f, 1.33f, 1.5f})
    for (float n2 : {1.0f, 1.2f, 1.5f, 2.4f})
      for (int a = 0; a < 89; a += 4)
        for (float phi : {0.0f, 1.0f, 2.5f}) {
          const float th = float(a) * float(kPi) / 180.0f;
          const Vec3 d(std::sin(th) * std::cos(phi), std::sin(th) * std::sin(phi), -std::cos(th));
          Vec3 t;
          const bool through = refract_dir(d, nrm, n1, n2, t);
          const bool tir = n1 * std::sin(th) > n2;
          if (std::fabs(n1 * std::sin(th) - n2) < 1e-5f) continue;  // at the critical angle itself
          ASSERT_EQ(through, !tir) << n1 << " -> " << n2 << " at " << a << " deg";
          if (!through) continue;
          EXPECT_NEAR(length(t), 1.0f, 1e-6f);
          EXPECT_LT(dot(t, nrm), 0.0f);                     // continues through the interface
          EXPECT_NEAR(dot(t, cross(d, nrm)), 0.0f, 1e-6f);  // in the plane of incidence
          EXPECT_NEAR(n1 * length(cross(d, nrm)), n2 * length(cross(t, nrm)), 2e-6f);
        }
}

// Fresnel's reflectance against his angle forms
//   R_s = sin^2(ti - tt) / sin^2(ti + tt),  R_p = tan^2(ti - tt) / tan^2(ti + tt),
// an independent expression of the same law; and the special values: normal
// incidence ((n1 - n2)/(n1 + n2))^2, Brewster's angle (R_p = 0), total
// reflection, and Stokes' reciprocity R(ti, n1 -> n2) = R(tt, n2 -> n1).
TEST(Refraction, FresnelReflectanceClosedForms) {
  for (auto [n1, n2] : {std::pair{1.0, 1.5}, std::pair{1.5, 1.0}, std::pair{1.0, 1.33}, std::pair{2.0, 1.2}}) {
    for (int a = 1; a < 90; ++a) {
      const double ti = a * kPi / 180, st = n1 / n2 * std::sin(ti);
      const float R = fresnel_dielectric(float(std::cos(ti)), float(n1), float(n2));
      if (st >= 1) {
        EXPECT_EQ(R, 1.0f) << "total internal reflection at " << a;
        continue;
      }
      const double tt = std::asin(st);
      const double rs = std::pow(std::sin(ti - tt) / std::sin(ti + tt), 2);
      const double rp = std::pow(std::tan(ti - tt) / std::tan(ti + tt), 2);
      EXPECT_NEAR(R, 0.5 * (rs + rp), 2e-6) << n1 << " -> " << n2 << " at " << a;
      // Stokes: the same reflectance seen from the other side. There the
      // transmitted cosine is sqrt(1 - sin^2) of a float near 1 at grazing:
      // the rounding of sin^2 (6e-8) grows as 1/cos^2(ti).
      const double c = std::cos(ti);
      EXPECT_NEAR(R, fresnel_dielectric(float(std::cos(tt)), float(n2), float(n1)), 2e-6 + 3e-8 / (c * c));
    }
    const double r0 = (n1 - n2) / (n1 + n2);
    EXPECT_NEAR(fresnel_dielectric(1.0f, float(n1), float(n2)), r0 * r0, 1e-7);
    // Brewster: tan(tb) = n2 / n1, p is not reflected, R = R_s / 2.
    const double tb = std::atan(n2 / n1), tt = std::asin(n1 / n2 * std::sin(tb));
    const double rs = std::pow(std::sin(tb - tt) / std::sin(tb + tt), 2);
    EXPECT_NEAR(fresnel_dielectric(float(std::cos(tb)), float(n1), float(n2)), 0.5 * rs, 2e-6);
  }
}

TEST(Refraction, IndexMapIsPiecewiseLinearAndClamped) {
  const float v[] = {0, 1, 1, 3}, n[] = {1, 1.5f, 2, 3};
  const IndexMapView m{v, n, 4};
  float dn;
  EXPECT_FLOAT_EQ(m.eval(-1, dn), 1.0f);
  EXPECT_EQ(dn, 0.0f);
  EXPECT_FLOAT_EQ(m.eval(0.5f, dn), 1.25f);
  EXPECT_FLOAT_EQ(dn, 0.5f);
  EXPECT_FLOAT_EQ(m.eval(1.0f, dn), 2.0f);  // a step takes the value above it
  EXPECT_FLOAT_EQ(m.eval(2.0f, dn), 2.5f);
  EXPECT_FLOAT_EQ(dn, 0.5f);
  EXPECT_FLOAT_EQ(m.eval(7, dn), 3.0f);
  EXPECT_EQ(dn, 0.0f);
  const float one_v[] = {0}, one_n[] = {1.33f};
  EXPECT_FLOAT_EQ((IndexMapView{one_v, one_n, 1})(5.0f), 1.33f);
}

// --- The ray equation -------------------------------------------------------

// n^2 linear in x makes grad(n^2/2) constant: the path is a parabola in sigma,
// which the leapfrog scheme integrates exactly (to rounding), at any step.
TEST(Refraction, RayEquationStepIsExactForLinearSquaredIndex) {
  const Vec3 c(0.1f, 0.3f, -0.2f);  // grad(n^2/2)
  auto field = [&](Vec3 x, float& n, Vec3& gn) {
    n = std::sqrt(2.0f + 2.0f * dot(c, x));  // n^2 = 2 + 2 c.x
    gn = c / n;
  };
  const Vec3 x0(0.2f, -0.1f, 0.4f);
  Vec3 x = x0, v(0.8f, 0.5f, 0.9f);
  const Vec3 v0 = v;
  const float h = 0.05f;
  for (int k = 1; k <= 40; ++k) {
    ray_equation_step(x, v, h, field);
    const float s = h * float(k);
    const Vec3 want = x0 + v0 * s + c * (0.5f * s * s);
    EXPECT_NEAR(length(x - want), 0.0f, 2e-6f) << "step " << k;
    EXPECT_NEAR(length(v - (v0 + c * s)), 0.0f, 2e-6f);
  }
}

// --- The grid tracer ---------------------------------------------------------

// A float volume over [0,1]^3 with 33 samples per axis and the tracer around it.
struct Scene {
  std::shared_ptr<Volume> v;
  TransferFunction tf;
  std::vector<float> iv, in, iso, regions;
  Macrocells mc;
  Scene(const std::function<float(float, float, float)>& f, TransferFunction t)
      : v(test::unit_volume(33, f)), tf(std::move(t)) {}
  template <class Scheme = Exact>
  RefractionTracer<Scheme> tracer(RefractionMode mode, float dt) {
    RefractionTracer<Scheme> tr;
    tr.mode = mode;
    tr.grid = v->view<float>();
    tr.tf = tf.view();
    tr.grad.grid = tr.grid;
    tr.grad.mode = GradientSource::Mode::OnTheFly;  // central differences: exact on linear fields
    tr.dt = dt;
    tr.index = {iv.data(), in.data(), int32_t(iv.size())};
    tr.iso = iso.data();
    tr.niso = int32_t(iso.size());
    tr.region_n = regions.data();
    const GridView<float> g = tr.grid;
    mc = Macrocells(
        g.nx, g.ny, g.nz, [g](size_t i) { return g.data[i]; },
        [](size_t n, auto&& fn) {
          for (size_t i = 0; i < n; ++i) fn(i);
        });
    mc.classify([&](float lo, float hi) {
      for (float q : iso)
        if (q >= lo && q <= hi) return false;
      return true;
    });
    tr.mc = mc.view();
    tr.depth = 6;
    tr.frame = VoxelFrame::of(tr.grid, nullptr);
    return tr;
  }
};

TransferFunction clear_tf() { return TransferFunction({{0, 0, 0, 0, 0}, {1, 0, 0, 0, 0}}, false); }

// One type for every test's exit callback, so that trace_with (and the
// tracer's two walks under it) is compiled once here rather than once per
// lambda: seven copies made this the costliest test unit of the ASan build
// (docs/design.md, "A lean CI build").
using Leave = std::function<Rgb(Vec3, Vec3, float)>;

struct Exit {
  Vec3 x, d;
  float w;
};

// The exit callback of most tests: each path leaving the medium recorded,
// with no radiance of its own.
Leave record(std::vector<Exit>& exits) {
  return [&exits](Vec3 x, Vec3 e, float w) {
    exits.push_back({x, e, w});
    return Rgb();
  };
}

const Bbox kUnit{Vec3(0, 0, 0), Vec3(1, 1, 1)};

// Snell's law and the Fresnel split at the plane x = 0.5 (the isosurface of
// f = x, which the trilinear interpolant reproduces exactly): one reflected
// and one refracted path, weights R and 1 - R of the exact Fresnel
// reflectance, directions mirrored and bent by n1 sin(ti) = n2 sin(tt); the
// pixel is their weighted sum.
TEST(Refraction, SnellAtAPlanarInterface) {
  Scene s([](float x, float, float) { return x; }, clear_tf());
  s.iso = {0.5f};
  s.regions = {1.0f, 1.5f};
  const auto tr = s.tracer(RefractionMode::Snell, 0.05f);
  for (float deg : {0.0f, 10.0f, 30.0f, 55.0f}) {
    const float th = deg * float(kPi) / 180.0f;
    const Vec3 d(std::cos(th), std::sin(th) * 0.8f, std::sin(th) * 0.6f);
    const Ray ray{Vec3(0.5f, 0.5f, 0.5f) - d * 2.0f, d};  // through the centre of the plane
    std::vector<Exit> exits;
    const RayRadiance r =
        tr.trace_with(ray, Leave([&](Vec3 x, Vec3 e, float w) {
                        exits.push_back({x, e, w});
                        return Rgb(e.x > 0 ? 1.0f : 0.0f, e.x < 0 ? 1.0f : 0.0f, 0.0f);  // +x side red, -x side green
                      }));
    ASSERT_EQ(exits.size(), 2u) << deg;
    const float R = fresnel_dielectric(std::cos(th), 1.0f, 1.5f);
    const Exit& refl = exits[0].d.x < 0 ? exits[0] : exits[1];
    const Exit& refr = exits[0].d.x < 0 ? exits[1] : exits[0];
    EXPECT_NEAR(refl.w, R, 1e-6f);
    EXPECT_NEAR(refr.w, 1.0f - R, 1e-6f);
    EXPECT_NEAR(length(refl.d - Vec3(-d.x, d.y, d.z)), 0.0f, 1e-5f);
    const float sin_t = std::sqrt(refr.d.y * refr.d.y + refr.d.z * refr.d.z);
    EXPECT_NEAR(1.5f * sin_t, std::sin(th), 1e-5f) << deg;
    EXPECT_NEAR(refr.d.y * d.z - refr.d.z * d.y, 0.0f, 1e-6f);  // plane of incidence
    EXPECT_NEAR(r.L.x, 1.0f - R, 1e-6f);
    EXPECT_NEAR(r.L.y, R, 1e-6f);
    EXPECT_NEAR(r.T, 1.0f, 1e-6f);
  }
}

// From the dense side beyond the critical angle asin(1/1.5) = 41.8 deg all
// the light is reflected (one path, the whole weight, mirrored); just below
// it the path splits.
TEST(Refraction, TotalInternalReflection) {
  Scene s([](float x, float, float) { return x; }, clear_tf());
  s.iso = {0.5f};
  s.regions = {1.0f, 1.5f};
  const auto tr = s.tracer(RefractionMode::Snell, 0.05f);
  for (float deg : {41.0f, 43.0f, 60.0f}) {
    const float th = deg * float(kPi) / 180.0f;
    const Vec3 d(-std::cos(th), std::sin(th), 0.0f);  // from x = 1 toward the plane
    const Ray ray{Vec3(0.5f, 0.3f, 0.5f) - d * 2.0f, d};
    std::vector<Exit> exits;
    tr.trace_with(ray, record(exits));
    if (deg > 41.81f) {
      ASSERT_EQ(exits.size(), 1u) << deg;
      EXPECT_FLOAT_EQ(exits[0].w, 1.0f);
      EXPECT_NEAR(length(exits[0].d - Vec3(-d.x, d.y, d.z)), 0.0f, 1e-5f);
    } else {
      ASSERT_EQ(exits.size(), 2u) << deg;
      EXPECT_NEAR(exits[0].w + exits[1].w, 1.0f, 1e-6f);
    }
  }
}

// A glass slab between the planes x = 0.225 and 0.775 (the isosurface 0.45
// of f = 1 - |2x - 1|): with no absorption the exit weights sum to 1 at every
// depth (all splits followed up to it, the likelier branch beyond), the
// straight-through path has weight (1 - R)^2 (Stokes: the same R on both
// faces), leaves parallel to the incident ray, shifted sideways by
// t sin(ti - tt) / cos(tt) for the thickness t = 0.55.
TEST(Refraction, GlassSlabConservesEnergyAndShiftsTheRay) {
  Scene s([](float x, float, float) { return 1.0f - std::fabs(2.0f * x - 1.0f); }, clear_tf());
  s.iso = {0.45f};
  s.regions = {1.0f, 1.5f};
  const float th = 35.0f * float(kPi) / 180.0f;
  const Vec3 d(std::cos(th), std::sin(th), 0.0f);
  const Ray ray{Vec3(0.25f, 0.2f, 0.5f) - d * 2.0f, d};
  const float R = fresnel_dielectric(std::cos(th), 1.0f, 1.5f);
  const float tt = std::asin(std::sin(th) / 1.5f);
  for (int depth : {0, 1, 2, 6}) {
    auto tr = s.tracer(RefractionMode::Snell, 0.05f);
    tr.depth = depth;
    std::vector<Exit> exits;
    tr.trace_with(ray, record(exits));
    float sum = 0;
    for (const Exit& e : exits) sum += e.w;
    EXPECT_NEAR(sum, 1.0f, 1e-5f) << "depth " << depth;
    if (depth < 2) continue;
    // The direct path: leaves through x = 1 parallel to d.
    const Exit* direct = nullptr;
    for (const Exit& e : exits)
      if (e.x.x > 0.999f && std::fabs(e.w - (1 - R) * (1 - R)) < 1e-5f) direct = &e;
    ASSERT_NE(direct, nullptr) << "depth " << depth;
    EXPECT_NEAR(length(direct->d - d), 0.0f, 1e-5f);
    // Its line, against the incident line, is shifted by the slab formula.
    const Vec3 off = direct->x - ray.o;
    const float shift = length(off - d * dot(off, d));
    EXPECT_NEAR(shift, 0.55f * std::sin(th - tt) / std::cos(tt), 1e-4f);
  }
}

// A clip region keeps the medium inside it, its faces no interfaces (as
// the box's), on the glass slab above (x in [0.225, 0.775], n 1.5, 35
// degrees from the normal):
//  - kept x <= 0.5: the path splits at the first face (R into the mirror
//    direction, 1 - R refracted, sin(tt) = sin(th) / 1.5) and the refracted
//    path leaves at the cut x = 0.5 unbent;
//  - kept x >= 0.5: the path starts in the glass at the cut (no split
//    there), meets the back face from n = 1.5, and splits with the
//    reflectance from 1.5 into 1: the refracted path leaves through x = 1
//    with 1.5 sin(th) = sin(tt'), the reflected one at the cut;
//  - kept x <= 0.2: no interface is left: one straight path, weight 1.
// Float rounding of unit vectors and weights (1e-5).
TEST(Refraction, AClipRegionCutsTheMediumWithoutAnInterface) {
  Scene s([](float x, float, float) { return 1.0f - std::fabs(2.0f * x - 1.0f); }, clear_tf());
  s.iso = {0.45f};
  s.regions = {1.0f, 1.5f};
  const float th = 35.0f * float(kPi) / 180.0f;
  const Vec3 d(std::cos(th), std::sin(th), 0.0f);
  const Ray ray{Vec3(0.25f, 0.2f, 0.5f) - d * 2.0f, d};
  auto tr = s.tracer(RefractionMode::Snell, 0.05f);
  auto exits_with = [&](Vec3 n, float dd) {
    ClipRegion c;
    c.add(n, dd);
    tr.frame = VoxelFrame::of(tr.grid, &c);
    std::vector<Exit> exits;
    tr.trace_with(ray, record(exits));
    return exits;
  };
  {
    const auto ex = exits_with(Vec3(-1, 0, 0), 0.5f);
    ASSERT_EQ(ex.size(), 2u);
    const float R = fresnel_dielectric(std::cos(th), 1.0f, 1.5f), st = std::sin(th) / 1.5f;
    const Exit& refl = ex[0].d.x < 0 ? ex[0] : ex[1];
    const Exit& refr = ex[0].d.x < 0 ? ex[1] : ex[0];
    EXPECT_NEAR(refl.w, R, 1e-6f);
    EXPECT_NEAR(length(refl.d - Vec3(-d.x, d.y, d.z)), 0.0f, 1e-5f);
    EXPECT_NEAR(refr.w, 1 - R, 1e-6f);
    EXPECT_NEAR(length(refr.d - Vec3(std::sqrt(1 - st * st), st, 0)), 0.0f, 1e-5f);
    EXPECT_NEAR(refr.x.x, 0.5f, 1e-5f) << "leaves at the cut";
  }
  {
    const auto ex = exits_with(Vec3(1, 0, 0), -0.5f);
    ASSERT_EQ(ex.size(), 2u);
    const float R = fresnel_dielectric(std::cos(th), 1.5f, 1.0f), st = 1.5f * std::sin(th);
    ASSERT_LT(st, 1.0f);
    const Exit& refl = ex[0].d.x < 0 ? ex[0] : ex[1];
    const Exit& refr = ex[0].d.x < 0 ? ex[1] : ex[0];
    EXPECT_NEAR(refl.w, R, 1e-6f);
    EXPECT_NEAR(length(refl.d - Vec3(-d.x, d.y, d.z)), 0.0f, 1e-5f);
    EXPECT_NEAR(refl.x.x, 0.5f, 1e-5f) << "the reflected path leaves at the cut";
    EXPECT_NEAR(refr.w, 1 - R, 1e-6f);
    EXPECT_NEAR(length(refr.d - Vec3(std::sqrt(1 - st * st), st, 0)), 0.0f, 1e-5f);
    EXPECT_NEAR(refr.x.x, 1.0f, 1e-5f);
  }
  {
    const auto ex = exits_with(Vec3(-1, 0, 0), 0.2f);
    ASSERT_EQ(ex.size(), 1u);
    EXPECT_FLOAT_EQ(ex[0].w, 1.0f);
    EXPECT_NEAR(length(ex[0].d - d), 0.0f, 1e-6f);
    EXPECT_NEAR(ex[0].x.x, 0.2f, 1e-5f);
  }
}

// Snell's law and Fresnel's weights on a sheared grid (VoxelFrame::placed:
// rays mapped to voxels by A^-1, the interface normal the index-space
// gradient mapped by A^-T). The field f = g . x is affine in world and so in
// index coordinates (the trilinear interpolant is f, every estimator
// exact); the interface f = q is the plane with normal g / |g|. A ray at 35
// degrees to it splits into the mirror direction (weight R) and Snell's
// direction from n = 1 into 1.5 (weight 1 - R), computed here in double
// from the plane's normal: float rounding of unit vectors (1e-5).
TEST(Refraction, ShearedGridRefractsAtTheWorldsPlane) {
  const int n = 17;
  GridGeometry geo;
  geo.dims = {n, n, n};
  geo.spacing = Vec3(0.05f, 0.05f, 0.05f);
  geo.direction = {1, 0.3f, 0.2f, 0, 1, 0.25f, 0, 0, 1};
  geo.origin = Vec3(0.1f, 0.05f, 0.1f);
  const Affine3 a = geo.index_to_world(), inv = a.inverse();
  const Vec3 g(0.3f, 0.4f, 0.85f);
  std::vector<float> samples(size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        samples[size_t(i) + size_t(n) * (size_t(j) + size_t(n) * size_t(k))] =
            dot(g, a(Vec3(float(i), float(j), float(k))));
  GridView<float> view;
  view.data = samples.data();
  view.nx = view.ny = view.nz = n;
  const Vec3 centre = a(Vec3(8, 8, 8));
  const float q = dot(g, centre);
  std::vector<float> iso = {q}, regions = {1.0f, 1.5f};
  Macrocells mc(
      n, n, n, [&](size_t i) { return samples[i]; },
      [](size_t m, auto&& fn) {
        for (size_t i = 0; i < m; ++i) fn(i);
      });
  mc.classify([&](float lo, float hi) { return !(q >= lo && q <= hi); });
  const TransferFunction tf = clear_tf();
  RefractionTracer<Exact> tr;
  tr.mode = RefractionMode::Snell;
  tr.grid = view;
  tr.frame = VoxelFrame::placed(a, inv, geo.dims.data(), ClipRegion{});
  tr.tf = tf.view();
  tr.grad.grid = view;
  tr.grad.mode = GradientSource::Mode::OnTheFly;
  tr.dt = 0.01f;
  tr.iso = iso.data();
  tr.niso = 1;
  tr.region_n = regions.data();
  tr.mc = mc.view();
  // A direction at 35 degrees to the normal, in the plane of the normal and x.
  const double gl = std::sqrt(double(dot(g, g)));
  const double N[3] = {g.x / gl, g.y / gl, g.z / gl};
  double t[3] = {1 - N[0] * N[0], -N[0] * N[1], -N[0] * N[2]};
  const double tl = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
  const double th = 35 * kPi / 180;
  double d[3], refl[3], refr[3];
  const double st = std::sin(th) / 1.5, ct = std::sqrt(1 - st * st);
  for (int c = 0; c < 3; ++c) {
    t[c] /= tl;
    d[c] = std::cos(th) * N[c] + std::sin(th) * t[c];  // along +N: from f < q into f > q
    refl[c] = -std::cos(th) * N[c] + std::sin(th) * t[c];
    refr[c] = ct * N[c] + st * t[c];
  }
  const Vec3 dir{float(d[0]), float(d[1]), float(d[2])};
  std::vector<Exit> exits;
  tr.trace_with(Ray{centre - dir * 2.0f, dir}, record(exits));
  ASSERT_EQ(exits.size(), 2u);
  const float R = fresnel_dielectric(float(std::cos(th)), 1.0f, 1.5f);
  const Exit& back = dot(exits[0].d, g) < 0 ? exits[0] : exits[1];
  const Exit& on = dot(exits[0].d, g) < 0 ? exits[1] : exits[0];
  EXPECT_NEAR(back.w, R, 1e-6f);
  EXPECT_NEAR(on.w, 1 - R, 1e-6f);
  EXPECT_NEAR(length(back.d - Vec3(float(refl[0]), float(refl[1]), float(refl[2]))), 0.0f, 1e-5f);
  EXPECT_NEAR(length(on.d - Vec3(float(refr[0]), float(refr[1]), float(refr[2]))), 0.0f, 1e-5f);
  // Both leave through a face of the sheared box (index coordinates on it).
  for (const Exit* e : {&back, &on}) {
    const Vec3 u = inv(e->x);
    float m = 1e30f;
    for (int ax = 0; ax < 3; ++ax) m = std::fmin(m, std::fmin(std::fabs(u[ax]), std::fabs(float(n - 1) - u[ax])));
    EXPECT_LT(m, 1e-3f) << u.x << " " << u.y << " " << u.z;
  }
}

// A uniform index bends nothing: the path is the straight ray, and with a
// constant tau the transmittance is exp(-tau L) over the chord L.
TEST(Refraction, StraightRayInAUniformIndex) {
  Scene s([](float x, float y, float z) { return 0.3f * x + 0.2f * y + 0.5f * z; }, test::grey_slab_tf());
  s.iv = {0.0f, 1.0f};
  s.in = {1.4f, 1.4f};
  const auto tr = s.tracer(RefractionMode::Continuous, 0.01f);
  const Vec3 d = normalize(Vec3(1.0f, 0.4f, 0.25f));
  const Ray ray{Vec3(0.0f, 0.3f, 0.2f) - d, d};
  std::vector<Exit> exits;
  const RayRadiance r = tr.trace_with(ray, record(exits));
  ASSERT_EQ(exits.size(), 1u);
  float t0, t1;
  ASSERT_TRUE(intersect(kUnit, ray, t0, t1));
  EXPECT_NEAR(length(exits[0].d - d), 0.0f, 1e-6f);
  // Each step adds v h in float: at most ~2e-7 of rounding per step.
  const float steps = (t1 - t0) / 0.01f + 1;
  EXPECT_NEAR(length(exits[0].x - (ray.o + d * t1)), 0.0f, 2e-7f * steps);
  EXPECT_NEAR(r.T, std::exp(-2.0f * (t1 - t0)), 1e-5f);
}

// A medium stratified in y with n = a + g y: v_x = n cos(phi) = alpha is
// conserved (Snell's law in the continuous limit) and the path is the
// catenary n(y(x)) = alpha cosh(g (x - x0) / alpha), x0 = -(alpha/g)
// asinh(tan(phi0)) for a path entering at x = 0 with slope tan(phi0). With
// g > 0 the path bends toward the denser medium; with g < 0 it turns back
// (a mirage: total internal reflection in a graded medium). The exit
// point on x = 1 and direction are compared with the closed form; the error
// is second order in the step (leapfrog, and the chord cut at the face).
TEST(Refraction, CatenaryInALinearIndexConvergesSecondOrder) {
  struct Case {
    float a, g, y0, phi_deg;
  };
  for (const Case c : {Case{1.0f, 0.5f, 0.2f, 20.0f}, Case{1.5f, -0.5f, 0.3f, 15.0f}}) {
    Scene s([](float, float y, float) { return y; }, clear_tf());
    s.iv = {0.0f, 1.0f};
    s.in = {c.a, c.a + c.g};
    const double phi = c.phi_deg * kPi / 180, n0 = c.a + c.g * c.y0, alpha = n0 * std::cos(phi);
    const double x0 = -(alpha / c.g) * std::asinh(std::tan(phi));
    const double y_exit = (alpha * std::cosh(c.g * (1 - x0) / alpha) - c.a) / c.g;
    const double slope_exit = std::sinh(c.g * (1 - x0) / alpha);
    double err[3];
    int k = 0;
    for (float dt : {1.0f / 32, 1.0f / 64, 1.0f / 128}) {
      const auto tr = s.tracer(RefractionMode::Continuous, dt);
      const Vec3 d(float(std::cos(phi)), float(std::sin(phi)), 0.0f);
      const Ray ray{Vec3(0.0f, c.y0, 0.5f) - d * 0.5f, d};
      std::vector<Exit> exits;
      tr.trace_with(ray, record(exits));
      ASSERT_EQ(exits.size(), 1u);
      const Exit& e = exits[0];
      ASSERT_NEAR(e.x.x, 1.0f, 1e-5f) << "leaves through x = 1";
      EXPECT_EQ(e.d.y < 0, slope_exit < 0);  // turned back where g < 0
      // Snell's invariant: n sin(angle to the gradient) = n d_x = alpha.
      EXPECT_NEAR((c.a + c.g * e.x.y) * e.d.x, alpha, 0.5 * dt * dt);
      const double de = std::fabs(double(e.d.y) / double(e.d.x) - slope_exit);
      err[k++] = std::fabs(e.x.y - y_exit) + de;
    }
    // Second order: err <= C dt^2 at every step (C = 0.1, against a
    // measured 0.03-0.04 at dt = 1/32), and two halvings divide the error by
    // more than 10 (16 for exact second order; where the face cuts the last
    // chord varies with the step, so single halvings measure 2.8 to 7.8).
    std::printf("catenary errors at dt = 1/32, 1/64, 1/128: %g %g %g\n", err[0], err[1], err[2]);
    for (int i = 0; i < 3; ++i) {
      const double dt = 1.0 / (32 << i);
      EXPECT_LT(err[i], 0.1 * dt * dt) << i;
    }
    EXPECT_GT(err[0] / err[2], 10.0);
  }
}

// Through the renderer (options, decoding, the tracer in the tile loop): one
// orthographic ray along +x through f = x with tau(f) = 4 f and a grey
// colour c, an interface at x = 0.5 met at normal incidence. The front half
// has optical depth 0.5 (T_a), the back half 1.5 (T_b), E = c (1 - T) on
// each (constant colour, exact scheme), and the pixel is
//   L = E_a + T_a [R (E_a + T_a B) + (1 - R) (E_b + T_b B)],
//   T = T_a (R T_a + (1 - R) T_b),  R = ((n1 - n2) / (n1 + n2))^2,
// the reflected path crossing the front half again. With n1 = n2 (R = 0) it
// is the straight-ray integral, as is the continuous model with a uniform n.
TEST(Refraction, RendererMatchesTheClosedFormAtNormalIncidence) {
  const auto v = test::unit_volume(33, [](float x, float, float) { return x; });
  const float c = 0.5f, B = 0.2f;
  const TransferFunction tf({{0, c, c, c, 0}, {1, c, c, c, 4}}, false);
  RenderOptions o = test::exact_options();
  o.background = {B, B, B};
  const double Ta = std::exp(-0.5), Tb = std::exp(-1.5), Ea = c * (1 - Ta), Eb = c * (1 - Tb);
  const Image straight = render(*v, tf, test::x_axis_camera(), o);
  EXPECT_NEAR(straight.pixel(0, 0)[0], Ea + Ta * (Eb + Tb * B), 1e-5);
  for (float n2 : {1.0f, 1.5f, 2.4f}) {
    RenderOptions r = o;
    r.refraction = "snell";
    r.isovalues = {0.5f};
    r.refraction_indices = {1.0f, n2};
    const Image img = render(*v, tf, test::x_axis_camera(), r);
    const double R = std::pow((1.0 - n2) / (1.0 + n2), 2);
    EXPECT_NEAR(img.pixel(0, 0)[0], Ea + Ta * (R * (Ea + Ta * B) + (1 - R) * (Eb + Tb * B)), 1e-5) << n2;
    EXPECT_NEAR(1.0f - img.pixel(0, 0)[3], Ta * (R * Ta + (1 - R) * Tb), 1e-5) << n2;
  }
  RenderOptions u = o;
  u.refraction = "continuous";
  u.refraction_index = {{0.0f, 1.33f}};
  EXPECT_NEAR(render(*v, tf, test::x_axis_camera(), u).pixel(0, 0)[0], straight.pixel(0, 0)[0], 1e-5);
}

}  // namespace
}  // namespace optivol

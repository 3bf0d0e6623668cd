// The lane source term (light/shade_lanes.h) against the scalar one
// (light/shade.h's reflected()), and the packet kernel's shaded frames
// against the scalar kernel's.
#include "optivol/light/shade_lanes.h"

#include <gtest/gtest.h>

#include <cmath>

#include "optivol/core/rng.h"
#include "optivol/render/grid_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

// Every model with a lane form, with directional, point and head lights, on
// random gradients (including zero and back-facing ones) and positions: the
// factor C'/C equals reflected() within 1e-5 relative (floored at 1e-3). The
// only difference is cos^s instead of std::pow: by repeated squaring for
// whole s up to 64 (relative error below (s - 1) 6e-8), by pow_unit
// otherwise (below 3e-7 + 2.6e-7 s |ln c|: 1e-5 where cos^s is still above
// 1e-3 of the lobe's peak at s = 32); the rest is the same float arithmetic
// up to order. Shininess 12.5 takes pow_unit, the others squaring.
TEST(ShadeLanes, EqualsTheScalarSourceTerm) {
  ShadingSetup s;
  s.lights = make_light_set({"headlight:0.3", "directional:-1,-0.4,-0.5:0.8", "point:0.2,1.5,2:0.6"}, "test");
  s.glow = 0.15f;
  s.brdf.kd = 0.7f;
  s.brdf.ks = 0.3f;
  for (float shin : {0.0f, 1.0f, 8.0f, 12.5f, 32.0f, 63.0f})
    for (ShadingModel m : {ShadingModel::Lambert, ShadingModel::Phong, ShadingModel::BlinnPhong}) {
      s.model = m;
      s.brdf.shininess = shin;
      ASSERT_TRUE(shading_has_lanes(s));
      double worst = 0;
      for (uint64_t i = 0; i < 4000; ++i) {
        auto u = [&](int k) { return 2.0f * uniform01(i, uint64_t(k), 7) - 1.0f; };
        const Vec3 view = normalize(Vec3(u(0), u(1), u(2)));
        const Vec3 g = i % 97 == 0 ? Vec3() : Vec3(u(3), u(4), u(5)) * 3.0f;
        const Vec3 uvox(u(6) + 1, u(7) + 1, u(8) + 1);
        const Vec3 origin(-0.5f, 0.1f, 0.2f), spacing(0.5f, 0.25f, 1.0f);
        const Rgb want = reflected(s, g, origin + uvox * spacing, view);
        const RayShading r = ray_shading(s, view, origin, spacing);
        Rgb3<float> C{1.0f, 1.0f, 1.0f};
        shade_lanes(r, g.x, g.y, g.z, uvox.x, uvox.y, uvox.z, C);
        for (int c = 0; c < 3; ++c) {
          const float got = c == 0 ? C.r : (c == 1 ? C.g : C.b);
          worst = std::fmax(worst, std::fabs(got - want[c]) / std::fmax(1e-3f, want[c]));
        }
      }
      EXPECT_LT(worst, 1e-5) << int(m) << " s = " << shin;
    }
  s.model = ShadingModel::CookTorrance;
  EXPECT_FALSE(shading_has_lanes(s));
  s.model = ShadingModel::BlinnPhong;
  s.use_phase = true;
  EXPECT_FALSE(shading_has_lanes(s));
}

// Whole frames: the packet kernel's shaded image equals the scalar kernel's
// within 1e-5 (the lane term's 1e-5 relative on radiances below 1, summed
// over a front-to-back composite whose weights add to at most 1), for each
// model and scheme; without empty-space skipping (and with no early
// termination) both take every sample of the same lattice. (With skipping
// the packet kernel's walk takes other samples: integrate_walk_packets.)
TEST(ShadeLanes, PacketFramesEqualTheScalarKernel) {
  const auto f32 = test::unit_volume(40, test::blobs);
  const TransferFunction tf = test::blob_tf();
  for (const char* model : {"lambert", "phong", "blinn-phong"})
    for (const char* scheme : {"exact", "riemann", "taylor"}) {
      RenderOptions o = test::exact_options(24, 24);
      // Both encodings of the gradient volume (the 4-byte codes for the exact scheme).
      o.gradient_storage = std::string(scheme) == "exact" ? GradientStorage::Compact : GradientStorage::Half;
      o.shading = model;
      o.scheme = scheme;
      o.lights = {"headlight:0.4", "directional:-1,-0.4,-0.5", "point:0.5,2,-1:0.5"};
      o.jitter = true;
      o.ert_threshold = 0;
      o.simd = false;
      RenderStats s1, s2;
      const Image scalar = render(*f32, tf, test::oblique_camera(), o, &s1);
      o.simd = true;
      const Image packet = render(*f32, tf, test::oblique_camera(), o, &s2);
      EXPECT_LE(test::max_abs_diff(scalar, packet), 1e-5) << model << " " << scheme;
      EXPECT_GT(s2.samples, 0u);
      o.empty_space_skipping = false;
      const Image packet_all = render(*f32, tf, test::oblique_camera(), o, &s2);
      o.simd = false;
      const Image scalar_all = render(*f32, tf, test::oblique_camera(), o, &s1);
      EXPECT_LE(test::max_abs_diff(scalar_all, packet_all), 1e-5) << model << " " << scheme;
      EXPECT_EQ(s1.samples, s2.samples);
    }
}

}  // namespace
}  // namespace optivol

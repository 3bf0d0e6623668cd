// Environment-map lighting (issue 4 §4): the prefiltered lobes against their
// closed forms under a uniform and a half sky, and an env-lit render.
#include "optivol/light/environment.h"

#include <gtest/gtest.h>

#include <cmath>

#include "optivol/error.h"
#include "optivol/field/tetrahedralize.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/render/mesh_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

std::vector<float> sky(int w, int h, Rgb top, Rgb bottom) {
  std::vector<float> rgb(size_t(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) rgb[(size_t(y) * w + x) * 3 + c] = (y < h / 2 ? top : bottom)[c];
  return rgb;
}

TEST(Environment, PrefilteredLobesUnderUniformAndHalfSkies) {
  // Uniform radiance L0: every lobe is normalized, so each map is L0 (the
  // cosine and Phong lobes are summed over 128 x 64 texels with exact solid
  // angles: 0.5% covers the midpoint rule on the s = 32 lobe).
  const Rgb L0(0.5f, 1.0f, 2.0f);
  const Environment u(64, 32, sky(64, 32, L0, L0), 32, PhaseFunction::HenyeyGreenstein, 0.5f, true);
  const EnvironmentView v = u.view(1);
  for (const Vec3 d : {Vec3(0, 0, 1), Vec3(1, 0, 0), normalize(Vec3(-1, 2, -0.5f)), Vec3(0, 0, -1)})
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(v.diffuse(d)[c], L0[c], 5e-3f * L0[c]);
      EXPECT_NEAR(v.specular(d)[c], L0[c], 5e-3f * L0[c]);
      EXPECT_NEAR(v.phase(d)[c], L0[c], 5e-3f * L0[c]);
    }
  // Light from the upper hemisphere only: the cosine lobe about +z sees all
  // of it (L0), about -z none, about a horizontal normal half (L0 / 2, the
  // cosine-weighted quarter sphere). 2%: the diffuse map's 32 x 16 texels
  // and the sky's edge between two rows.
  const Environment half(64, 32, sky(64, 32, L0, Rgb(0)), 32, PhaseFunction::Isotropic, 0, false);
  const EnvironmentView hv = half.view(1);
  EXPECT_NEAR(hv.diffuse(Vec3(0, 0, 1)).y, 1.0f, 0.02f);
  EXPECT_NEAR(hv.diffuse(Vec3(0, 0, -1)).y, 0.0f, 0.02f);
  EXPECT_NEAR(hv.diffuse(Vec3(1, 0, 0)).y, 0.5f, 0.02f);
}

TEST(Environment, UniformSkyAddsItsRadianceToALambertianSample) {
  // f = x seen along +x with the default headlight and a uniform sky of
  // radiance 1 (written as a PFM): Lambert (kd 1, glow 0) reflects 1 from
  // the headlight head-on and D = 1 from the sky, twice the headlight alone.
  const std::string path = std::string(::testing::TempDir()) + "optivol_sky.pfm";
  Image img(16, 8);
  for (float& x : img.rgba) x = 1.0f;
  write_image(img, path);
  const GridRenderer r(test::unit_volume(9, [](float x, float, float) { return x; }));
  const TransferFunction tf = test::grey_slab_tf();
  const Camera cam = test::x_axis_camera();
  RenderOptions o = test::exact_options();
  o.shading = "lambert";
  o.kd = 1;
  o.ks = 0;
  o.glow = 0;
  const Image head = r.render(tf, cam, o);
  o.environment = path;
  EXPECT_NEAR(r.render(tf, cam, o).pixel(0, 0)[0], 2 * head.pixel(0, 0)[0], 5e-3f * head.pixel(0, 0)[0]);
  // The same sky as EXR (the project's setup installs OpenEXR) lights the same.
  const std::string exr = std::string(::testing::TempDir()) + "optivol_sky.exr";
  write_image(img, exr);
  o.environment = exr;
  EXPECT_NEAR(r.render(tf, cam, o).pixel(0, 0)[0], 2 * head.pixel(0, 0)[0], 5e-3f * head.pixel(0, 0)[0]);
  o.environment = path + ".png";
  write_image(img, o.environment);
  EXPECT_THROW(r.render(tf, cam, o), Error);  // 8-bit: not radiance
  o.environment = path + ".missing.pfm";
  EXPECT_THROW(r.render(tf, cam, o), Error);
  o.environment = path;
  o.shading = "vicinity";  // lit by its own uniform sky
  EXPECT_THROW(r.render(tf, cam, o), Error);
}

TEST(Environment, MedianCutLightsPartitionTheSkysEnergy) {
  // A uniform sky L0 = 1: the 32 regions tile the sphere, so their
  // intensities (1/pi) int L dw sum to 4 (float sums of 8192 texels, 1e-4).
  const Environment u(64, 32, sky(64, 32, Rgb(1), Rgb(1)), 32, PhaseFunction::Isotropic, 0, false);
  ASSERT_EQ(u.lights().size(), size_t(kEnvLights));
  double total = 0, lo = 1e30, hi = 0;
  for (const Light& l : u.lights()) {
    total += l.intensity.y;
    lo = std::min(lo, double(l.intensity.y));
    hi = std::max(hi, double(l.intensity.y));
    EXPECT_NEAR(length(l.v), 1.0f, 1e-5f);
  }
  EXPECT_NEAR(total, 4.0, 1e-4);
  // Equal energy up to the texel rows and columns a cut cannot split (a
  // region after five cuts holds about 256 texels, its cut lines 8 to 16
  // apart): 1.14 measured, 1.5 allowed.
  EXPECT_LT(hi / lo, 1.5) << hi / lo;
}

TEST(Environment, ASunLightsTablesAndGoochLikeADirectionalLight) {
  // A black sky with one bright texel (at theta 60.5, phi 178.6 degrees, the
  // eye's side of f = x seen along +x) of radiance pi / dw: median cut gives
  // one light from that texel's centre with intensity 1 (the resampling's
  // bilinear weights leak 1e-6 of it to neighbours). brdf-table and gooch
  // lit by it must equal the same models under that directional light of
  // intensity 1 (1e-4 relative: the leak and float rounding).
  const int w = 128, h = 64, tx = 63, ty = 21;
  const double pi = 3.14159265358979323846;
  const double th0 = ty * pi / h, th1 = (ty + 1) * pi / h, dw = (2 * pi / w) * (std::cos(th0) - std::cos(th1));
  std::vector<float> rgb(size_t(w) * h * 3, 0.0f);
  for (int c = 0; c < 3; ++c) rgb[(size_t(ty) * w + tx) * 3 + c] = float(pi / dw);
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 4; ++c) img.pixel(x, y)[c] = c < 3 ? rgb[(size_t(y) * w + x) * 3 + c] : 1.0f;
  const std::string path = std::string(::testing::TempDir()) + "optivol_sun.pfm";
  write_image(img, path);
  const double th = (ty + 0.5) * pi / h, ph = (tx + 0.5) * 2 * pi / w;
  const Vec3 to_sun(float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)), float(std::cos(th)));
  const Environment env(path, 32, PhaseFunction::Isotropic, 0, false);
  double E = 0;
  for (const Light& l : env.lights()) E += l.intensity.y;
  EXPECT_NEAR(E, 1.0, 1e-4);
  char light[160];
  std::snprintf(light, sizeof light, "directional:%.9g,%.9g,%.9g:1", -to_sun.x, -to_sun.y, -to_sun.z);

  const GridRenderer r(test::unit_volume(9, [](float x, float, float) { return x; }));
  const TransferFunction tf = test::grey_slab_tf();
  const Camera cam = test::x_axis_camera();
  for (const char* model : {"brdf-table", "gooch"}) {
    RenderOptions o = test::exact_options();
    o.shading = model;
    o.brdf = "lambert";
    o.kd = 1;
    o.ks = 0;
    o.glow = 0;
    o.lights = {light};
    const Image want = r.render(tf, cam, o);
    o.lights = {"headlight:0"};  // the sky alone
    o.environment = path;
    const Image got = r.render(tf, cam, o);
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(got.pixel(0, 0)[c], want.pixel(0, 0)[c], 1e-4 * want.pixel(0, 0)[c]) << model;
    EXPECT_GT(want.pixel(0, 0)[0], 0.05f) << model << ": the sun must light the sample";
  }

  // With --shadows every model sees the map as its median-cut lights, each
  // shadowed through the same transmittance query as a light: the sun texel
  // must light exactly as the shadowed directional light (1e-4 as above).
  // A phase model scatters the map's int L p dw = pi p for this sun (the
  // prefiltered P(v)), a quarter of the lights' 4 pi p for intensity 1. The
  // shadow ray from the sample (x = 0.5 ... the ray's samples) toward the
  // sun crosses the tau = 2 medium: shadowed must differ from unshadowed by
  // more than 10% (e^{-2 d} with d >= 0.5 / sin 60.5 deg at the ray's centre).
  auto shadowed_sun = [&](const auto& renderer, const char* model, const char* what) {
    RenderOptions o = test::exact_options();
    o.shading = model;
    o.brdf = "lambert";
    o.g = 0.4f;
    o.glow = 0;
    o.shadows = true;
    o.lights = {light};
    const Image want = renderer.render(tf, cam, o);
    o.lights = {"headlight:0"};
    o.environment = path;
    const Image got = renderer.render(tf, cam, o);
    o.shadows = false;
    const Image bare = renderer.render(tf, cam, o);
    const float scale = std::string(model) == "hg" ? 0.25f : 1.0f;
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(got.pixel(0, 0)[c], scale * want.pixel(0, 0)[c], 1e-4 * want.pixel(0, 0)[c]) << model << what;
    EXPECT_GT(want.pixel(0, 0)[0], 0.01f) << model << what << ": the sun must light the sample";
    EXPECT_LT(got.pixel(0, 0)[0], 0.9f * bare.pixel(0, 0)[0]) << model << what << ": the medium must shadow the sun";
  };
  for (const char* model : {"lambert", "phong", "blinn-phong", "cook-torrance", "brdf-table", "gooch", "hg"})
    shadowed_sun(r, model, " (grid)");
  // Meshes share the shading (light/shade.h) and shadow through the mesh
  // medium: the same field tetrahedralized, the same equality.
  const MeshRenderer mesh(
      tetrahedralize(*test::unit_volume(9, [](float x, float, float) { return x; }), GridSplit::Kuhn6));
  for (const char* model : {"lambert", "hg"}) shadowed_sun(mesh, model, " (mesh)");
}

}  // namespace
}  // namespace optivol

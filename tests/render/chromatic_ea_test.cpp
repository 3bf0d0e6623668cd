// Emission-absorption with per-channel extinction (render/chromatic_ea.h):
// closed forms per channel, each channel against the grey estimator with
// that channel's tau, and the refusals.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "optivol/error.h"
#include "optivol/field/tetrahedralize.h"
#include "optivol/optics/transfer_function_2d.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/render/mesh_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

using test::top_camera;

// A TF with per-channel tau as the loader builds it: the grey tau of each
// point is the channels' maximum, the channels in the extinction table.
TransferFunction chromatic_tf(const std::vector<TfPoint>& colour, const std::vector<Rgb>& tau) {
  std::vector<TfPoint> grey = colour, taus = colour;
  for (size_t i = 0; i < colour.size(); ++i) {
    grey[i].tau = std::fmax(tau[i].x, std::fmax(tau[i].y, tau[i].z));
    taus[i] = {colour[i].value, tau[i].x, tau[i].y, tau[i].z, 0};
  }
  TransferFunction tf(grey, false);
  tf.set_extinction(std::make_shared<TransferFunction>(taus, false));
  return tf;
}

// Channel c of `chroma` against the grey render `grey_render(tf_c)` of the TF
// whose tau is the channel's: the largest difference, and (in `lit`) how far
// the reference is from the background (so the medium is seen).
template <class Render>
double channel_error(const Image& chroma, const std::vector<TfPoint>& colour, const std::vector<Rgb>& tau, int ch,
                     const std::array<float, 3>& background, Render&& grey_render, double& lit) {
  std::vector<TfPoint> grey = colour;
  for (size_t i = 0; i < grey.size(); ++i) grey[i].tau = ch == 0 ? tau[i].x : (ch == 1 ? tau[i].y : tau[i].z);
  const Image ref = grey_render(TransferFunction(grey, false));
  double worst = 0;
  for (size_t i = 0; i < ref.rgba.size(); i += 4) {
    worst = std::fmax(worst, std::fabs(chroma.rgba[i + size_t(ch)] - ref.rgba[i + size_t(ch)]));
    lit += std::fabs(ref.rgba[i + size_t(ch)] - background[size_t(ch)]);
  }
  return worst;
}

// A homogeneous unit box seen along z (path length 1): channel c is
// c_c (1 - e^-tau_c) + B_c e^-tau_c, which the exact scheme integrates
// exactly (1e-5 relative: float exponentials). tau_r = 20 would end a grey
// march (T below the threshold after a twentieth of the box), but blue
// (tau 0.1) must still see the background: termination waits for every
// channel. Alpha is 1 - the mean of the channels' T.
// The box, its TF and options, and its closed form at the inner pixels.
struct Box {
  Rgb c{0.9f, 0.6f, 0.3f}, tau{20.0f, 2.0f, 0.1f}, B{0.2f, 0.4f, 0.8f};
  TransferFunction tf = chromatic_tf({{0, c.x, c.y, c.z, 0}, {1, c.x, c.y, c.z, 0}}, {tau, tau});
  RenderOptions options() const {
    RenderOptions o;
    o.width = o.height = 8;
    o.background = {B.x, B.y, B.z};
    o.threads = 2;
    return o;
  }
  void check(const Image& img) const {
    double mean_T = 0;
    for (int ch = 0; ch < 3; ++ch) mean_T += std::exp(-double(tau[ch])) / 3.0;
    for (int y = 1; y < 7; ++y)
      for (int x = 1; x < 7; ++x) {
        const float* p = img.pixel(x, y);
        for (int ch = 0; ch < 3; ++ch) {
          const double T = std::exp(-double(tau[ch]));
          const double expect = c[ch] * (1 - T) + B[ch] * T;
          EXPECT_NEAR(p[ch], expect, 1e-5 * expect) << "channel " << ch << " at " << x << "," << y;
        }
        EXPECT_NEAR(p[3], 1.0 - mean_T, 1e-5);
      }
  }
};

TEST(ChromaticEa, HomogeneousBoxClosedFormPerChannel) {
  const auto v = test::unit_volume(5, [](float, float, float) { return 1.0f; });
  const Box box;
  box.check(GridRenderer(v).render(box.tf, top_camera(), box.options()));
}

// Channel c of a per-channel render equals the grey estimator's render of the
// TF whose tau is tau_c (same colour, same samples: the same jitter stream and
// step, early termination off), to float rounding (2e-5 absolute on values
// below 1; the grey render runs on the SIMD packet kernel, an independent
// implementation of the same sums), for every scheme, on a heterogeneous
// field with the channels' tau shaped differently along the value axis.
TEST(ChromaticEa, EachChannelIsTheGreyEstimatorWithItsTau) {
  const auto v = test::unit_volume(20, [](float x, float y, float z) { return test::blobs(x, y, z); });
  const std::vector<TfPoint> colour = {
      {0, 0.2f, 0.5f, 0.9f, 0}, {0.3f, 0.9f, 0.4f, 0.1f, 0}, {0.6f, 0.3f, 0.8f, 0.5f, 0}, {1, 1, 1, 1, 0}};
  const std::vector<Rgb> tau = {Rgb(0, 0, 0), Rgb(4, 1, 0.5f), Rgb(2, 9, 3), Rgb(12, 3, 25)};
  const TransferFunction tf = chromatic_tf(colour, tau);
  const GridRenderer r(v);
  for (const char* scheme : {"exact", "riemann", "taylor"}) {
    RenderOptions o;
    o.width = o.height = 24;
    o.scheme = scheme;
    o.ert_threshold = 0;
    o.background = {0.1f, 0.2f, 0.3f};
    o.threads = 2;
    const Image chroma = r.render(tf, test::oblique_camera(), o);
    double lit = 0;
    for (int ch = 0; ch < 3; ++ch)
      EXPECT_LT(channel_error(
                    chroma, colour, tau, ch, o.background,
                    [&](const TransferFunction& g) { return r.render(g, test::oblique_camera(), o); }, lit),
                2e-5)
          << scheme << " channel " << ch;
    EXPECT_GT(lit, 10.0) << "the medium is visible";
  }
}

// Meshes: the tetrahedralised box against the same closed forms (the
// linear scheme is exact for constant tau and colour), and each channel
// against the grey mesh estimator with that channel's tau (linear and gauss:
// the same scheme on the same segments; 2e-5).
TEST(ChromaticEa, MeshesCompositeEachChannelWithItsTau) {
  const auto cube = test::unit_volume(3, [](float, float, float) { return 1.0f; });
  const Box box;
  box.check(MeshRenderer(tetrahedralize(*cube, GridSplit::Kuhn6)).render(box.tf, top_camera(), box.options()));
  const auto v = test::unit_volume(10, [](float x, float y, float z) { return test::blobs(x, y, z); });
  const MeshRenderer r(tetrahedralize(*v, GridSplit::Kuhn6));
  const std::vector<TfPoint> colour = {
      {0, 0.2f, 0.5f, 0.9f, 0}, {0.3f, 0.9f, 0.4f, 0.1f, 0}, {0.6f, 0.3f, 0.8f, 0.5f, 0}, {1, 1, 1, 1, 0}};
  const std::vector<Rgb> taus = {Rgb(0, 0, 0), Rgb(4, 1, 0.5f), Rgb(2, 9, 3), Rgb(12, 3, 25)};
  const TransferFunction tf = chromatic_tf(colour, taus);
  for (const char* scheme : {"linear", "gauss"}) {
    RenderOptions m;
    m.width = m.height = 20;
    m.scheme = scheme;
    m.ert_threshold = 0;
    m.background = {0.1f, 0.2f, 0.3f};
    m.threads = 2;
    const Image chroma = r.render(tf, test::oblique_camera(), m);
    for (int ch = 0; ch < 3; ++ch) {
      double lit = 0;
      EXPECT_LT(channel_error(
                    chroma, colour, taus, ch, m.background,
                    [&](const TransferFunction& g) { return r.render(g, test::oblique_camera(), m); }, lit),
                2e-5)
          << scheme << " channel " << ch;
      EXPECT_GT(lit, 1.0) << scheme << " channel " << ch;
    }
  }
}

// What composites one grey tau (pre-classification, projected tetrahedra,
// the pre-integrated table) renders each channel's grey TF
// (render/channel_split.h): the box's closed forms per channel hold there
// too. Pre-classification and projected tetrahedra are exact for constant
// tau and colour (1e-5 as above); the pre-integrated table interpolates its
// length axis (64 samples of l up to the longest segment) between exact
// entries, within 2e-3 of e^{-tau l} at tau = 20 (a table test's bound,
// MeshShading.PreintegratedTable...), so it is checked at 2e-3.
TEST(ChromaticEa, GreyModelsRenderEachChannel) {
  const auto v = test::unit_volume(5, [](float, float, float) { return 1.0f; });
  const Box box;
  RenderOptions pre = box.options();
  pre.classify = "pre";
  pre.ert_threshold = 0;  // each channel would end at its own T < 1e-3 (an error of 1e-3 c)
  box.check(GridRenderer(v).render(box.tf, top_camera(), pre));
  const auto cube = test::unit_volume(3, [](float, float, float) { return 1.0f; });
  const MeshRenderer mesh(tetrahedralize(*cube, GridSplit::Kuhn6));
  RenderOptions projected = box.options();
  projected.method = "projected";
  projected.ert_threshold = 0;
  box.check(mesh.render(box.tf, top_camera(), projected));
}

// Shading with shadows per channel, against a closed form. The field f = z
// (exact under trilinear interpolation and central differences: the normal
// is +z) with a TF constant in colour c and per-channel tau over [0, 1]: a
// homogeneous unit box. Seen from above (depth s below the top) and lit from
// above (directional, travelling -z, irradiance E), Lambert (kd) with glow g:
// each sample's source tau c (g + kd E e^{-tau s}), the shadow ray's depth
// being the eye ray's. So
//   L_c = c_c [g (1 - e^{-tau_c}) + kd E (1 - e^{-2 tau_c}) / 2] + B_c e^{-tau_c}.
// tau_r = 8 beside tau_b = 0.3: a shadow ray that saw the grey (maximum)
// tau would darken blue by e^{-7.7 s}, far outside the bound. The step 0.002
// makes tau ds <= 0.016; the source, piecewise sampled along each step, errs
// by (tau ds)^2 / 24 relative, 1e-5; the shadow march is exact for constant
// tau. Bound 1e-3 relative (the mesh's Gauss nodes on each tet segment and
// its shadow march at the substep are of the same order; measured: 8.6e-6).
// The mesh case found that shadow rays from samples on a Kuhn diagonal
// plane, lying in it, saw no medium
// (MeshRenderer.RaysFromAFaceInItsPlaneStartInTheMesh).
TEST(ChromaticEa, ShadowedShadingPerChannelClosedForm) {
  const Rgb c(0.9f, 0.6f, 0.3f), tau(8.0f, 2.0f, 0.3f), B(0.1f, 0.2f, 0.4f);
  const TransferFunction tf = chromatic_tf({{0, c.x, c.y, c.z, 0}, {1, c.x, c.y, c.z, 0}}, {tau, tau});
  const float g = 0.15f, kd = 0.8f, E = 1.5f;
  RenderOptions o;
  o.width = o.height = 4;
  o.background = {B.x, B.y, B.z};
  o.threads = 2;
  o.step = 0.002f;
  o.ert_threshold = 0;
  o.shading = "lambert";
  o.kd = kd;
  o.glow = g;
  o.lights = {"directional:0,0,-1:1.5"};
  o.shadows = true;
  Camera cam = top_camera();
  cam.parallel_scale = 0.25f;  // inside the box's faces
  auto check = [&](const Image& img, const char* what) {
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x)
        for (int ch = 0; ch < 3; ++ch) {
          const double t = tau[ch], T = std::exp(-t);
          const double expect = c[ch] * (g * (1 - T) + kd * E * (1 - T * T) / 2) + B[ch] * T;
          EXPECT_NEAR(img.pixel(x, y)[ch], expect, 1e-3 * expect) << what << " channel " << ch;
        }
  };
  const auto v = test::unit_volume(17, [](float, float, float z) { return z; });
  check(GridRenderer(v).render(tf, cam, o), "grid");
  const auto m = test::unit_volume(5, [](float, float, float z) { return z; });
  RenderOptions om = o;
  om.step = 0;
  check(MeshRenderer(tetrahedralize(*m, GridSplit::Kuhn6)).render(tf, cam, om), "mesh");
}

// A 2D TF replaces the 1D TF, and with it the per-channel tau: refused by name.
TEST(ChromaticEa, RefusesA2dTf) {
  const auto v = test::unit_volume(5, [](float, float, float) { return 1.0f; });
  const TransferFunction tf = chromatic_tf({{0, 1, 1, 1, 0}, {1, 1, 1, 1, 0}}, {Rgb(1, 2, 3), Rgb(1, 2, 3)});
  RenderOptions o;
  o.width = o.height = 4;
  Tf2dPrimitive rect;
  rect.a[0] = 0;
  rect.a[1] = 0;
  rect.b[0] = 1;
  rect.b[1] = 10;
  rect.color = Rgb(1, 1, 1);
  rect.tau = 1;
  o.tf2d = std::make_shared<TransferFunction2D>(std::vector<Tf2dPrimitive>{rect}, "rectangle");
  try {
    GridRenderer(v).render(tf, top_camera(), o);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("per-channel tau"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace optivol

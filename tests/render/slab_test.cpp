// The path tracer against plane-parallel radiative transfer (issue 12): a
// homogeneous slab under a normally incident directional light, reflected and
// transmitted radiance at several view angles, albedos up to 1, g up to 0.9
// and optical thicknesses from 0.1 to 10, against the adding-doubling solver
// of tests/render/slab_reference.h (itself checked against van de Hulst's and
// Chandrasekhar's published values in slab_reference_test.cpp). Slow (the
// thick conservative slabs scatter hundreds of times per path): label "slow",
// run once in the release build.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "optivol/field/volume.h"
#include "optivol/render/grid_renderer.h"
#include "render/slab_reference.h"

namespace optivol {
namespace {

// The slab z in [0, 1], |x|, |y| <= W, of extinction tau (per unit length).
// Light spreads sideways in it before it leaves: in the worst case here
// (albedo 1, g 0.9, tau 10: transport mean free path 1/(tau (1 - g)) = 1, the
// slab's thickness) the diffuse light decays laterally like
// e^{-pi r / (1 + 2 z_e)} with the extrapolation length z_e = 0.71 transport
// paths, a decay length of 0.77; W = 10 leaves a fraction of order e^{-13}
// of the light seen at the centre to the missing sides, far below the
// statistical error.
constexpr float kW = 10.0f;

std::shared_ptr<Volume> slab_volume() {
  GridGeometry g;
  g.dims = {2, 2, 2};
  g.spacing = Vec3(2 * kW, 2 * kW, 1);
  g.origin = Vec3(-kW, -kW, 0);
  return make_float_volume(g, std::make_shared<std::vector<float>>(8, 1.0f), "slab");
}

// Orthographic, a 0.04-wide patch at the centre of the top (reflection) or
// bottom (transmission) face, seen at cos theta = mu from its normal.
Camera slab_camera(bool reflected, double mu) {
  const double s = std::sqrt(1 - mu * mu);
  Camera c;
  c.focal_point = Vec3(0, 0, reflected ? 1 : 0);
  c.position = c.focal_point + Vec3(float(3 * s), 0, float(reflected ? 3 * mu : -3 * mu));
  c.view_up = Vec3(0, 1, 0);
  c.parallel_scale = 0.02f;
  return c;
}

struct Case {
  double albedo, g, tau;
  int spp;
};

// Each (case, face, view angle) is one image of 8 x 8 pixels, all of the same
// expected radiance; its mean has the standard error sqrt(sum se_i^2) / 64
// from the film's own per-pixel variances (independent pixels). All the
// comparisons enter one chi^2 with the reference's precision (its change from
// 32 to 64 nodes) beside the variance: with k terms, E = k and sd = sqrt(2k),
// and the bound k + 5 sqrt(2k) fails by chance with probability < 1e-4. No
// single comparison may be off by more than 4.5 of its sigma either
// (probability 7e-6 each), and the errors must be small enough for the test
// to bite: below 3 % of the radiance.
TEST(Slab, PathTracerMatchesAddingDoubling) {
  const std::vector<Case> cases = {
      {1.0, 0.0, 1.0, 8192},    // van de Hulst's table 12 slab
      {0.9, 0.75, 1.0, 8192},   // DISORT's HG anisotropy
      {0.5, 0.5, 0.1, 8192},    // optically thin
      {0.99, 0.9, 2.0, 16384},  // van de Hulst's g = 0.9
      {0.8, 0.0, 10.0, 16384},  // thick, absorbing (its transmission is 2e-4)
      {1.0, 0.9, 10.0, 8192},   // thick, conservative, forward
  };
  const std::vector<double> view = {0.9, 0.5};
  const auto vol = slab_volume();
  GridRenderer r(vol);
  double x2 = 0;
  int k = 0;
  for (const Case& c : cases) {
    const test::slab::Result ref = test::slab::solve_slab(c.albedo, c.g, c.tau, 64, view);
    const test::slab::Result coarse = test::slab::solve_slab(c.albedo, c.g, c.tau, 32, view);
    const float a = float(c.albedo), sigma = float(c.tau);
    const TransferFunction tf({{0, a, a, a, sigma}, {1, a, a, a, sigma}}, false);
    for (bool reflected : {true, false})
      for (size_t v = 0; v < view.size(); ++v) {
        RenderOptions o;
        o.estimator = "path";
        o.width = o.height = 8;
        o.samples = c.spp;
        o.error_image = true;
        o.lights = {"directional:0,0,-1:1"};
        o.phase = "hg";
        o.g = float(c.g);
        o.max_depth = 100000;
        o.threads = 0;
        o.seed = uint64_t(k) * 131 + 7;
        Image img;
        RenderStats st;
        r.render_into(img, tf, slab_camera(reflected, view[v]), o, &st);
        double m = 0, var = 0;
        for (int y = 0; y < 8; ++y)
          for (int x = 0; x < 8; ++x) {
            m += img.pixel(x, y)[1] / 64.0;
            const double se = st.error_image->pixel(x, y)[1];
            var += se * se / (64.0 * 64.0);
          }
        const size_t i = size_t(ref.view_begin) + v, ic = size_t(coarse.view_begin) + v;
        const double expect = reflected ? ref.r0[i] : ref.t0[i];
        const double prec = std::fabs(expect - (reflected ? coarse.r0[ic] : coarse.t0[ic])) + 1e-5 * expect;
        const double d = m - expect, sd = std::sqrt(var + prec * prec);
        std::printf("albedo %.2f g %.2f tau %5.2f %s mu %.2f: path %.6f +- %.6f, adding-doubling %.6f (+- %.1e)\n",
                    c.albedo, c.g, c.tau, reflected ? "R" : "T", view[v], m, std::sqrt(var), expect, prec);
        EXPECT_LT(std::fabs(d), 4.5 * sd)
            << c.albedo << " " << c.g << " " << c.tau << " " << reflected << " " << view[v];
        EXPECT_LT(std::sqrt(var), 0.03 * expect) << "not precise enough to test";
        x2 += d * d / (sd * sd);
        ++k;
      }
  }
  EXPECT_LT(x2, k + 5 * std::sqrt(2.0 * k)) << k << " comparisons";
}

}  // namespace
}  // namespace optivol

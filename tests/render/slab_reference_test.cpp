// The slab test's reference solver (tests/render/slab_reference.h) against
// published values, before the path tracer is measured against it
// (tests/render/slab_test.cpp).
#include "render/slab_reference.h"

#include <gtest/gtest.h>

namespace optivol::test::slab {
namespace {

// Chandrasekhar (1960, Table XIII): for conservative isotropic scattering
// H(1) = 2.90781 and H(0) = 1 (tabulated to 5 decimals).
TEST(SlabReference, ChandrasekharHFunction) {
  const std::vector<double> h = chandrasekhar_h(1.0, {0.0, 1.0}, 200);
  EXPECT_NEAR(h[0], 1.0, 1e-9);
  EXPECT_NEAR(h[1], 2.90781, 2e-5);
}

// The closed form HG azimuthal integral against a fine midpoint sum.
TEST(SlabReference, AzimuthalIntegralOfHenyeyGreenstein) {
  for (double g : {0.0, 0.5, 0.9, -0.7})
    for (double mi : {0.1, 0.5, 0.95})
      for (double mj : {0.2, 0.7, 0.99})
        for (double s : {-1.0, 1.0}) {
          const int m = 200000;
          double sum = 0;
          const double si = std::sqrt(1 - mi * mi), sj = std::sqrt(1 - mj * mj);
          for (int k = 0; k < m; ++k) sum += hg(g, s * mi * mj + si * sj * std::cos(2 * kPi * (k + 0.5) / m));
          sum *= 2 * kPi / m;
          EXPECT_NEAR(hg_azimuthal(g, mi, mj, s), sum, 1e-9 * sum) << g << " " << mi << " " << mj << " " << s;
        }
}

// van de Hulst (1980, vol. 1, ch. 9, table 12): a conservative isotropic slab
// of optical thickness 1 at normal incidence reflects a flux of 0.34133 and
// transmits 0.65867 (the beam included). Tabulated to 5 decimals.
TEST(SlabReference, VanDeHulstFluxes) {
  const Result r = solve_slab(1.0, 0.0, 1.0, 32, {});
  EXPECT_NEAR(r.flux_r, 0.34133, 1e-5);
  EXPECT_NEAR(r.flux_t, 0.65867, 1e-5);
  EXPECT_NEAR(r.e0, std::exp(-1.0), 1e-10);  // 2^20 squarings of e^-d
}

// A slab thick enough to be semi-infinite (tau 40 at albedo 0.9: its
// transmission is below e^-15) reflects Chandrasekhar's
//   L(mu) = a H(mu) H(1) / (4 pi (mu + 1))
// per unit irradiance at normal incidence.
TEST(SlabReference, SemiInfiniteIsChandrasekharsReflection) {
  const std::vector<double> view = {0.1, 0.3, 0.6, 0.9, 1.0};
  const Result r = solve_slab(0.9, 0.0, 40.0, 32, view);
  const std::vector<double> h = chandrasekhar_h(0.9, view, 200), h1 = chandrasekhar_h(0.9, {1.0}, 200);
  for (size_t i = 0; i < view.size(); ++i) {
    const double expect = 0.9 * h[i] * h1[0] / (4 * kPi * (view[i] + 1));
    EXPECT_NEAR(r.r0[size_t(r.view_begin) + i], expect, 1e-5 * expect) << view[i];
  }
}

// Energy: without absorption, reflected + transmitted flux is the incident
// flux, up to the quadrature's integration of the phase function (peaked at
// g = 0.9); and the view radiances converge in the number of nodes.
TEST(SlabReference, ConservesEnergyAndConverges) {
  const std::vector<double> view = {0.35, 0.65, 0.9};
  for (double g : {0.0, 0.75, 0.9}) {
    const Result a = solve_slab(1.0, g, 10.0, 32, view), b = solve_slab(1.0, g, 10.0, 64, view);
    EXPECT_NEAR(a.flux_r + a.flux_t, 1.0, 2e-3) << g;
    EXPECT_NEAR(b.flux_r + b.flux_t, 1.0, 1e-3) << g;
    for (size_t i = 0; i < view.size(); ++i) {
      const size_t ia = size_t(a.view_begin) + i, ib = size_t(b.view_begin) + i;
      EXPECT_NEAR(a.r0[ia], b.r0[ib], 2e-3 * b.r0[ib]) << g << " " << view[i];
      EXPECT_NEAR(a.t0[ia], b.t0[ib], 2e-3 * b.t0[ib]) << g << " " << view[i];
    }
  }
}

}  // namespace
}  // namespace optivol::test::slab

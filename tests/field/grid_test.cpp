// Reconstruction on regular grids (field/grid.h) and the volume owner.
#include "optivol/field/grid.h"

#include <gtest/gtest.h>

#include <random>

#include "optivol/error.h"
#include "optivol/field/volume.h"

namespace optivol {
namespace {

TEST(Grid, TrilinearReproducesTrilinearFunctionsExactly) {
  // f = a + bx + cy + dz + exy + ... (each variable at most linear) is in the
  // trilinear space, so reconstruction is exact up to float rounding (~1e-6).
  const int n = 6;
  std::vector<float> s(n * n * n);
  auto f = [](float x, float y, float z) { return 1 + 2 * x - y + 0.5f * z + 0.25f * x * y - 0.1f * x * y * z; };
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) s[i + n * (j + n * k)] = f(float(i), float(j), float(k));
  GridView<float> g;
  g.data = s.data();
  g.nx = g.ny = g.nz = n;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> U(0, float(n - 1));
  for (int t = 0; t < 10000; ++t) {
    const Vec3 u(U(rng), U(rng), U(rng));
    EXPECT_NEAR(g.trilinear(u), f(u.x, u.y, u.z), 2e-5f * (1 + std::fabs(f(u.x, u.y, u.z))));
  }
  // On the far faces too (u = n - 1 uses the last cell with fraction 1).
  EXPECT_NEAR(g.trilinear(Vec3(5, 5, 5)), f(5, 5, 5), 1e-4f);
  EXPECT_FLOAT_EQ(g.nearest(Vec3(2.4f, 3.6f, 0.5f)), f(2, 4, 1));
}

TEST(Volume, BoundsFollowTheVertexCentredConvention) {
  GridGeometry g;
  g.dims = {3, 4, 5};
  g.spacing = Vec3(0.5f, 2, 1);
  g.origin = Vec3(-1, 0, 10);
  auto s = std::make_shared<std::vector<float>>(60, 1.0f);
  const auto v = make_float_volume(g, s, "v");
  EXPECT_FLOAT_EQ(v->bounds().hi.x, 0.0f);   // -1 + 2 * 0.5
  EXPECT_FLOAT_EQ(v->bounds().hi.y, 6.0f);   // 3 * 2
  EXPECT_FLOAT_EQ(v->bounds().hi.z, 14.0f);  // 10 + 4
  g.spacing.y = 0;
  EXPECT_THROW(make_float_volume(g, s, "v"), Error);
}

}  // namespace
}  // namespace optivol

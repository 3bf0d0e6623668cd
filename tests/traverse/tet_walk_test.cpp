// The exact walk's predicates (traverse/tet_walk.h) against integer
// arithmetic. Compiled without contraction of multiply-adds, as the mesh
// renderer's sources are (tests/CMakeLists.txt).
#include "optivol/traverse/tet_walk.h"

#include <gtest/gtest.h>

#include <random>

// __int128 (GCC, Clang) holds the exact values.
#pragma GCC diagnostic ignored "-Wpedantic"

namespace optivol {
namespace {

// exact_sign(p, q, d) = sign of p . (q x d) for float vectors, through a
// double filter and, where it cannot decide, an exact expansion. Integer
// inputs below 2^24 scaled by 2^-8 are exact floats and make the value an
// exact integer (times 2^-24) that __int128 holds. Three kinds of case: random
// vectors; q = alpha p + beta d (the value exactly 0); and values of +-1
// among terms near 2^62, from Cassini's identity F(n-1) F(n+1) - F(n)^2 =
// (-1)^n on Fibonacci numbers near 2^20 (p = (x, F30, F31), d = (y, F29,
// F30), r = (1, 0, 0): p . (r x d) = F31 F29 - F30^2 = 1, whatever q adds of
// p and d), far below what the double filter can decide (1e-15 of the
// terms), so the expansion gives those signs.
TEST(MeshWalk, EdgeSignsAreExact) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> big(-(1 << 20), 1 << 20), coef(-3, 3), kind(0, 2), sign(0, 1), perm(0, 2);
  const int F29 = 514229, F30 = 832040, F31 = 1346269;
  int zeros = 0, near = 0, random = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    int p[3], q[3], d[3];
    const int k = kind(rng);
    if (k == 0) {
      for (int i = 0; i < 3; ++i) p[i] = big(rng), q[i] = big(rng), d[i] = big(rng);
    } else {
      int r[3] = {0, 0, 0};
      if (k == 1) {
        for (int i = 0; i < 3; ++i) p[i] = big(rng), d[i] = big(rng);
      } else {
        // A random axis order and signs keep the value +-1.
        const int a = perm(rng), b = (a + 1) % 3, c = (a + 2) % 3;
        p[a] = big(rng), p[b] = F30, p[c] = F31;
        d[a] = big(rng), d[b] = F29, d[c] = F30;
        r[a] = sign(rng) ? 1 : -1;
      }
      // |q| <= 7 * 2^20 + 1 < 2^24: still exact.
      const int al = coef(rng), be = coef(rng);
      for (int i = 0; i < 3; ++i) q[i] = al * p[i] + be * d[i] + r[i];
    }
    auto term = [](int a, int b, int c) { return __int128(a) * __int128(b) * __int128(c); };
    // p . (q x d) = p_x (q_y d_z - q_z d_y) + p_y (q_z d_x - q_x d_z) + p_z (q_x d_y - q_y d_x)
    const __int128 v = term(p[0], q[1], d[2]) - term(p[0], q[2], d[1]) + term(p[1], q[2], d[0]) -
                       term(p[1], q[0], d[2]) + term(p[2], q[0], d[1]) - term(p[2], q[1], d[0]);
    const int want = v > 0 ? 1 : (v < 0 ? -1 : 0);
    const float s = 1.0f / 256.0f;
    const Vec3 fp(p[0] * s, p[1] * s, p[2] * s), fq(q[0] * s, q[1] * s, q[2] * s), fd(d[0] * s, d[1] * s, d[2] * s);
    ASSERT_EQ(detail::exact_sign(fp, fq, fd), want) << "trial " << trial << " kind " << k;
    zeros += want == 0;
    near += k == 2 && (v == 1 || v == -1);
    random += k == 0 && want != 0;
  }
  // Each kind is present in numbers (a third of the trials each).
  EXPECT_GT(zeros, 50000);
  EXPECT_GT(near, 50000);
  EXPECT_GT(random, 50000);
}

}  // namespace
}  // namespace optivol

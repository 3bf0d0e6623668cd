// The inline exponentials against libm in double precision.
#include "optivol/math/exp.h"

#include <gtest/gtest.h>

#include <cmath>

namespace optivol {
namespace {

TEST(Exp, ExpNegRelativeErrorBelow3e7) {
  // Bound: polynomial truncation 5e-9 plus ~4 float roundings (4 * 6e-8).
  double worst = 0;
  for (double x = 0; x < 80; x += 1.0 / 4096) {
    const double ref = std::exp(-double(float(x)));
    worst = std::fmax(worst, std::fabs(exp_neg(float(x)) - ref) / ref);
  }
  EXPECT_LT(worst, 3e-7);
  EXPECT_EQ(exp_neg(90.0f), 0.0f);
  EXPECT_EQ(exp_neg(0.0f), 1.0f);
}

TEST(Exp, OneMinusExpNegHasNoCancellation) {
  // Relative error stays at float level for tiny x, where 1 - exp(-x) in float
  // would lose every digit.
  double worst = 0;
  for (double x = 1e-12; x < 60; x *= 1.001) {
    const float xf = float(x);
    const double ref = -std::expm1(-double(xf));
    worst = std::fmax(worst, std::fabs(one_minus_exp_neg(xf) - ref) / ref);
  }
  EXPECT_LT(worst, 4e-7);
}

}  // namespace
}  // namespace optivol

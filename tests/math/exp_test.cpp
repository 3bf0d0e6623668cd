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

TEST(Exp, LogAndUnitPowerAgainstLibm) {
  // log_pos: series truncation 7e-10 plus a few float roundings; measured as
  // an absolute error (ln x crosses 0 at x = 1, where relative error has no
  // meaning) scaled by max(1, |ln x|).
  double worst = 0;
  for (double x = 1e-30; x < 1e30; x *= 1.0007) {
    const float xf = float(x);
    const double ref = std::log(double(xf));
    worst = std::fmax(worst, std::fabs(log_pos(xf) - ref) / std::fmax(1.0, std::fabs(ref)));
  }
  EXPECT_LT(worst, 2e-7);
  // pow_unit = exp(x), x = s ln c: exp_neg's 3e-7 plus the absolute error of
  // x, which becomes relative in exp: s times log_pos's 2e-7 max(1, |ln c|)
  // plus the float rounding of the product (6e-8 |x|): at most
  // 3e-7 + 2.6e-7 max(s, |x|). The worst ratio of error to that bound is < 1.
  for (float s : {1.0f, 8.0f, 32.0f, 128.0f}) {
    double w = 0;
    for (double c = 1e-3; c <= 1.0; c += 1.0 / 8192) {
      const float cf = float(c);
      const double ref = std::pow(double(cf), double(s));
      if (ref < 1e-30) continue;
      const double x = std::fabs(s * std::log(double(cf)));
      w = std::fmax(w, std::fabs(pow_unit(cf, s) - ref) / ref / (3e-7 + 2.6e-7 * std::fmax(double(s), x)));
    }
    EXPECT_LT(w, 1.0) << s;
  }
  EXPECT_EQ(pow_unit(0.0f, 8.0f), 0.0f);
  EXPECT_EQ(pow_unit(-0.5f, 8.0f), 0.0f);
}

}  // namespace
}  // namespace optivol

// Special functions for the Williams–Max closed form (survey §2.4), in double
// precision on arguments x >= 0:
//   G+(x) = (sqrt(pi)/2) erfcx(x) = exp(x^2) * integral_x^inf exp(-t^2) dt
//   G-(x) = F(x), Dawson's integral = exp(-x^2) * integral_0^x exp(t^2) dt.
// The linear-extinction integral is exp(-quadratic): G+ when tau grows along
// the segment, G- when it falls. Both are bounded by 1 and decay like 1/(2x),
// so the closed form never forms exp(x^2) on its own and cannot overflow.
#pragma once

#include <cmath>

#include "optivol/core/hd.h"

namespace optivol {

// (sqrt(pi)/2) * exp(x^2) * erfc(x) for x >= 0. Direct up to x = 25 (erfc is
// accurate in its tail and exp(625) is far from overflow); beyond, the
// asymptotic series 1/(2x) * sum_n (-1)^n (2n-1)!! / (2x^2)^n, whose sixth
// term at x = 25 is below 1e-15 relative.
OPTIVOL_HD inline double half_sqrt_pi_erfcx(double x) {
  if (x < 25.0) return 0.88622692545275801 * std::exp(x * x) * std::erfc(x);
  const double q = 1.0 / (2.0 * x * x);
  double term = 1.0, sum = 1.0;
  for (int n = 1; n <= 6; ++n) {
    term *= -double(2 * n - 1) * q;
    sum += term;
  }
  return sum / (2.0 * x);
}

// Dawson's integral F(x) for x >= 0, to about 1e-15 relative.
//  - x < 0.2: Maclaurin series, F = sum_n (-2)^n x^(2n+1) / (2n+1)!!.
//  - x > 50: asymptotic series 1/(2x) * sum_n (2n-1)!! / (2x^2)^n.
//  - otherwise Rybicki's sampling formula, F(x) = lim_{h->0} pi^(-1/2)
//    sum_{n odd} exp(-(x - n h)^2) / n, with the sum centred on the even n0
//    nearest x/h. Its error is of order exp(-(pi / 2h)^2): 1e-17 at h = 1/4;
//    terms with |n - n0| h > 6.6 are below 1e-19 and dropped.
OPTIVOL_HD inline double dawson(double x) {
  if (x < 0.2) {
    const double x2 = x * x;
    double term = x, sum = x;
    for (int n = 1; n <= 12; ++n) {
      term *= -2.0 * x2 / double(2 * n + 1);
      sum += term;
    }
    return sum;
  }
  if (x > 50.0) {
    const double q = 1.0 / (2.0 * x * x);
    double term = 1.0, sum = 1.0;
    for (int n = 1; n <= 6; ++n) {
      term *= double(2 * n - 1) * q;
      sum += term;
    }
    return sum / (2.0 * x);
  }
  constexpr double h = 0.25;
  constexpr int kTerms = 14;  // odd offsets +-1, +-3, ..., +-27
  const int n0 = 2 * int(std::lround(0.5 * x / h));
  const double xp = x - double(n0) * h;
  // exp(-(xp - k h)^2) = exp(-xp^2) exp(2 xp h k) exp(-(k h)^2) for odd k,
  // each factor by recurrence over k -> k + 2: exp(+-2 xp h k) by powers of
  // exp(4 xp h); g = exp(-(k h)^2) by g *= r, r *= exp(-8 h^2), since
  // (k + 2)^2 - k^2 = 4k + 4 (h^2 = 1/16: g(1) = exp(-1/16), r(1) = exp(-1/2)).
  const double e1 = std::exp(2.0 * xp * h);
  const double e2 = e1 * e1;
  double up = e1, down = 1.0 / e1;  // exp(+-2 xp h k) for k = 1
  double g = 0.93941306281347579, r = 0.60653065971263342;
  double sum = 0.0;
  for (int i = 0; i < kTerms; ++i) {
    const int k = 2 * i + 1;
    sum += g * (up / double(n0 + k) + down / double(n0 - k));
    g *= r;
    r *= 0.60653065971263342;
    up *= e2;
    down /= e2;
  }
  return 0.56418958354775629 * std::exp(-xp * xp) * sum;
}

}  // namespace optivol

// survey §2.4: the Williams–Max closed form for optical properties varying
// linearly along a segment (Williams & Max 1992; stabilised as in Williams,
// Max & Stein 1998). On a segment of length D, with x = s / D in [0, 1],
//   tau(x) D = a + (b - a) x      (a, b: optical depths tau_front D, tau_back D)
//   phi(x)   = a x + (b - a) x^2 / 2,   T = exp(-phi(1)) = exp(-(a + b) / 2)
//   J0 = integral_0^1 exp(-phi),   J1 = integral_0^1 x exp(-phi).
// Then, for the premultiplied source C linear in x,
//   E = D (C_f J0 + (C_b - C_f) J1),
// and for a particle colour c linear in x (source tau c, eq. 2), by parts,
//   E = c_f - c_b T + (c_b - c_f) J0.
// J0 and J1 are evaluated in double precision in three regimes so that none
// loses more than a few digits (the tests sweep a, b over 1e-6 .. 1e3):
//  - thin, max(a, b) <= 1/4: a double power series in a and Delta = b - a,
//    every term bounded (|Delta/2| <= 1/8), truncated at 1e-10;
//  - near-constant, |Delta| < 1e-3: a series in Delta over the moments
//    M_j(a) = integral_0^1 x^j exp(-a x), three terms;
//  - otherwise the completed square, J0 = (2/r) (G(u0) - T G(u1)) with
//    r = sqrt(2 |Delta|), u = a / r, b / r and G = G+ (Delta > 0) or G-
//    (Delta < 0) of math/special.h; both terms are positive with T < 0.89, so
//    the difference keeps all but one digit; J1 = (1 - T - a J0) / Delta from
//    integral_0^1 (a + Delta x) exp(-phi) = 1 - T.
#pragma once

#include <cmath>

#include "optivol/core/hd.h"
#include "optivol/core/vec.h"
#include "optivol/math/exp.h"
#include "optivol/math/special.h"

namespace optivol {

struct LinearMoments {
  double J0 = 1, J1 = 0.5, T = 1;
};

namespace detail {
// 1/j for the recurrences (divisions would dominate the series' cost).
struct Reciprocals {
  double r[64];  // 1/j; r[0] unused
  constexpr Reciprocals() : r() {
    r[0] = 0;
    for (int j = 1; j < 64; ++j) r[j] = 1.0 / double(j);
  }
};
inline constexpr Reciprocals kInv{};

// Thin segments (a, b <= 1/4): the double series
//   J_k = sum_n (-Delta/2)^n / n! sum_i (-a)^i / i! / (2n + i + k + 1),
// from exp(-phi) = exp(-a x) exp(-Delta x^2 / 2) expanded in both factors and
// integrated term by term. |Delta/2| <= 1/8 and a <= 1/4: the tails after
// n = 6 and i = 9 are below 1e-10 and 3e-13 relative (float output needs
// 1e-7). The loops keep one accumulator per n (8 lanes, the last unused) so
// that the additions do not form one serial chain.
constexpr int kThinN = 8, kThinI = 10;
struct ThinTable {
  double t[2][kThinI][kThinN];  // 1 / (2n + i + k + 1)
  constexpr ThinTable() : t() {
    for (int k = 0; k < 2; ++k)
      for (int i = 0; i < kThinI; ++i)
        for (int n = 0; n < kThinN; ++n) t[k][i][n] = 1.0 / double(2 * n + i + k + 1);
  }
};
inline constexpr ThinTable kThin{};

OPTIVOL_HD inline void thin_series(double a, double delta, LinearMoments& m) {
  double qn[kThinN];
  const double q = -0.5 * delta;
  qn[0] = 1.0;
  for (int n = 1; n < kThinN; ++n) qn[n] = n < kThinN - 1 ? qn[n - 1] * q * kInv.r[n] : 0.0;
  double S0[kThinN] = {}, S1[kThinN] = {};
  double ci = 1.0;
  for (int i = 0; i < kThinI; ++i) {
    for (int n = 0; n < kThinN; ++n) {
      S0[n] += ci * kThin.t[0][i][n];
      S1[n] += ci * kThin.t[1][i][n];
    }
    ci *= -a * kInv.r[i + 1];
  }
  // Pairwise reduction over n (its terms fall like 4^-n / n!).
  double r0[kThinN / 2], r1[kThinN / 2];
  for (int n = 0; n < kThinN / 2; ++n) {
    r0[n] = qn[2 * n] * S0[2 * n] + qn[2 * n + 1] * S0[2 * n + 1];
    r1[n] = qn[2 * n] * S1[2 * n] + qn[2 * n + 1] * S1[2 * n + 1];
  }
  m.J0 = (r0[0] + r0[1]) + (r0[2] + r0[3]);
  m.J1 = (r1[0] + r1[1]) + (r1[2] + r1[3]);
}

// Near-constant segments (|Delta| < 1e-3, max(a, b) > 1/2): three terms of
// the series in Delta over the moments M_j(a) = integral_0^1 x^j exp(-a x),
// by downward recurrence M_{j-1} = (a M_j + exp(-a)) / j for a < 1 (stable:
// errors shrink by a/j), started from M_5 = exp(-a) sum_i a^i 5! / (6 + i)!;
// upward M_j = (j M_{j-1} - e^-a) / a from M_0 = (1 - e^-a)/a for a >= 1,
// which amplifies rounding by at most 5!.
OPTIVOL_HD inline void near_constant_series(double a, double delta, LinearMoments& m) {
  constexpr int kTerms = 3, K = 2 * kTerms - 1;
  double M[K + 1];
  const double ea = std::exp(-a);
  if (a < 1.0) {
    double term = kInv.r[K + 1], sum = term;
    for (int i = 1; i <= 16; ++i) {
      term *= a * kInv.r[K + 1 + i];
      sum += term;
    }
    M[K] = ea * sum;
    for (int j = K; j > 0; --j) M[j - 1] = (a * M[j] + ea) * kInv.r[j];
  } else {
    const double ia = 1.0 / a;
    M[0] = -std::expm1(-a) * ia;
    for (int j = 1; j <= K; ++j) M[j] = (double(j) * M[j - 1] - ea) * ia;
  }
  double c = 1.0, J0 = 0.0, J1 = 0.0;
  const double q = -0.5 * delta;
  for (int n = 0; n < kTerms; ++n) {
    J0 += c * M[2 * n];
    J1 += c * M[2 * n + 1];
    c *= q * kInv.r[n + 1];
  }
  m.J0 = J0;
  m.J1 = J1;
}
}  // namespace detail

// a, b >= 0: optical depths tau D at the front and back of the segment.
OPTIVOL_HD inline LinearMoments linear_moments(double a, double b) {
  LinearMoments m;
  const double delta = b - a;
  m.T = std::exp(-0.5 * (a + b));
  if (a <= 0.25 && b <= 0.25) {
    detail::thin_series(a, delta, m);
  } else if (std::fabs(delta) < 1e-3) {
    // |Delta/2|^3 / 3! < 2e-11 relative: three terms.
    detail::near_constant_series(a, delta, m);
  } else {
    const double r = std::sqrt(2.0 * std::fabs(delta));
    const double u0 = a / r, u1 = b / r;
    const double g0 = delta > 0 ? half_sqrt_pi_erfcx(u0) : dawson(u0);
    const double g1 = delta > 0 ? half_sqrt_pi_erfcx(u1) : dawson(u1);
    m.J0 = (2.0 / r) * (g0 - m.T * g1);
    m.J1 = (-std::expm1(-0.5 * (a + b)) - a * m.J0) / delta;
  }
  return m;
}

// Radiance and transmittance of one segment with tau and the colour linear
// along it (end values at the front and back). `premultiplied`: the colour is
// C (source term), else the particle colour c with source tau c.
struct LinearSegmentResult {
  double E[3];
  double T;
};

OPTIVOL_HD inline LinearSegmentResult williams_max(double D, double tau_f, double tau_b, const float* col_f,
                                                   const float* col_b, bool premultiplied) {
  const LinearMoments m = linear_moments(tau_f * D, tau_b * D);
  LinearSegmentResult r;
  r.T = m.T;
  for (int c = 0; c < 3; ++c) {
    const double f = col_f[c], b = col_b[c];
    r.E[c] = premultiplied ? D * (f * m.J0 + (b - f) * m.J1) : f - b * m.T + (b - f) * m.J0;
  }
  return r;
}

// Thin segments in float (the mesh walk's common case: many short segments
// per ray), for a = tau_f D and b = tau_b D both <= kThinFloat = 1/8; false
// (nothing written) otherwise, for williams_max. The same double series as
// thin_series, truncated for float: n < 5 (|Delta/2| <= 1/16: the tail is
// below (1/16)^5 / 5! = 8e-9) and i < 6 (a <= 1/8: below (1/8)^6 / 6! =
// 5e-9), 30 terms per moment. 1 - J0 is summed without its leading 1 and
// 1 - T by one_minus_exp_neg, so the particle form E = c_f (1 - J0) +
// c_b (J0 - T), whose terms are O(a), loses nothing to cancellation; T as
// 1 - that (within a float rounding of exp(-h)). Against the double form the error is a few float
// roundings of the largest term (WilliamsMax.ThinFloatFormAgainstDouble).
constexpr float kThinFloat = 0.125f;
namespace detail {
constexpr int kThinFN = 5, kThinFI = 6;
struct ThinFloatTable {
  float t[2][kThinFI][kThinFN];  // 1 / (2n + i + k + 1)
  float inv[kThinFI + 1];        // 1 / j
  constexpr ThinFloatTable() : t(), inv() {
    for (int k = 0; k < 2; ++k)
      for (int i = 0; i < kThinFI; ++i)
        for (int n = 0; n < kThinFN; ++n) t[k][i][n] = float(1.0 / double(2 * n + i + k + 1));
    inv[0] = 0;
    for (int j = 1; j <= kThinFI; ++j) inv[j] = float(1.0 / double(j));
  }
};
inline constexpr ThinFloatTable kThinF{};
}  // namespace detail

// The thin float form's moments for a, b <= kThinFloat, on one float or on
// lanes of pieces (Lanes<F>; the batched mesh walk, render/mesh_estimators.h):
// om0 = 1 - J0, J1, om_t = 1 - T. The same operations in the same order for
// every F, so a lane equals the scalar result bit for bit.
template <class F>
OPTIVOL_HD OPTIVOL_INLINE void thin_float_moments(F a, F b, F& om0, F& J1, F& om_t) {
  using L = Lanes<F>;
  using detail::kThinF;
  using detail::kThinFI;
  using detail::kThinFN;
  // S_k[n] = sum_i (-a)^i / i! / (2n + i + k + 1); S0[0] without its i = 0 term (1).
  F S0[kThinFN], S1[kThinFN];
  for (int n = 0; n < kThinFN; ++n) {
    S0[n] = L::splat(n == 0 ? 0.0f : kThinF.t[0][0][n]);
    S1[n] = L::splat(kThinF.t[1][0][n]);
  }
  F ci = L::splat(1.0f);
  for (int i = 1; i < kThinFI; ++i) {
    ci = ci * (-a * L::splat(kThinF.inv[i]));
    for (int n = 0; n < kThinFN; ++n) {
      S0[n] = S0[n] + ci * L::splat(kThinF.t[0][i][n]);
      S1[n] = S1[n] + ci * L::splat(kThinF.t[1][i][n]);
    }
  }
  const F q = L::splat(-0.5f) * (b - a);
  F qn = L::splat(1.0f), m0 = S0[0], j1 = S1[0];  // m0 = J0 - 1 until negated
  for (int n = 1; n < kThinFN; ++n) {
    qn = qn * (q * L::splat(kThinF.inv[n]));
    m0 = m0 + qn * S0[n];
    j1 = j1 + qn * S1[n];
  }
  om0 = -m0;  // 1 - J0
  J1 = j1;
  // 1 - T by its series (h <= 1/8 < 1/4: one_minus_exp_neg's own branch),
  // and T from it: |T - exp(-h)| is the series' 4.2e-11 relative to h.
  om_t = one_minus_exp_series(L::splat(0.5f) * (a + b));
}

OPTIVOL_HD OPTIVOL_INLINE bool williams_max_thin(float D, float tau_f, float tau_b, Vec3 col_f, Vec3 col_b,
                                                 bool premultiplied, Vec3& E, float& T) {
  const float a = tau_f * D, b = tau_b * D;
  if (!(a <= kThinFloat && b <= kThinFloat)) return false;
  float om0, J1, om_t;
  thin_float_moments(a, b, om0, J1, om_t);
  T = 1.0f - om_t;
  // (Whole vectors, not channels through arrays: the stores and the
  // narrower loads of an array stall store forwarding.)
  if (premultiplied)
    E = (col_f * (1.0f - om0) + (col_b - col_f) * J1) * D;
  else
    E = col_f * om0 + col_b * (om_t - om0);
  return true;
}

}  // namespace optivol

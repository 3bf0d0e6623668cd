// Gauss–Legendre quadrature on [0, 1] (the mesh schemes' gauss rule,
// integrate/mesh_schemes.h).
#pragma once

#include <cmath>

namespace optivol {

// Gauss–Legendre nodes and weights on [0, 1] by Newton's iteration on P_n
// (to double precision in a few steps from the Chebyshev-like start).
// P_n(z) and P_{n-1}(z) by the three-term recurrence.
inline void legendre(int n, double z, double& pn, double& pn1) {
  double p0 = 1, p1 = z;
  for (int k = 2; k <= n; ++k) {
    const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
    p0 = p1;
    p1 = p2;
  }
  pn = p1;
  pn1 = p0;
}

// n <= 16 nodes x and weights w; a (row stride 16) as below.
inline void gauss_legendre(int n, double* x, double* w, double* a) {
  for (int i = 0; i < n; ++i) {
    double z = std::cos(3.14159265358979323846 * (i + 0.75) / (n + 0.5)), p, q;
    for (int it = 0; it < 100; ++it) {
      legendre(n, z, p, q);
      const double dz = p / (n * (z * p - q) / (z * z - 1));
      z -= dz;
      if (std::fabs(dz) < 1e-16) break;
    }
    legendre(n, z, p, q);
    const double dp = n * (z * p - q) / (z * z - 1);
    x[i] = 0.5 * (1 - z);
    w[i] = 1.0 / ((1 - z * z) * dp * dp);  // 2 / ((1 - z^2) P'^2), halved for [0, 1]
  }
  // a[i][j] = int_0^{x_i} l_j(s) ds, l_j the Lagrange basis on the nodes (a
  // polynomial of degree n - 1: the same rule on [0, x_i] is exact).
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double sum = 0;
      for (int k = 0; k < n; ++k) {
        const double s = x[i] * x[k];
        double l = 1;
        for (int q = 0; q < n; ++q)
          if (q != j) l *= (s - x[q]) / (x[j] - x[q]);
        sum += w[k] * l;
      }
      a[i * 16 + j] = x[i] * sum;
    }
}

}  // namespace optivol

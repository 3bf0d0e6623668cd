// An independent plane-parallel radiative-transfer solver, written for the
// slab test of the path tracer (issue 12): adding-doubling (van de Hulst,
// "Multiple Light Scattering", 1980, ch. 5; Prahl, "The adding-doubling
// method", 1995) for a homogeneous slab of optical thickness tau, single-
// scattering albedo a and a Henyey-Greenstein phase function, lit by a
// collimated beam at normal incidence (irradiance 1 on the slab), with no
// reflecting boundaries. At normal incidence the radiance is azimuthally
// symmetric, so only the azimuth-averaged (m = 0) redistribution is needed.
//
// It shares no code with optivol. Checked in tests/render/slab_test.cpp
// against van de Hulst's published fluxes and Chandrasekhar's H function
// (computed here by its own integral equation, itself checked against his
// published H(1)).
//
// Conventions. Directions are cosines mu in (0, 1] on each hemisphere, at
// Gauss-Legendre nodes (weights w) plus any view cosines as nodes of weight 0
// (they take part in nothing but their own rows). Operators act on radiance
// vectors: R maps the radiance incident on one face to the diffuse radiance
// reflected from it, T to the diffuse plus direct radiance leaving the other
// face: L_out(i) = sum_j R(i, j) L_in(j). For the beam: r0(i), t0(i) are the
// reflected and diffusely transmitted radiance per unit irradiance, e0 the
// beam's own transmittance.
#pragma once

#include <cmath>
#include <stdexcept>
#include <vector>

namespace optivol::test::slab {

constexpr double kPi = 3.14159265358979323846;

using Matrix = std::vector<double>;  // row-major n x n

// Gauss-Legendre nodes and weights on [0, 1] (Newton on P_n).
inline void gauss_legendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.assign(size_t(n), 0);
  w.assign(size_t(n), 0);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::fabs(dz) < 1e-15) break;
    }
    x[size_t(i)] = 0.5 * (1 - z);
    w[size_t(i)] = 1.0 / ((1 - z * z) * dp * dp);  // 2 / ((1 - z^2) P_n'^2) on [-1, 1], halved
  }
}

// HG phase function, normalised over the sphere.
inline double hg(double g, double c) { return (1 - g * g) / (4 * kPi * std::pow(1 + g * g - 2 * g * c, 1.5)); }

// The azimuthal integral int_0^{2 pi} p(s mu_i mu_j + sin_i sin_j cos phi) dphi,
// s = +1 between two directions of the same hemisphere (transmission), -1
// between opposite ones (reflection). For HG in closed form:
// int_0^{2 pi} (A - B cos phi)^{-3/2} dphi = 4 E(k) / ((A - B) sqrt(A + B)),
// k^2 = 2B / (A + B), E the complete elliptic integral of the second kind.
inline double hg_azimuthal(double g, double mi, double mj, double s) {
  const double si = std::sqrt(std::fmax(0.0, 1 - mi * mi)), sj = std::sqrt(std::fmax(0.0, 1 - mj * mj));
  const double A = 1 + g * g - 2 * g * s * mi * mj, B = 2 * std::fabs(g) * si * sj;
  if (B < 1e-14) return 2 * kPi * (1 - g * g) / (4 * kPi * std::pow(A, 1.5));
  const double k = std::sqrt(2 * B / (A + B));
  return (1 - g * g) / (4 * kPi) * 4 * std::comp_ellint_2(k) / ((A - B) * std::sqrt(A + B));
}

// X = A^-1 B for n x n A (Gaussian elimination with partial pivoting), B n x m.
inline Matrix solve(Matrix A, Matrix B, int n, int m) {
  for (int c = 0; c < n; ++c) {
    int p = c;
    for (int r = c + 1; r < n; ++r)
      if (std::fabs(A[size_t(r * n + c)]) > std::fabs(A[size_t(p * n + c)])) p = r;
    if (std::fabs(A[size_t(p * n + c)]) < 1e-300) throw std::runtime_error("singular adding-doubling system");
    if (p != c) {
      for (int k = 0; k < n; ++k) std::swap(A[size_t(c * n + k)], A[size_t(p * n + k)]);
      for (int k = 0; k < m; ++k) std::swap(B[size_t(c * m + k)], B[size_t(p * m + k)]);
    }
    for (int r = 0; r < n; ++r) {
      if (r == c) continue;
      const double f = A[size_t(r * n + c)] / A[size_t(c * n + c)];
      if (f == 0) continue;
      for (int k = c; k < n; ++k) A[size_t(r * n + k)] -= f * A[size_t(c * n + k)];
      for (int k = 0; k < m; ++k) B[size_t(r * m + k)] -= f * B[size_t(c * m + k)];
    }
  }
  for (int r = 0; r < n; ++r)
    for (int k = 0; k < m; ++k) B[size_t(r * m + k)] /= A[size_t(r * n + r)];
  return B;
}

inline Matrix mul(const Matrix& a, const Matrix& b, int n, int m = -1) {
  if (m < 0) m = n;  // a: n x n, b: n x m
  Matrix c(size_t(n) * size_t(m), 0.0);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k) {
      const double x = a[size_t(i * n + k)];
      if (x == 0) continue;
      for (int j = 0; j < m; ++j) c[size_t(i * m + j)] += x * b[size_t(k * m + j)];
    }
  return c;
}

struct Result {
  std::vector<double> mu, w;      // the nodes (view nodes last, weight 0)
  std::vector<double> r0, t0;     // reflected and diffusely transmitted radiance per unit irradiance
  double e0 = 0;                  // the beam's transmittance e^-tau
  double flux_r = 0, flux_t = 0;  // reflected and transmitted flux (t with the beam), per unit irradiance
  int view_begin = 0;             // index of the first view node
};

// n quadrature nodes per hemisphere; view: cosines at which r0, t0 are wanted.
inline Result solve_slab(double a, double g, double tau, int n, const std::vector<double>& view) {
  Result res;
  gauss_legendre(n, res.mu, res.w);
  res.view_begin = n;
  for (double v : view) {
    res.mu.push_back(v);
    res.w.push_back(0);
  }
  const int N = int(res.mu.size());
  const std::vector<double>& mu = res.mu;
  const std::vector<double>& w = res.w;
  // The thinnest layer: tau / 2^k <= 1e-6, initialised by single scattering
  // (exact for one scattering in the layer; the missing double scattering is
  // O(d^2) per layer, O(d) after doubling: 1e-6 relative).
  int k = 0;
  double d = tau;
  while (d > 1e-6) {
    d *= 0.5;
    ++k;
  }
  // Layer operators for thickness d: R(i, j) = a w_j P_r(i, j) X_ij / mu_i,
  // X = int_0^d e^{-t (1/mu_i + 1/mu_j)} dt; T likewise with the path through
  // the layer, plus the direct e^{-d / mu_i} on the diagonal.
  Matrix R(size_t(N) * N), T(size_t(N) * N);
  std::vector<double> r0(static_cast<size_t>(N)), t0(static_cast<size_t>(N));
  auto x_refl = [&](double ai, double aj) { return -std::expm1(-d * (ai + aj)) / (ai + aj); };
  auto y_trans = [&](double ai, double aj) {
    if (std::fabs(ai - aj) < 1e-9 * (ai + aj)) return d * std::exp(-d * 0.5 * (ai + aj));
    return (std::exp(-d * ai) - std::exp(-d * aj)) / (aj - ai);
  };
  for (int i = 0; i < N; ++i) {
    const double ai = 1 / mu[size_t(i)];
    for (int j = 0; j < N; ++j) {
      const double aj = 1 / mu[size_t(j)];
      R[size_t(i * N + j)] = a * w[size_t(j)] * hg_azimuthal(g, mu[size_t(i)], mu[size_t(j)], -1) * x_refl(ai, aj) * ai;
      T[size_t(i * N + j)] = a * w[size_t(j)] * hg_azimuthal(g, mu[size_t(i)], mu[size_t(j)], 1) * y_trans(ai, aj) * ai;
    }
    T[size_t(i * N + i)] += std::exp(-d * ai);
    // The beam (mu_0 = 1, a_0 = 1): scattering angle cos = -mu_i reflected, +mu_i transmitted.
    r0[size_t(i)] = a * hg(g, -mu[size_t(i)]) * x_refl(ai, 1.0) * ai;
    t0[size_t(i)] = a * hg(g, mu[size_t(i)]) * y_trans(ai, 1.0) * ai;
  }
  double e0 = std::exp(-d);
  // Doubling two equal layers, top and bottom (a homogeneous layer is the same
  // seen from either face). Between them, D going down and U going up:
  //   D = t0 + R U,  U = e0 r0 + R D  =>  (I - R R) D = t0 + e0 R r0,
  //   r0' = r0 + T U,  t0' = T D + e0 t0,  e0' = e0^2,
  //   R' = R + T (I - R R)^-1 R T,  T' = T (I - R R)^-1 T.
  for (int s = 0; s < k; ++s) {
    Matrix A = mul(R, R, N);
    for (int i = 0; i < N * N; ++i) A[size_t(i)] = (i % (N + 1) == 0 ? 1.0 : 0.0) - A[size_t(i)];
    // Right-hand sides: R T, T and the beam's t0 + e0 R r0, solved together.
    const Matrix RT = mul(R, T, N);
    const std::vector<double> Rr0 = mul(R, r0, N, 1);
    Matrix rhs(size_t(N) * size_t(2 * N + 1));
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < N; ++j) {
        rhs[size_t(i * (2 * N + 1) + j)] = RT[size_t(i * N + j)];
        rhs[size_t(i * (2 * N + 1) + N + j)] = T[size_t(i * N + j)];
      }
      rhs[size_t(i * (2 * N + 1) + 2 * N)] = t0[size_t(i)] + e0 * Rr0[size_t(i)];
    }
    const Matrix X = solve(A, rhs, N, 2 * N + 1);
    Matrix MRT(size_t(N) * N), MT(size_t(N) * N);
    std::vector<double> D(static_cast<size_t>(N));
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < N; ++j) {
        MRT[size_t(i * N + j)] = X[size_t(i * (2 * N + 1) + j)];
        MT[size_t(i * N + j)] = X[size_t(i * (2 * N + 1) + N + j)];
      }
      D[size_t(i)] = X[size_t(i * (2 * N + 1) + 2 * N)];
    }
    const std::vector<double> RD = mul(R, D, N, 1);
    std::vector<double> U(static_cast<size_t>(N));
    for (int i = 0; i < N; ++i) U[size_t(i)] = e0 * r0[size_t(i)] + RD[size_t(i)];
    const std::vector<double> TU = mul(T, U, N, 1), TD = mul(T, D, N, 1);
    const Matrix TMRT = mul(T, MRT, N), TMT = mul(T, MT, N);
    for (int i = 0; i < N; ++i) {
      r0[size_t(i)] += TU[size_t(i)];
      t0[size_t(i)] = TD[size_t(i)] + e0 * t0[size_t(i)];
    }
    for (int i = 0; i < N * N; ++i) {
      R[size_t(i)] += TMRT[size_t(i)];
      T[size_t(i)] = TMT[size_t(i)];
    }
    e0 *= e0;
  }
  res.r0 = r0;
  res.t0 = t0;
  res.e0 = e0;
  // Fluxes: the radiance times mu over the hemisphere, 2 pi sum_i w_i mu_i L_i.
  res.flux_t = e0;
  for (int i = 0; i < N; ++i) {
    res.flux_r += 2 * kPi * w[size_t(i)] * mu[size_t(i)] * r0[size_t(i)];
    res.flux_t += 2 * kPi * w[size_t(i)] * mu[size_t(i)] * t0[size_t(i)];
  }
  return res;
}

// Chandrasekhar's H function for isotropic scattering of albedo a, at the
// cosines mu, from its integral equation (Chandrasekhar 1960, ch. V)
//   1 / H(mu) = sqrt(1 - a) + (a / 2) int_0^1 mu' H(mu') / (mu + mu') dmu'
// (the form that converges at a = 1 too), iterated on n Gauss nodes, and
// evaluated at mu by the same equation.
inline std::vector<double> chandrasekhar_h(double a, const std::vector<double>& mu, int n) {
  std::vector<double> x, w;
  gauss_legendre(n, x, w);
  std::vector<double> H(size_t(n), 1.0);
  for (int it = 0; it < 2000; ++it) {
    double change = 0;
    for (int i = 0; i < n; ++i) {
      double s = 0;
      for (int j = 0; j < n; ++j) s += w[size_t(j)] * x[size_t(j)] * H[size_t(j)] / (x[size_t(i)] + x[size_t(j)]);
      const double h = 1 / (std::sqrt(1 - a) + 0.5 * a * s);
      change = std::fmax(change, std::fabs(h - H[size_t(i)]));
      H[size_t(i)] = h;
    }
    if (change < 1e-13) break;
  }
  std::vector<double> out;
  for (double m : mu) {
    double s = 0;
    for (int j = 0; j < n; ++j) s += w[size_t(j)] * x[size_t(j)] * H[size_t(j)] / (m + x[size_t(j)]);
    out.push_back(1 / (std::sqrt(1 - a) + 0.5 * a * s));
  }
  return out;
}

}  // namespace optivol::test::slab

// Tabulated BRDFs and BTDFs (survey §3.2): n directions sampled on the
// hemisphere above the surface, for the incident and the outgoing light, and
// an n x n matrix of RGB values f(l_a, v_b) in 1/sr; a lookup interpolates
// between the nearest samples. The n = n_theta x n_phi directions are the
// cell centres theta_k = (k + 1/2) (pi/2) / n_theta and phi_m = 2 pi m / n_phi,
// and the lookup is bilinear in (theta, phi) for both directions (periodic in
// phi, clamped in theta). A volume's gradient gives the normal but no tangent,
// so the tables are isotropic: both directions are turned about the normal
// until l lies at phi = 0, where it meets a sample column exactly.
//
// A BTDF (transmission; Hanrahan & Krueger's two-sided use) is the same table
// for light arriving from behind the surface: its incident direction is
// mirrored through the tangent plane for the lookup.
//
// Sources: any of the analytic models of brdf.h; Hanrahan & Krueger's single
// scattering from a layer of optical thickness tau_d, albedo omega and
// Henyey–Greenstein phase (reflection and transmission, each reciprocal):
//   f_r = omega p(-l.v) (1 - exp(-tau_d (1/mu_l + 1/mu_v))) / (mu_l + mu_v),
//   f_t = omega p(-l.v) (exp(-tau_d/mu_v) - exp(-tau_d/mu_l)) / (mu_v - mu_l),
// mu = |cos| to the normal (f_t -> omega p tau_d exp(-tau_d/mu) / mu^2 at
// mu_l = mu_v); Lambertian transmission k_t / pi; and a measured isotropic
// BRDF in the MERL binary format (Matusik et al. 2003).
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "optivol/core/vec.h"

namespace optivol {

struct BrdfTableView {
  const float* data = nullptr;  // n x n RGB, row = incident sample
  int32_t n_theta = 0, n_phi = 0;

  // Sample cells a, b and weight w of b for a theta coordinate x (in units of
  // samples from the first centre), clamped at the ends.
  OPTIVOL_HD OPTIVOL_INLINE void theta_cell(float x, int& a, int& b, float& w) const {
    if (!(x > 0.0f)) {
      a = b = 0;
      w = 0.0f;
      return;
    }
    a = int(x);
    if (a >= n_theta - 1) {
      a = b = n_theta - 1;
      w = 0.0f;
      return;
    }
    b = a + 1;
    w = x - float(a);
  }

  // f for unit local directions (z = normal), both with z >= 0.
  OPTIVOL_HD inline Rgb lookup(Vec3 l, Vec3 v) const {
    constexpr float half_pi = 1.57079632679f, two_pi = 6.28318530718f;
    const float tl = std::acos(l.z < 1.0f ? l.z : 1.0f), tv = std::acos(v.z < 1.0f ? v.z : 1.0f);
    // Turn both about z until l is at phi = 0.
    float dphi = std::atan2(v.y, v.x) - std::atan2(l.y, l.x);
    dphi = dphi < 0.0f ? dphi + two_pi : dphi;
    int la, lb, va, vb;
    float lw, vw;
    theta_cell(tl / half_pi * float(n_theta) - 0.5f, la, lb, lw);
    theta_cell(tv / half_pi * float(n_theta) - 0.5f, va, vb, vw);
    const float x = dphi / two_pi * float(n_phi);
    int pa = int(x);
    const float pw = x - float(pa);
    pa = pa % n_phi;
    const int pb = (pa + 1) % n_phi;
    const size_t n = size_t(n_theta) * size_t(n_phi);
    auto at = [&](int ti, int tvi, int pv) {
      const float* p = data + (size_t(ti) * size_t(n_phi) * n + size_t(tvi) * size_t(n_phi) + size_t(pv)) * 3;
      return Rgb(p[0], p[1], p[2]);
    };
    auto row = [&](int ti) {
      const Rgb a = at(ti, va, pa) * (1.0f - pw) + at(ti, va, pb) * pw;
      const Rgb b = at(ti, vb, pa) * (1.0f - pw) + at(ti, vb, pb) * pw;
      return a * (1.0f - vw) + b * vw;
    };
    return row(la) * (1.0f - lw) + row(lb) * lw;
  }
};

// The local frame of a normal n (Duff et al.'s branchless orthonormal
// basis): world -> local coordinates with z along n.
OPTIVOL_HD inline Vec3 to_local(Vec3 n, Vec3 w) {
  const float s = n.z >= 0.0f ? 1.0f : -1.0f;
  const float a = -1.0f / (s + n.z), b = n.x * n.y * a;
  const Vec3 t(1.0f + s * n.x * n.x * a, s * b, -s * n.x), u(b, s + n.y * n.y * a, -n.y);
  return Vec3(dot(w, t), dot(w, u), dot(w, n));
}

// Host owner: the n x n matrix.
class BrdfTable {
 public:
  BrdfTable() = default;
  // Samples f(l, v) (local unit directions, z up) at every pair of the
  // n_theta x n_phi directions; f may return negative for invalid (stored 0).
  BrdfTable(int n_theta, int n_phi, const std::function<Rgb(Vec3, Vec3)>& f);
  BrdfTableView view() const { return {m_data.data(), m_n_theta, m_n_phi}; }
  size_t bytes() const { return m_data.size() * sizeof(float); }
  // Direction of sample k (row-major: theta index * n_phi + phi index).
  Vec3 direction(int k) const;

 private:
  int m_n_theta = 0, m_n_phi = 0;
  std::vector<float> m_data;
};

struct BrdfParams;
// The table of a named source: lambert, phong, blinn-phong, cook-torrance
// (brdf.h, with p), hanrahan-krueger (albedo p.kd, thickness tau_d, HG g) or
// merl:PATH for reflection; lambert (k_t / pi) or hanrahan-krueger for
// transmission. n_theta theta samples, 4 n_theta in phi. Throws naming `where`.
std::shared_ptr<const BrdfTable> tabulate(const std::string& source, bool transmission, const BrdfParams& p, float kt,
                                          float tau_d, float g, int n_theta, const std::string& where);

// Hanrahan–Krueger single scattering (see above), local directions.
float hanrahan_krueger_reflect(Vec3 l, Vec3 v, float omega, float tau_d, float g);
float hanrahan_krueger_transmit(Vec3 l, Vec3 v_below, float omega, float tau_d, float g);

// A measured isotropic BRDF in MERL's binary format: three int32 dims
// (90, 90, 180) for (theta_h, theta_d, phi_d), then 3 x 90 x 90 x 180 doubles
// (R, G and B planes), scaled by (1, 1.15, 1.66) / 1500 to 1/sr. theta_h is
// indexed by sqrt(theta_h / (pi/2)) * 90, theta_d by theta_d / (pi/2) * 90 and
// phi_d (mod pi, by reciprocity) by phi_d / pi * 180; negative entries mark
// unmeasured angles (read as 0). Throws optivol::Error naming the file.
class MerlBrdf {
 public:
  explicit MerlBrdf(const std::string& path);
  // f(l, v) for local unit directions (nearest sample, as MERL's own code).
  Rgb operator()(Vec3 l, Vec3 v) const;

 private:
  std::vector<double> m_data;
};

}  // namespace optivol

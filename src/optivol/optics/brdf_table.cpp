#include "optivol/optics/brdf_table.h"

#include <cstring>

#include "optivol/error.h"
#include "optivol/optics/brdf.h"
#include "optivol/optics/phase.h"
#include "optivol/util/mapped_file.h"

namespace optivol {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

BrdfTable::BrdfTable(int n_theta, int n_phi, const std::function<Rgb(Vec3, Vec3)>& f)
    : m_n_theta(n_theta), m_n_phi(n_phi) {
  if (n_theta < 2 || n_theta > 64 || n_phi < 4 || n_phi > 256)
    fail("brdf_samples", "a BRDF table needs 2-64 theta and 4-256 phi samples");
  const int n = n_theta * n_phi;
  m_data.resize(size_t(n) * size_t(n) * 3);
  for (int a = 0; a < n; ++a) {
    const Vec3 l = direction(a);
    for (int b = 0; b < n; ++b) {
      const Rgb r = f(l, direction(b));
      float* p = &m_data[(size_t(a) * size_t(n) + size_t(b)) * 3];
      p[0] = r.x > 0 ? r.x : 0.0f;
      p[1] = r.y > 0 ? r.y : 0.0f;
      p[2] = r.z > 0 ? r.z : 0.0f;
    }
  }
}

Vec3 BrdfTable::direction(int k) const {
  const int ti = k / m_n_phi, pi = k % m_n_phi;
  const double th = (ti + 0.5) * (kPi / 2) / m_n_theta, ph = 2 * kPi * pi / m_n_phi;
  return Vec3(float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)), float(std::cos(th)));
}

float hanrahan_krueger_reflect(Vec3 l, Vec3 v, float omega, float tau_d, float g) {
  const double ml = std::fabs(l.z), mv = std::fabs(v.z);
  if (!(ml > 0 && mv > 0)) return 0;
  const double p = phase(PhaseFunction::HenyeyGreenstein, g, -dot(l, v));
  return float(omega * p * (1 - std::exp(-tau_d * (1 / ml + 1 / mv))) / (ml + mv));
}

float hanrahan_krueger_transmit(Vec3 l, Vec3 v, float omega, float tau_d, float g) {
  const double ml = std::fabs(l.z), mv = std::fabs(v.z);
  if (!(ml > 0 && mv > 0)) return 0;
  const double p = phase(PhaseFunction::HenyeyGreenstein, g, -dot(l, v));
  const double d = mv - ml;
  // (e^{-tau/mv} - e^{-tau/ml}) / (mv - ml), with its limit at ml = mv.
  double q;
  if (std::fabs(d) < 1e-6 * ml)
    q = tau_d * std::exp(-tau_d / ml) / (ml * ml);
  else
    q = (std::exp(-tau_d / mv) - std::exp(-tau_d / ml)) / d;
  return float(omega * p * q);
}

namespace {
constexpr int kThetaH = 90, kThetaD = 90, kPhiD = 180;
constexpr size_t kMerlCount = size_t(kThetaH) * kThetaD * kPhiD;
}  // namespace

MerlBrdf::MerlBrdf(const std::string& path) {
  const MappedFile file(path);
  int32_t dims[3] = {0, 0, 0};
  if (file.size() < sizeof dims) fail(path, "truncated MERL BRDF: no header");
  std::memcpy(dims, file.data(), sizeof dims);
  if (dims[0] != kThetaH || dims[1] != kThetaD || dims[2] != kPhiD)
    fail(path, "not a MERL isotropic BRDF: dimensions " + std::to_string(dims[0]) + " x " + std::to_string(dims[1]) +
                   " x " + std::to_string(dims[2]) + ", expected 90 x 90 x 180");
  m_data.resize(3 * kMerlCount);
  const size_t want = m_data.size() * sizeof(double), have = file.size() - sizeof dims;
  if (have < want)
    fail(path, "truncated MERL BRDF: " + std::to_string(have) + " of " + std::to_string(want) + " data bytes");
  if (have > want) fail(path, "MERL BRDF has trailing bytes after its 3 x 90 x 90 x 180 doubles");
  std::memcpy(m_data.data(), file.data() + sizeof dims, want);
  for (double& x : m_data)
    if (!std::isfinite(x)) fail(path, "MERL BRDF has non-finite entries");
}

Rgb MerlBrdf::operator()(Vec3 l, Vec3 v) const {
  // Rusinkiewicz's half/difference angles.
  Vec3 h = l + v;
  const float hl = length(h);
  if (!(hl > 0)) return Rgb(0);
  h = h / hl;
  const double th = std::acos(std::fmin(1.0f, std::fmax(-1.0f, h.z))), ph = std::atan2(h.y, h.x);
  // d = rotate l by -phi_h about z, then by -theta_h about y.
  const double cz = std::cos(-ph), sz = std::sin(-ph);
  const double x1 = l.x * cz - l.y * sz, y1 = l.x * sz + l.y * cz, z1 = l.z;
  const double cy = std::cos(-th), sy = std::sin(-th);
  const double x2 = x1 * cy + z1 * sy, y2 = y1, z2 = -x1 * sy + z1 * cy;
  const double td = std::acos(std::fmin(1.0, std::fmax(-1.0, z2)));
  double pd = std::atan2(y2, x2);
  if (pd < 0) pd += kPi;
  auto clampi = [](int i, int n) { return i < 0 ? 0 : (i >= n ? n - 1 : i); };
  const int ih = th <= 0 ? 0 : clampi(int(std::sqrt(th / (kPi / 2)) * kThetaH), kThetaH);
  const int id = clampi(int(td / (kPi / 2) * kThetaD), kThetaD);
  const int ip = clampi(int(pd / kPi * kPhiD), kPhiD);
  const size_t i = size_t(ip) + size_t(kPhiD) * (size_t(id) + size_t(kThetaD) * size_t(ih));
  const double s[3] = {1.0 / 1500, 1.15 / 1500, 1.66 / 1500};
  Rgb r;
  for (int c = 0; c < 3; ++c) {
    const double x = m_data[i + size_t(c) * kMerlCount] * s[c];
    r[c] = x > 0 ? float(x) : 0.0f;
  }
  return r;
}

std::shared_ptr<const BrdfTable> tabulate(const std::string& source, bool transmission, const BrdfParams& p, float kt,
                                          float tau_d, float g, int n_theta, const std::string& where) {
  const int n_phi = 4 * n_theta;
  if (n_theta < 2 || n_theta > 16) fail("brdf_samples", "must be in [2, 16] (theta samples; 4x as many in phi)");
  if (!(tau_d > 0 && tau_d < 1e6f)) fail("layer_tau", "the layer's optical thickness must be in (0, 1e6)");
  if (!(kt >= 0 && kt <= 1)) fail("kt", "must be in [0, 1]");
  const Vec3 n(0, 0, 1);
  std::function<Rgb(Vec3, Vec3)> f;
  if (transmission) {
    // Entries for l mirrored to the front: the light is at (l.x, l.y, -l.z).
    if (source == "lambert")
      f = [kt](Vec3, Vec3) { return Rgb(float(kt / kPi)); };
    else if (source == "hanrahan-krueger")
      f = [&](Vec3 l, Vec3 v) { return Rgb(hanrahan_krueger_transmit(Vec3(l.x, l.y, -l.z), v, p.kd, tau_d, g)); };
    else
      fail(where, "unknown BTDF '" + source + "' (expected none, lambert, hanrahan-krueger)");
  } else if (source.rfind("merl:", 0) == 0) {
    auto m = std::make_shared<MerlBrdf>(source.substr(5));
    f = [m](Vec3 l, Vec3 v) { return (*m)(l, v); };
  } else if (source == "hanrahan-krueger") {
    f = [&](Vec3 l, Vec3 v) { return Rgb(hanrahan_krueger_reflect(l, v, p.kd, tau_d, g)); };
  } else {
    ShadingModel m = ShadingModel::None;
    if (source == "lambert") m = ShadingModel::Lambert;
    if (source == "phong") m = ShadingModel::Phong;
    if (source == "blinn-phong") m = ShadingModel::BlinnPhong;
    if (source == "cook-torrance") m = ShadingModel::CookTorrance;
    if (m == ShadingModel::None)
      fail(where, "unknown BRDF '" + source +
                      "' (expected lambert, phong, blinn-phong, cook-torrance, hanrahan-krueger, merl:PATH)");
    f = [m, &p, n](Vec3 l, Vec3 v) { return Rgb(brdf(m, p, n, l, v)); };
  }
  return std::make_shared<const BrdfTable>(n_theta, n_phi, f);
}

}  // namespace optivol

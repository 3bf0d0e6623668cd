#include "optivol/light/environment.h"

#include "optivol/error.h"
#include "optivol/image.h"
#include "optivol/io/formats.h"
#include "optivol/light/env_map.h"

namespace optivol {

namespace {
constexpr double kPi = 3.14159265358979323846;

Vec3 texel_dir(int x, int y, int w, int h) {
  const double th = (y + 0.5) * kPi / h, ph = (x + 0.5) * 2 * kPi / w;
  return Vec3(float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)), float(std::cos(th)));
}
}  // namespace

Environment::Environment(const std::string& path, float shininess, PhaseFunction phase, float g, bool use_phase) {
  int w = 0, h = 0;
  const std::vector<float> rgb = read_latlong(path, w, h);
  prefilter(w, h, rgb, shininess, phase, g, use_phase);
}

Environment::Environment(int w, int h, std::vector<float> rgb, float shininess, PhaseFunction phase, float g,
                         bool use_phase) {
  prefilter(w, h, rgb, shininess, phase, g, use_phase);
}

void Environment::prefilter(int w, int h, const std::vector<float>& rgb, float shininess, PhaseFunction phase, float g,
                            bool use_phase) {
  m_radiance = rgb;
  m_rw = w;
  m_rh = h;
  // Resample to 128 x 64 (bilinear), with each texel's solid angle.
  const LatLongView src{rgb.data(), w, h};
  const int rw = 128, rh = 64;
  std::vector<Vec3> dir(size_t(rw) * rh);
  std::vector<Rgb> rad(dir.size());
  std::vector<double> dw(dir.size());
  for (int y = 0; y < rh; ++y)
    for (int x = 0; x < rw; ++x) {
      const size_t i = size_t(y) * rw + size_t(x);
      dir[i] = texel_dir(x, y, rw, rh);
      rad[i] = src(dir[i]);
      // Exact solid angle of the texel: dphi (cos theta0 - cos theta1).
      dw[i] = (2 * kPi / rw) * (std::cos(y * kPi / rh) - std::cos((y + 1) * kPi / rh));
    }
  auto convolve = [&](int ow, int oh, auto weight, std::vector<float>& out) {
    out.assign(size_t(ow) * size_t(oh) * 3, 0.0f);
    for (int y = 0; y < oh; ++y)
      for (int x = 0; x < ow; ++x) {
        const Vec3 d = texel_dir(x, y, ow, oh);
        double acc[3] = {0, 0, 0};
        for (size_t i = 0; i < dir.size(); ++i) {
          const double k = weight(d, dir[i]) * dw[i];
          if (k == 0) continue;
          for (int c = 0; c < 3; ++c) acc[c] += k * rad[i][c];
        }
        for (int c = 0; c < 3; ++c) out[(size_t(y) * size_t(ow) + size_t(x)) * 3 + size_t(c)] = float(acc[c]);
      }
  };
  m_dw = 32;
  m_dh = 16;
  convolve(
      m_dw, m_dh,
      [](Vec3 n, Vec3 w) {
        const double c = dot(n, w);
        return c > 0 ? c / kPi : 0.0;
      },
      m_diffuse);
  m_sw = 64;
  m_sh = 32;
  const double s = shininess;
  convolve(
      m_sw, m_sh,
      [s](Vec3 r, Vec3 w) {
        const double c = dot(r, w);
        return c > 0 ? (s + 1) / (2 * kPi) * std::pow(c, s) : 0.0;
      },
      m_specular);
  median_cut(rw, rh, dir, rad, dw);
  if (use_phase)
    convolve(
        m_dw, m_dh, [phase, g](Vec3 v, Vec3 w) { return double(optivol::phase(phase, g, -dot(w, v))); }, m_phase);
}

void Environment::median_cut(int rw, int rh, const std::vector<Vec3>& dir, const std::vector<Rgb>& rad,
                             const std::vector<double>& dw) {
  std::vector<double> e(dir.size());
  for (size_t i = 0; i < e.size(); ++i) e[i] = (0.2126 * rad[i].x + 0.7152 * rad[i].y + 0.0722 * rad[i].z) * dw[i];
  struct Region {
    int x0, x1, y0, y1;
  };
  std::vector<Region> regions{{0, rw, 0, rh}};
  for (int level = 1; level < kEnvLights; level *= 2) {
    std::vector<Region> next;
    for (const Region& r : regions) {
      // The longer angular side: width at the middle row's sin(theta).
      const double th = (0.5 * (r.y0 + r.y1)) * kPi / rh;
      const double wide = (r.x1 - r.x0) * (2 * kPi / rw) * std::sin(th), tall = (r.y1 - r.y0) * (kPi / rh);
      const bool along_x = (wide >= tall && r.x1 - r.x0 > 1) || r.y1 - r.y0 < 2;
      const int n = along_x ? r.x1 - r.x0 : r.y1 - r.y0;
      if (n < 2) {
        next.push_back(r);
        continue;
      }
      std::vector<double> line(size_t(n), 0.0);
      for (int y = r.y0; y < r.y1; ++y)
        for (int x = r.x0; x < r.x1; ++x) line[size_t(along_x ? x - r.x0 : y - r.y0)] += e[size_t(y) * rw + size_t(x)];
      double total = 0;
      for (double v : line) total += v;
      // The cut k in [1, n - 1] whose left energy is nearest half.
      int k = 1;
      double left = line[0], best = std::fabs(left - 0.5 * total);
      for (int j = 2; j < n; ++j) {
        left += line[size_t(j - 1)];
        if (std::fabs(left - 0.5 * total) < best) best = std::fabs(left - 0.5 * total), k = j;
      }
      if (along_x) {
        next.push_back({r.x0, r.x0 + k, r.y0, r.y1});
        next.push_back({r.x0 + k, r.x1, r.y0, r.y1});
      } else {
        next.push_back({r.x0, r.x1, r.y0, r.y0 + k});
        next.push_back({r.x0, r.x1, r.y0 + k, r.y1});
      }
    }
    regions = std::move(next);
  }
  m_lights.clear();
  for (const Region& r : regions) {
    double c[3] = {0, 0, 0}, E[3] = {0, 0, 0};
    for (int y = r.y0; y < r.y1; ++y)
      for (int x = r.x0; x < r.x1; ++x) {
        const size_t i = size_t(y) * rw + size_t(x);
        const double wgt = (rad[i].x + rad[i].y + rad[i].z) * dw[i];
        for (int a = 0; a < 3; ++a) {
          c[a] += wgt * dir[i][a];
          E[a] += rad[i][a] * dw[i] / kPi;
        }
      }
    const Vec3 d{float(c[0]), float(c[1]), float(c[2])};
    if (!(E[0] + E[1] + E[2] > 0) || !(length(d) > 0)) continue;
    Light l;
    l.kind = LightKind::Directional;
    l.v = -normalize(d);  // the direction the light travels
    l.intensity = Rgb(float(E[0]), float(E[1]), float(E[2]));
    m_lights.push_back(l);
  }
}

EnvironmentView Environment::view(float intensity) const {
  EnvironmentView v;
  v.diffuse = {m_diffuse.data(), m_dw, m_dh};
  v.specular = {m_specular.data(), m_sw, m_sh};
  if (!m_phase.empty()) v.phase = {m_phase.data(), m_dw, m_dh};
  v.radiance = {m_radiance.data(), m_rw, m_rh};
  v.lights = m_lights.data();
  v.nlights = int32_t(m_lights.size());
  v.intensity = intensity;
  return v;
}

}  // namespace optivol

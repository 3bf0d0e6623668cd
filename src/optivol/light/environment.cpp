#include "optivol/light/environment.h"

#include "optivol/error.h"
#include "optivol/image.h"
#include "optivol/io/formats.h"

namespace optivol {

namespace {
constexpr double kPi = 3.14159265358979323846;

Vec3 texel_dir(int x, int y, int w, int h) {
  const double th = (y + 0.5) * kPi / h, ph = (x + 0.5) * 2 * kPi / w;
  return Vec3(float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)), float(std::cos(th)));
}
}  // namespace

Environment::Environment(const std::string& path, float shininess, PhaseFunction phase, float g, bool use_phase) {
  const ImageFormat& fmt = FormatRegistry::instance().image_format_for(path);
  if (!fmt.read) fail(path, "environment maps are linear HDR: read from PFM or EXR, not " + fmt.name);
  const Image img = fmt.read(path);
  if (img.width < 4 || img.height < 2) fail(path, "an environment map needs at least 4 x 2 pixels");
  std::vector<float> rgb(size_t(img.width) * size_t(img.height) * 3);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c) {
        const float v = img.pixel(x, y)[c];
        if (!std::isfinite(v) || v < 0)
          fail(path, "environment radiance must be finite and >= 0 (pixel " + std::to_string(x) + ", " +
                         std::to_string(y) + ")");
        rgb[(size_t(y) * size_t(img.width) + size_t(x)) * 3 + size_t(c)] = v;
      }
  prefilter(img.width, img.height, rgb, shininess, phase, g, use_phase);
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
  if (use_phase)
    convolve(
        m_dw, m_dh, [phase, g](Vec3 v, Vec3 w) { return double(optivol::phase(phase, g, -dot(w, v))); }, m_phase);
}

EnvironmentView Environment::view(float intensity) const {
  EnvironmentView v;
  v.diffuse = {m_diffuse.data(), m_dw, m_dh};
  v.specular = {m_specular.data(), m_sw, m_sh};
  if (!m_phase.empty()) v.phase = {m_phase.data(), m_dw, m_dh};
  v.radiance = {m_radiance.data(), m_rw, m_rh};
  v.intensity = intensity;
  return v;
}

}  // namespace optivol

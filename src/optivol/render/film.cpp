#include "optivol/render/film.h"

#include <cmath>

namespace optivol {

Film::Film(int width, int height)
    : m_w(width),
      m_h(height),
      m_n(size_t(width) * size_t(height), 0),
      m_mean(3 * m_n.size(), 0.0f),
      m_m2(3 * m_n.size(), 0.0f) {}

RgbSpectrum Film::mean(int x, int y) const {
  const size_t i = size_t(y) * size_t(m_w) + size_t(x);
  RgbSpectrum s;
  for (int c = 0; c < 3; ++c) s[c] = m_mean[3 * i + size_t(c)];
  return s;
}

RgbSpectrum Film::variance(int x, int y) const {
  const size_t i = size_t(y) * size_t(m_w) + size_t(x);
  RgbSpectrum s;
  if (m_n[i] < 2) return s;
  for (int c = 0; c < 3; ++c) s[c] = std::fmax(0.0f, m_m2[3 * i + size_t(c)]) / float(m_n[i] - 1);
  return s;
}

double Film::rms_error() const {
  double acc = 0;
  for (size_t i = 0; i < m_n.size(); ++i) {
    if (m_n[i] < 2) continue;
    const double var =
        (std::fmax(0.0f, m_m2[3 * i]) + std::fmax(0.0f, m_m2[3 * i + 1]) + std::fmax(0.0f, m_m2[3 * i + 2])) /
        (3.0 * double(m_n[i] - 1));
    acc += var / double(m_n[i]);
  }
  return m_n.empty() ? 0.0 : std::sqrt(acc / double(m_n.size()));
}

void Film::develop(Image& out, float exposure) const {
  if (out.width != m_w || out.height != m_h) out = Image::uninitialized(m_w, m_h);
  for (size_t i = 0; i < m_n.size(); ++i) {
    float* p = &out.rgba[4 * i];
    for (int c = 0; c < 3; ++c) p[c] = m_mean[3 * i + size_t(c)] * exposure;
    p[3] = 1.0f;
  }
}

void Film::develop_error(Image& out, float exposure) const {
  if (out.width != m_w || out.height != m_h) out = Image::uninitialized(m_w, m_h);
  for (int y = 0; y < m_h; ++y)
    for (int x = 0; x < m_w; ++x) {
      const RgbSpectrum v = variance(x, y);
      const float n = float(count(x, y));
      float* p = out.pixel(x, y);
      for (int c = 0; c < 3; ++c) p[c] = n > 0 ? std::sqrt(v[c] / n) * exposure : 0.0f;
      p[3] = 1.0f;
    }
}

}  // namespace optivol

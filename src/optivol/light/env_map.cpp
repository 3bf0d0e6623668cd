#include "optivol/light/env_map.h"

#include "optivol/error.h"
#include "optivol/image.h"
#include "optivol/io/formats.h"

namespace optivol {

EnvMap::EnvMap(int w, int h, std::vector<float> rgb, float scale, const std::string& source)
    : m_w(w), m_h(h), m_rgb(std::move(rgb)) {
  if (w < 1 || h < 1 || m_rgb.size() != size_t(w) * size_t(h) * 3) fail(source, "environment map size mismatch");
  if (!(scale >= 0) || !std::isfinite(scale)) fail(source, "environment intensity must be finite and >= 0");
  constexpr double pi = 3.14159265358979323846;
  std::vector<double> weight(size_t(w) * size_t(h));
  double total = 0;
  for (int y = 0; y < h; ++y) {
    const double dw = (2 * pi / w) * (std::cos(y * pi / h) - std::cos((y + 1) * pi / h));
    for (int x = 0; x < w; ++x) {
      float* p = &m_rgb[(size_t(y) * size_t(w) + size_t(x)) * 3];
      for (int c = 0; c < 3; ++c) {
        if (!std::isfinite(p[c]) || p[c] < 0)
          fail(source, "environment radiance must be finite and >= 0 (pixel " + std::to_string(x) + ", " +
                           std::to_string(y) + ")");
        p[c] *= scale;
      }
      // Luminance (Rec. 709) times solid angle; the channel sum where the
      // luminance weights would vanish for a saturated primary.
      const double lum = 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
      const double wgt = (lum > 0 ? lum : double(p[0]) + p[1] + p[2]) * dw;
      weight[size_t(y) * size_t(w) + size_t(x)] = wgt;
      total += wgt;
      m_mean += (double(p[0]) + p[1] + p[2]) / 3.0 * dw / (4 * pi);
    }
  }
  m_row_cdf.assign(size_t(h) + 1, 0.0f);
  m_col_cdf.assign(size_t(h) * size_t(w + 1), 0.0f);
  m_texel_pdf.assign(size_t(w) * size_t(h), 0.0f);
  if (!(total > 0)) {
    // A black map: never sampled (the estimators skip black environments).
    m_rgb.assign(m_rgb.size(), 0.0f);
    return;
  }
  double acc = 0;
  for (int y = 0; y < h; ++y) {
    double row = 0;
    for (int x = 0; x < w; ++x) row += weight[size_t(y) * size_t(w) + size_t(x)];
    double racc = 0;
    float* cc = &m_col_cdf[size_t(y) * size_t(w + 1)];
    for (int x = 0; x < w; ++x) {
      racc += weight[size_t(y) * size_t(w) + size_t(x)];
      cc[x + 1] = row > 0 ? float(racc / row) : float(x + 1) / float(w);
    }
    cc[w] = 1.0f;
    acc += row;
    m_row_cdf[size_t(y) + 1] = float(acc / total);
  }
  m_row_cdf[size_t(h)] = 1.0f;
  // The float CDFs define the probabilities actually sampled: the pdf comes
  // from them, so that sampling and pdf agree to the last bit.
  for (int y = 0; y < h; ++y) {
    const double dw = (2 * pi / w) * (std::cos(y * pi / h) - std::cos((y + 1) * pi / h));
    const double p_row = double(m_row_cdf[size_t(y) + 1]) - double(m_row_cdf[size_t(y)]);
    const float* cc = &m_col_cdf[size_t(y) * size_t(w + 1)];
    for (int x = 0; x < w; ++x) {
      const double p = p_row * (double(cc[x + 1]) - double(cc[x]));
      m_texel_pdf[size_t(y) * size_t(w) + size_t(x)] = float(p / dw);
    }
  }
}

std::vector<float> read_latlong(const std::string& path, int& w, int& h) {
  const ImageFormat& fmt = FormatRegistry::instance().image_format_for(path);
  if (!fmt.read) fail(path, "environment maps are linear HDR: read from PFM or EXR, not " + fmt.name);
  const Image img = fmt.read(path);
  if (img.width < 4 || img.height < 2) fail(path, "an environment map needs at least 4 x 2 pixels");
  w = img.width;
  h = img.height;
  std::vector<float> rgb(size_t(w) * size_t(h) * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const float v = img.pixel(x, y)[c];
        if (!std::isfinite(v) || v < 0)
          fail(path, "environment radiance must be finite and >= 0 (pixel " + std::to_string(x) + ", " +
                         std::to_string(y) + ")");
        rgb[(size_t(y) * size_t(w) + size_t(x)) * 3 + size_t(c)] = v;
      }
  return rgb;
}

EnvMap EnvMap::load(const std::string& path, float scale) {
  int w = 0, h = 0;
  std::vector<float> rgb = read_latlong(path, w, h);
  return EnvMap(w, h, std::move(rgb), scale, path);
}

EnvMapView EnvMap::view() const {
  EnvMapView v;
  v.constant = to_spectrum(m_constant);
  v.mean = float((double(m_constant.x) + m_constant.y + m_constant.z) / 3.0);
  if (m_w > 0) {
    v.rgb = m_rgb.data();
    v.row_cdf = m_row_cdf.data();
    v.col_cdf = m_col_cdf.data();
    v.texel_pdf = m_texel_pdf.data();
    v.w = m_w;
    v.h = m_h;
    v.mean = float(m_mean);
    // A black map is a black constant.
    if (!(m_row_cdf.back() > 0)) v.rgb = nullptr;
  }
  return v;
}

}  // namespace optivol

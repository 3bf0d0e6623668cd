// The environment of the scattering estimators (survey §4): radiance L(w)
// arriving from every direction, seen by escaping paths and sampled by
// next-event estimation. Either a constant (the background colour, which then
// lights the medium, as Cycles' world does) or a latitude–longitude map (z
// up, row 0 at +z, column u = phi / 2 pi, as light/environment.h), read as
// piecewise constant per texel so that the importance-sampling density is
// exact: a texel is picked with probability proportional to its luminance
// times its solid angle (marginal CDF over rows, conditional over columns),
// and a direction uniformly within it (uniform phi, uniform cos theta), so
// pdf(w) = P(texel) / solid_angle(texel) exactly.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "optivol/core/vec.h"
#include "optivol/spectrum/spectrum.h"

namespace optivol {

struct EnvMapView {
  RgbSpectrum constant;              // used when rgb is null
  const float* rgb = nullptr;        // w x h RGB texels (scaled), row 0 at theta = 0
  const float* row_cdf = nullptr;    // h + 1 entries, 0 .. 1
  const float* col_cdf = nullptr;    // h rows of w + 1 entries, 0 .. 1
  const float* texel_pdf = nullptr;  // w x h: P(texel) / solid angle
  int32_t w = 0, h = 0;
  // The mean over directions of the channels' average radiance, (1/4 pi)
  // int L dw: the environment's weight when a light is chosen for
  // next-event estimation (render/scattering.h).
  float mean = 0;

  OPTIVOL_HD bool is_black() const { return rgb == nullptr && constant.is_zero(); }

  OPTIVOL_HD void texel_of(Vec3 d, int& x, int& y) const {
    const float z = d.z < -1.0f ? -1.0f : (d.z > 1.0f ? 1.0f : d.z);
    const float th = std::acos(z);
    float ph = std::atan2(d.y, d.x);
    if (ph < 0.0f) ph += 6.28318530718f;
    x = int(ph * 0.15915494309f * float(w));
    y = int(th * 0.31830988618f * float(h));
    x = x < 0 ? 0 : (x > w - 1 ? w - 1 : x);
    y = y < 0 ? 0 : (y > h - 1 ? h - 1 : y);
  }
  // Radiance arriving from direction d (d points away from the scene, toward the sky).
  OPTIVOL_HD RgbSpectrum Le(Vec3 d) const {
    if (!rgb) return constant;
    int x, y;
    texel_of(d, x, y);
    const float* p = rgb + (size_t(y) * size_t(w) + size_t(x)) * 3;
    RgbSpectrum s;
    s[0] = p[0];
    s[1] = p[1];
    s[2] = p[2];
    return s;
  }
  // Solid-angle density of sample() for direction d.
  OPTIVOL_HD float pdf(Vec3 d) const {
    if (!rgb) return 0.0795774715f;  // uniform sphere
    int x, y;
    texel_of(d, x, y);
    return texel_pdf[size_t(y) * size_t(w) + size_t(x)];
  }
  // A direction with density pdf(); u1, u2, u3, u4 uniform in [0, 1).
  OPTIVOL_HD Vec3 sample(float u1, float u2, float u3, float u4, float& pdf_out) const;
};

OPTIVOL_HD inline int upper_index(const float* cdf, int n, float u) {
  // The k in [0, n) with cdf[k] <= u < cdf[k + 1] (binary search).
  int lo = 0, hi = n;
  while (hi - lo > 1) {
    const int mid = (lo + hi) / 2;
    if (cdf[mid] <= u)
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

OPTIVOL_HD inline Vec3 EnvMapView::sample(float u1, float u2, float u3, float u4, float& pdf_out) const {
  constexpr float pi = 3.14159265358979f;
  if (!rgb) {
    const float z = 1.0f - 2.0f * u1, r = std::sqrt(std::fmax(0.0f, 1.0f - z * z)), ph = 2.0f * pi * u2;
    pdf_out = 0.0795774715f;
    return Vec3(r * std::cos(ph), r * std::sin(ph), z);
  }
  // Rows whose probability is zero are never chosen: skip past cdf plateaus.
  const int y = upper_index(row_cdf, h, u1);
  const float* cc = col_cdf + size_t(y) * size_t(w + 1);
  const int x = upper_index(cc, w, u2);
  const float z0 = std::cos(float(y) * pi / float(h)), z1 = std::cos(float(y + 1) * pi / float(h));
  const float z = z0 + (z1 - z0) * u3;
  const float ph = 2.0f * pi * (float(x) + u4) / float(w);
  const float r = std::sqrt(std::fmax(0.0f, 1.0f - z * z));
  pdf_out = texel_pdf[size_t(y) * size_t(w) + size_t(x)];
  return Vec3(r * std::cos(ph), r * std::sin(ph), z);
}

// Reads a lat-long PFM or EXR as w x h RGB texels (row 0 at +z); throws
// naming the file for other formats, tiny maps and negative or non-finite radiance.
std::vector<float> read_latlong(const std::string& path, int& w, int& h);

// Host owner of a map's texels and sampling tables.
class EnvMap {
 public:
  EnvMap() = default;
  // A constant environment of radiance c.
  explicit EnvMap(Rgb c) : m_constant(c) {}
  // A map from RGB texels (w x h, row 0 at +z), times `scale`; throws naming
  // `source` for negative or non-finite radiance.
  EnvMap(int w, int h, std::vector<float> rgb, float scale, const std::string& source);
  // Reads a lat-long PFM or EXR.
  static EnvMap load(const std::string& path, float scale);
  EnvMapView view() const;

 private:
  Rgb m_constant;
  int m_w = 0, m_h = 0;
  double m_mean = 0;  // EnvMapView::mean of the map
  std::vector<float> m_rgb, m_row_cdf, m_col_cdf, m_texel_pdf;
};

}  // namespace optivol

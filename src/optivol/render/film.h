// The film (DESIGN.md §2): per-pixel accumulation of any number of samples,
// with the running mean and variance of each channel (Welford's update), on
// grids and meshes alike. The standard error of a pixel's mean is
// sqrt(var / n) per channel (var the unbiased sample variance); the film's
// error is the RMS over pixels of the channel-averaged standard error,
// sqrt(mean over pixels of (mean over channels of var) / n), the figure
// --target-error stops at.
#pragma once

#include <cstdint>
#include <vector>

#include "optivol/image.h"
#include "optivol/spectrum/spectrum.h"

namespace optivol {

class Film {
 public:
  Film(int width, int height);
  int width() const { return m_w; }
  int height() const { return m_h; }
  // One sample of pixel (x, y). Not thread-safe for one pixel; different
  // pixels may be added from different threads.
  void add(int x, int y, const RgbSpectrum& v) {
    const size_t i = size_t(y) * size_t(m_w) + size_t(x);
    const uint32_t n = ++m_n[i];
    float* mean = &m_mean[3 * i];
    float* m2 = &m_m2[3 * i];
    for (int c = 0; c < 3; ++c) {
      const float d = v[c] - mean[c];
      mean[c] += d / float(n);
      m2[c] += d * (v[c] - mean[c]);
    }
  }
  uint32_t count(int x, int y) const { return m_n[size_t(y) * size_t(m_w) + size_t(x)]; }
  RgbSpectrum mean(int x, int y) const;
  // The unbiased sample variance of the samples (0 below two samples).
  RgbSpectrum variance(int x, int y) const;
  // The RMS over pixels of the channel-averaged standard error of the mean.
  double rms_error() const;
  // The mean, times `exposure`, alpha 1.
  void develop(Image& out, float exposure) const;
  // The standard error of the mean per channel, times `exposure`, alpha 1.
  void develop_error(Image& out, float exposure) const;

 private:
  int m_w, m_h;
  std::vector<uint32_t> m_n;
  std::vector<float> m_mean, m_m2;
};

}  // namespace optivol

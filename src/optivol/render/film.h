// Films (DESIGN.md §2), the third parameter of the tile loop
// (backend/cpu/tiles.h).
//
// BasicFilm<N>: per-pixel accumulation of any number of samples, with the
// running mean and variance of each channel (Welford's update), on grids
// and meshes alike. Film (N = 3) holds radiance; EaFilm (N = 4) holds
// emission-absorption's radiance and transmittance T (alpha 1 - T). The
// standard error of a pixel's mean is sqrt(var / n) per channel (var the
// unbiased sample variance); the film's error is the RMS over pixels of the
// radiance channels' averaged standard error, sqrt(mean over pixels of (mean
// over the three radiance channels of var) / n), the figure --target-error
// stops at.
//
// ImageFilm: emission-absorption's fixed sample count written straight into
// the image (the mean of the samples, alpha 1 - mean T), no per-frame
// allocation.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "optivol/image.h"
#include "optivol/render/emission_absorption.h"
#include "optivol/spectrum/spectrum.h"

namespace optivol {

template <int N>
class BasicFilm {
  static_assert(N == 3 || N == 4, "radiance, or radiance and transmittance");

 public:
  using Value = SampledSpectrum<N>;
  BasicFilm(int width, int height)
      : m_w(width),
        m_h(height),
        m_n(size_t(width) * size_t(height), 0),
        m_mean(size_t(N) * m_n.size(), 0.0f),
        m_m2(size_t(N) * m_n.size(), 0.0f) {}
  int width() const { return m_w; }
  int height() const { return m_h; }
  // One sample of pixel (x, y). Not thread-safe for one pixel; different
  // pixels may be added from different threads.
  void add(int x, int y, const Value& v) {
    const size_t i = size_t(y) * size_t(m_w) + size_t(x);
    const uint32_t n = ++m_n[i];
    float* mean = &m_mean[size_t(N) * i];
    float* m2 = &m_m2[size_t(N) * i];
    for (int c = 0; c < N; ++c) {
      const float d = v[c] - mean[c];
      mean[c] += d / float(n);
      m2[c] += d * (v[c] - mean[c]);
    }
  }
  // One pass's image (every pixel one sample: radiance, alpha 1 - T), as
  // ImageFilm writes it with one sample per pixel.
  void add_image(const Image& img, int threads);
  uint32_t count(int x, int y) const { return m_n[index(x, y)]; }
  Value mean(int x, int y) const {
    Value s;
    for (int c = 0; c < N; ++c) s[c] = m_mean[size_t(N) * index(x, y) + size_t(c)];
    return s;
  }
  // The unbiased sample variance of the samples (0 below two samples).
  Value variance(int x, int y) const {
    const size_t i = index(x, y);
    Value s;
    if (m_n[i] < 2) return s;
    for (int c = 0; c < N; ++c) s[c] = std::fmax(0.0f, m_m2[size_t(N) * i + size_t(c)]) / float(m_n[i] - 1);
    return s;
  }
  // The RMS over pixels of the radiance channels' standard error of the mean.
  double rms_error() const {
    double acc = 0;
    for (size_t i = 0; i < m_n.size(); ++i) {
      if (m_n[i] < 2) continue;
      const float* m2 = &m_m2[size_t(N) * i];
      const double var =
          (std::fmax(0.0f, m2[0]) + std::fmax(0.0f, m2[1]) + std::fmax(0.0f, m2[2])) / (3.0 * double(m_n[i] - 1));
      acc += var / double(m_n[i]);
    }
    return m_n.empty() ? 0.0 : std::sqrt(acc / double(m_n.size()));
  }
  // The mean radiance times `exposure`; alpha 1 - mean T (EaFilm) or 1.
  void develop(Image& out, float exposure) const {
    if (out.width != m_w || out.height != m_h) out = Image::uninitialized(m_w, m_h);
    for (size_t i = 0; i < m_n.size(); ++i) {
      float* p = &out.rgba[4 * i];
      for (int c = 0; c < 3; ++c) p[c] = m_mean[size_t(N) * i + size_t(c)] * exposure;
      p[3] = N == 4 ? 1.0f - m_mean[size_t(N) * i + 3] : 1.0f;
    }
  }
  // The standard error of the mean per radiance channel, times `exposure`;
  // alpha: that of T (EaFilm), or 1.
  void develop_error(Image& out, float exposure) const {
    if (out.width != m_w || out.height != m_h) out = Image::uninitialized(m_w, m_h);
    for (int y = 0; y < m_h; ++y)
      for (int x = 0; x < m_w; ++x) {
        const Value v = variance(x, y);
        const float n = float(count(x, y));
        float* p = out.pixel(x, y);
        for (int c = 0; c < 3; ++c) p[c] = n > 0 ? std::sqrt(v[c] / n) * exposure : 0.0f;
        p[3] = N == 4 ? (n > 0 ? std::sqrt(v[3] / n) : 0.0f) : 1.0f;
      }
  }

 private:
  size_t index(int x, int y) const { return size_t(y) * size_t(m_w) + size_t(x); }
  int m_w, m_h;
  std::vector<uint32_t> m_n;
  std::vector<float> m_mean, m_m2;
};

using Film = BasicFilm<3>;
using EaFilm = BasicFilm<4>;
extern template class BasicFilm<3>;
extern template class BasicFilm<4>;

// One pass's samples (one per pixel) held apart from a film until the pass
// is whole: an interrupted pass (util/interrupt.h) is dropped, and the film
// keeps its last complete pass. commit() adds each pixel's sample as the
// tile loop would have (the same arithmetic per pixel: images unchanged).
template <class FilmT>
class StagedPass {
 public:
  using Value = typename FilmT::Value;
  explicit StagedPass(const FilmT& film) : m_w(film.width()), m_h(film.height()), m_v(size_t(m_w) * size_t(m_h)) {}
  int width() const { return m_w; }
  int height() const { return m_h; }
  void add(int x, int y, const Value& v) { m_v[size_t(y) * size_t(m_w) + size_t(x)] = v; }
  void commit(FilmT& film) const {
    for (int y = 0; y < m_h; ++y)
      for (int x = 0; x < m_w; ++x) film.add(x, y, m_v[size_t(y) * size_t(m_w) + size_t(x)]);
  }

 private:
  int m_w, m_h;
  std::vector<Value> m_v;
};

// Emission-absorption's samples of a pass, averaged into the image: begin()
// clears a pixel, add() adds a sample's share of L and takes its share of T
// from alpha. With one sample per pixel the pixel is exactly (L, 1 - T).
class ImageFilm {
 public:
  ImageFilm(Image& img, uint32_t samples) : m_img(&img), m_share(1.0f / float(samples)) {}
  int width() const { return m_img->width; }
  int height() const { return m_img->height; }
  void begin(int x, int y) {
    float* p = m_img->pixel(x, y);
    p[0] = p[1] = p[2] = 0.0f;
    p[3] = 1.0f;
  }
  void add(int x, int y, const RayRadiance& r) {
    float* p = m_img->pixel(x, y);
    p[0] += r.L.x * m_share;
    p[1] += r.L.y * m_share;
    p[2] += r.L.z * m_share;
    p[3] -= r.T * m_share;
  }

 private:
  Image* m_img;
  float m_share;
};

}  // namespace optivol

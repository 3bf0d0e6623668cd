// The grid renderer's per-volume data (the emission frame is in
// render/grid_renderer.cpp): macrocell ranges, the float copy for the packet
// kernel, the gradient volume, vicinity fractions, all built once and cached.
#include <chrono>
#include <cmath>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"
#include "optivol/render/grid_renderer.h"

namespace optivol {

GridRenderer::GridRenderer(std::shared_ptr<const Volume> volume, int threads) : m_volume(std::move(volume)) {
  const Volume& v = *m_volume;
  const auto& d = v.geometry().dims;
  with_dtype(v.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T* p = v.view<T>().data;
    m_ranges = Macrocells(
        int(d[0]), int(d[1]), int(d[2]), [p](size_t i) { return float(p[i]); },
        [threads](size_t n, auto&& fn) { parallel_for(n, threads, fn); });
  });
  // 32-bit lane indices address base + nx*ny + nx + 1 at most.
  const size_t reach = v.sample_count() + size_t(d[0]) * size_t(d[1]) + size_t(d[0]) + 1;
  m_packets_ok = reach < (size_t(1) << 31);
}

const Macrocells& GridRenderer::ranges(Interpolation interp) const {
  if (halo(interp) == 0) return m_ranges;
  std::lock_guard<std::mutex> lock(m_cubic_mutex);
  std::unique_ptr<Macrocells>& r = m_cubic_ranges[interp == Interpolation::BSpline ? 0 : 1];
  if (!r) {
    const Volume& v = *m_volume;
    const auto& d = v.geometry().dims;
    with_dtype(v.dtype(), [&](auto tag) {
      using T = decltype(tag);
      const T* p = v.view<T>().data;
      r = std::make_unique<Macrocells>(
          int(d[0]), int(d[1]), int(d[2]), [p](size_t i) { return float(p[i]); },
          [](size_t n, auto&& fn) { parallel_for(n, 0, fn); }, halo(interp), overshoot(interp));
    });
  }
  return *r;
}

GridView<float> GridRenderer::vicinity(int radius) const {
  std::lock_guard<std::mutex> lock(m_vicinity_mutex);
  const Volume& v = *m_volume;
  if (!m_vicinity || m_vicinity_radius != radius) {
    auto out = std::make_shared<std::vector<float>>(v.sample_count());
    const auto& d = v.geometry().dims;
    with_dtype(v.dtype(), [&](auto tag) {
      using T = decltype(tag);
      const GridView<T> g = v.view<T>();
      parallel_for(size_t(d[2]), 0, [&](size_t k) {
        for (int j = 0; j < int(d[1]); ++j)
          for (int i = 0; i < int(d[0]); ++i) (*out)[g.index(i, j, int(k))] = vicinity_at(g, i, j, int(k), radius);
      });
    });
    m_vicinity = out;
    m_vicinity_radius = radius;
  }
  GridView<float> g = v.view<float>();
  g.data = m_vicinity->data();
  return g;
}

float GridRenderer::max_gradient(GradientEstimator e) const {
  const GradientView g = gradients(e);
  const size_t n = m_volume->sample_count();
  float m = 0;
  for (size_t i = 0; i < n; ++i) m = std::fmax(m, length(g.point(i)));
  m *= g.scale;
  return m > 0 ? m : 1.0f;
}

GridView<float> GridRenderer::float_view() const {
  const Volume& v = *m_volume;
  GridView<float> g = v.view<float>();
  if (v.dtype() == DType::F32) return g;
  // Integer samples: a float32 copy for the kernels that read floats (the
  // cubic filters, on-the-fly gradients, shading other than the packet
  // kernel's, isosurfaces, refraction, per-channel tau), made on the first
  // frame that needs it. The packet kernels read the samples as stored.
  std::lock_guard<std::mutex> lock(m_float_mutex);
  if (!m_float_copy) {
    if (!m_packets_ok)
      fail("volume", "this model reads float32 samples, and this volume (" + std::to_string(v.sample_count()) +
                         " samples) is too large for a float copy");
    const auto t0 = std::chrono::steady_clock::now();
    auto copy = std::make_shared<std::vector<float>>(v.sample_count());
    float* out = copy->data();
    const auto& d = v.geometry().dims;
    const size_t slice = size_t(d[0]) * size_t(d[1]);
    with_dtype(v.dtype(), [&](auto tag) {
      using T = decltype(tag);
      const T* p = v.view<T>().data;
      parallel_for(size_t(d[2]), 0, [&](size_t k) {
        for (size_t i = k * slice; i < (k + 1) * slice; ++i) out[i] = float(p[i]);
      });
    });
    m_float_copy = copy;
    m_float_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  g.data = m_float_copy->data();
  return g;
}

GradientView GridRenderer::gradients(GradientEstimator e, double* seconds) const {
  std::lock_guard<std::mutex> lock(m_grad_mutex);
  const Volume& v = *m_volume;
  if (seconds) *seconds = 0;
  if (!m_grad || m_grad_estimator != e) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<Vec3> g(v.sample_count());
    const auto& d = v.geometry().dims;
    const Vec3 inv(1.0f / v.geometry().spacing.x, 1.0f / v.geometry().spacing.y, 1.0f / v.geometry().spacing.z);
    with_dtype(v.dtype(), [&](auto tag) {
      using T = decltype(tag);
      const GridView<T> gv = v.view<T>();
      parallel_for(size_t(d[2]), 0, [&](size_t k) {
        for (int64_t j = 0; j < d[1]; ++j)
          for (int64_t i = 0; i < d[0]; ++i)
            g[gv.index(int(i), int(j), int(k))] = grid_gradient(gv, int(i), int(j), int(k), e) * inv;
      });
    });
    // Half precision relative to the largest component (gradient.h).
    float m = 0;
    for (const Vec3& a : g) m = std::fmax(m, std::fmax(std::fabs(a.x), std::fmax(std::fabs(a.y), std::fabs(a.z))));
    if (!std::isfinite(m)) fail(v.source(), "the gradient is not finite (infinite or NaN samples)");
    const float scale = m > 0 ? m : 1.0f, inv_scale = 1.0f / scale;
    auto h = std::make_shared<std::vector<uint16_t>>(4 * g.size());
    parallel_for(size_t(d[2]), 0, [&](size_t k) {
      const size_t slice = size_t(d[0]) * size_t(d[1]);
      for (size_t i = k * slice; i < (k + 1) * slice; ++i) {
        uint16_t* q = h->data() + 4 * i;
        q[0] = float_to_half(g[i].x * inv_scale);
        q[1] = float_to_half(g[i].y * inv_scale);
        q[2] = float_to_half(g[i].z * inv_scale);
        q[3] = 0;
      }
    });
    m_grad = h;
    m_grad_scale = scale;
    m_grad_estimator = e;
    if (seconds) *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  GradientView gv;
  gv.data = m_grad->data();
  gv.scale = m_grad_scale;
  gv.nx = int32_t(v.geometry().dims[0]);
  gv.ny = int32_t(v.geometry().dims[1]);
  gv.nz = int32_t(v.geometry().dims[2]);
  return gv;
}

}  // namespace optivol

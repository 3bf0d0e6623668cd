// The grid renderer's per-volume data (the emission frame is in
// render/grid_renderer.cpp): macrocell ranges, the float copy for the packet
// kernel, the gradient volume, vicinity fractions, all built once and cached.
#include <chrono>
#include <cmath>
#include <cstring>
#include <vector>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/backend/cpu/simd.h"
#include "optivol/error.h"
#include "optivol/render/grid_renderer.h"

namespace optivol {

namespace {
// World-unit gradients of row (j, k), i = 0..nx-1, exactly as
// grid_gradient(g, i, j, k, e) * inv, into x, y, z (nx floats each):
// central differences in the interior by direct offsets (the same float
// operations, in a loop the compiler vectorizes), everything else by
// grid_gradient itself.
template <class T>
void gradient_row(const GridView<T>& g, int j, int k, GradientEstimator e, Vec3 inv, float* __restrict x,
                  float* __restrict y, float* __restrict z) {
  const int nx = g.nx;
  auto put = [&](int i, Vec3 d) { x[i] = d.x, y[i] = d.y, z[i] = d.z; };
  const bool interior = e == GradientEstimator::Central && j > 0 && j < g.ny - 1 && k > 0 && k < g.nz - 1 && nx > 2;
  if (!interior) {
    for (int i = 0; i < nx; ++i) put(i, grid_gradient(g, i, j, k, e) * inv);
    return;
  }
  const ptrdiff_t sy = nx, sz = ptrdiff_t(nx) * g.ny;
  const T* __restrict p = g.data + g.index(0, j, k);
  put(0, grid_gradient(g, 0, j, k, e) * inv);
  for (int i = 1; i < nx - 1; ++i) {
    x[i] = (0.5f * (float(p[i + 1]) - float(p[i - 1]))) * inv.x;
    y[i] = (0.5f * (float(p[i + sy]) - float(p[i - sy]))) * inv.y;
    z[i] = (0.5f * (float(p[i + sz]) - float(p[i - sz]))) * inv.z;
  }
  put(nx - 1, grid_gradient(g, nx - 1, j, k, e) * inv);
}

// The samples as float32, in parallel over z-slices: as stored, or the data's
// values (the volume's rescale applied).
std::shared_ptr<std::vector<float, BulkAllocator<float>>> float_samples(const Volume& v, bool values) {
  const MemoryScope scope(v.source(), values ? "its values as float32" : "a float32 copy of its samples");
  auto out = std::make_shared<std::vector<float, BulkAllocator<float>>>(v.sample_count());
  float* o = out->data();
  const auto& d = v.geometry().dims;
  const size_t slice = size_t(d[0]) * size_t(d[1]);
  with_dtype(v.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T* p = v.view<T>().data;
    parallel_for(size_t(d[2]), 0, [&](size_t k) {
      for (size_t i = k * slice; i < (k + 1) * slice; ++i) o[i] = values ? v.physical(float(p[i])) : float(p[i]);
    });
  });
  return out;
}
}  // namespace

GridRenderer::GridRenderer(std::shared_ptr<const Volume> volume, int threads) : m_volume(std::move(volume)) {
  const auto t0 = std::chrono::steady_clock::now();
  const Volume& v = *m_volume;
  const auto& d = v.geometry().dims;
  const MemoryScope scope(v.source(), "its empty-space structure (macrocell ranges)");
  with_dtype(v.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T* p = v.view<T>().data;
    m_ranges = Macrocells(
        int(d[0]), int(d[1]), int(d[2]), [p](size_t i) { return float(p[i]); },
        [threads](size_t n, auto&& fn) { parallel_for(n, threads, fn); }, 0, 0.0f, compact_range_offset<T>());
  });
  // 32-bit lane indices address base + nx*ny + nx + 1 at most.
  const size_t reach = v.sample_count() + size_t(d[0]) * size_t(d[1]) + size_t(d[0]) + 1;
  m_packets_ok = reach < (size_t(1) << 31);
  m_setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

const Macrocells& GridRenderer::ranges(Interpolation interp) const {
  if (halo(interp) == 0) return m_ranges;
  std::lock_guard<std::mutex> lock(m_cubic_mutex);
  std::unique_ptr<Macrocells>& r = m_cubic_ranges[interp == Interpolation::BSpline ? 0 : 1];
  if (!r) {
    const Volume& v = *m_volume;
    const auto& d = v.geometry().dims;
    const MemoryScope scope(v.source(), "its empty-space structure for the cubic filter");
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
    const MemoryScope scope(v.source(), "its vicinity volume");
    auto out = std::make_shared<std::vector<float, BulkAllocator<float>>>(v.sample_count());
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
  std::lock_guard<std::mutex> lock(m_grad_mutex);
  if (!(m_grad_max > 0)) {
    // Halves: found once per gradient volume, on first use (boundary presence
    // only), in parallel over rows of the stored volume; kept until the
    // volume is rebuilt, so no frame repeats it. (Codes: their scale is set
    // at the build.)
    const size_t nx = size_t(g.nx), rows = size_t(g.ny) * size_t(g.nz);
    std::vector<float> row_max(rows, 0.0f);
    parallel_for(rows, 0, [&](size_t r) {
      float m = 0;
      for (size_t i = r * nx; i < (r + 1) * nx; ++i) {
        const float l = length(g.halves(i));
        m = l > m ? l : m;
      }
      row_max[r] = m;
    });
    float m = 0;
    for (float x : row_max) m = std::fmax(m, x);
    m *= g.scale;
    m_grad_max = m > 0 ? m : 1.0f;
  }
  return m_grad_max;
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
    m_float_copy = float_samples(v, false);
  }
  g.data = m_float_copy->data();
  return g;
}

const GridRenderer& GridRenderer::physical() const {
  std::lock_guard<std::mutex> lock(m_physical_mutex);
  if (!m_physical) {
    const Volume& v = *m_volume;
    m_physical = std::make_unique<GridRenderer>(make_float_volume(v.geometry(), float_samples(v, true), v.source()));
  }
  return *m_physical;
}

GradientView GridRenderer::gradients(GradientEstimator e, double* seconds, GradientEncoding encoding) const {
  std::lock_guard<std::mutex> lock(m_grad_mutex);
  const Volume& v = *m_volume;
  if (seconds) *seconds = 0;
  const bool compact = encoding == GradientEncoding::Compact ||
                       (encoding == GradientEncoding::Auto && v.sample_count() > kHalfGradientMaxSamples);
  if (!m_grad || m_grad_estimator != e || m_grad_compact != compact) {
    const auto t0 = std::chrono::steady_clock::now();
    m_grad.reset();  // the old volume's memory goes before the new one's
    const auto& d = v.geometry().dims;
    const Vec3 inv(1.0f / v.geometry().spacing.x, 1.0f / v.geometry().spacing.y, 1.0f / v.geometry().spacing.z);
    // Two parallel passes over the samples, row by row, nothing stored
    // between them: the largest magnitude and component, then the encoding
    // relative to them (field/gradient.h). The estimator is evaluated twice,
    // which costs less than writing and reading back 12 bytes per sample.
    const size_t rows = size_t(d[1]) * size_t(d[2]), nx = size_t(d[0]);
    std::vector<float> row_mag(rows, 0.0f), row_comp(rows, 0.0f);
    const MemoryScope scope(v.source(), "its gradient volume");
    auto codes = std::make_shared<std::vector<uint32_t, BulkAllocator<uint32_t>>>(v.sample_count() * (compact ? 1 : 2));
    with_dtype(v.dtype(), [&](auto tag) {
      using T = decltype(tag);
      const GridView<T> gv = v.view<T>();
      // Each row's gradients into buffers of the thread's (x, y, z apart:
      // a row fits in L1/L2 and every loop below runs 16 lanes at a time),
      // then reduced or encoded from there.
      auto each_row = [&](auto&& fn) {
        parallel_for(rows, 0, [&](size_t r) {
          thread_local std::vector<float> buf;
          const size_t stride = (nx + 15) & ~size_t(15);
          buf.resize(3 * stride);
          float *x = buf.data(), *y = x + stride, *z = y + stride;
          const int j = int(r % size_t(d[1])), k = int(r / size_t(d[1]));
          gradient_row(gv, j, k, e, inv, x, y, z);
          fn(r, x, y, z);
        });
      };
      using PL = Lanes<V16f>;
      constexpr size_t W = PL::width;
      auto load = [](const float* p) {
        V16f v;
        std::memcpy(&v, p, sizeof v);
        return v;
      };
      each_row([&](size_t r, const float* x, const float* y, const float* z) {
        // The largest squared magnitude and component, per lane, then over
        // the lanes (comparisons, not std::fmax, which is a library call;
        // samples are finite (Volume), so an overflow to infinity is what
        // the finiteness check below catches).
        V16f m2 = PL::splat(0.0f), c = m2;
        auto step = [&](V16f gx, V16f gy, V16f gz) {
          const V16f q = gx * gx + gy * gy + gz * gz;
          const V16f a = PL::select(gx < 0.0f, -gx, gx), b = PL::select(gy < 0.0f, -gy, gy);
          const V16f w = PL::select(gz < 0.0f, -gz, gz);
          m2 = PL::max(q, m2);
          c = PL::max(PL::max(PL::max(a, b), w), c);
        };
        size_t i = 0;
        for (; i + W <= nx; i += W) step(load(x + i), load(y + i), load(z + i));
        for (; i < nx; ++i) {
          V16f gx = PL::splat(0.0f), gy = gx, gz = gx;
          gx[0] = x[i], gy[0] = y[i], gz[0] = z[i];
          step(gx, gy, gz);
        }
        row_mag[r] = std::sqrt(PL::hmax(m2));
        row_comp[r] = PL::hmax(c);
      });
      float m = 0, c = 0;
      for (size_t r = 0; r < rows; ++r) m = std::fmax(m, row_mag[r]), c = std::fmax(c, row_comp[r]);
      if (!std::isfinite(m)) fail(v.source(), "the gradient is not finite (infinite or NaN samples)");
      m_grad_scale = compact ? (m > 0 ? m : 1.0f) : (c > 0 ? c : 1.0f);
      const float inv_scale = 1.0f / m_grad_scale;
      uint32_t* out = codes->data();
      each_row([&](size_t r, const float* x, const float* y, const float* z) {
        if (compact) {
          uint32_t* q = out + r * nx;
          size_t i = 0;
          for (; i + W <= nx; i += W) {
            const V16i w = encode_gradient_lanes<V16f>(load(x + i), load(y + i), load(z + i), inv_scale);
            std::memcpy(q + i, &w, sizeof w);
          }
          for (; i < nx; ++i) q[i] = encode_gradient(Vec3(x[i], y[i], z[i]), inv_scale);
        } else {
          uint16_t* q = reinterpret_cast<uint16_t*>(out) + 4 * r * nx;
          for (size_t i = 0; i < nx; ++i, q += 4) {
            q[0] = float_to_half(x[i] * inv_scale);
            q[1] = float_to_half(y[i] * inv_scale);
            q[2] = float_to_half(z[i] * inv_scale);
            q[3] = 0;
          }
        }
      });
      // The codes' scale is the largest magnitude; halves: max_gradient finds it on first use.
      m_grad_max = compact ? m_grad_scale : 0.0f;
    });
    m_grad = codes;
    m_grad_estimator = e;
    m_grad_compact = compact;
    if (seconds) *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  GradientView gv;
  gv.data = m_grad->data();
  gv.scale = m_grad_scale;
  gv.compact = m_grad_compact;
  gv.nx = int32_t(v.geometry().dims[0]);
  gv.ny = int32_t(v.geometry().dims[1]);
  gv.nz = int32_t(v.geometry().dims[2]);
  return gv;
}

}  // namespace optivol

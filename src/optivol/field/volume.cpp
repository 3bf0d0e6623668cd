#include "optivol/field/volume.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"

namespace optivol {

size_t dtype_size(DType t) {
  switch (t) {
    case DType::U8: return 1;
    case DType::I16:
    case DType::U16: return 2;
    case DType::F32: return 4;
  }
  return 0;
}

const char* dtype_name(DType t) {
  switch (t) {
    case DType::U8: return "uint8";
    case DType::I16: return "int16";
    case DType::U16: return "uint16";
    case DType::F32: return "float32";
  }
  return "?";
}

DType parse_dtype(const std::string& s, const std::string& where) {
  if (s == "uint8" || s == "u8" || s == "uchar") return DType::U8;
  if (s == "int16" || s == "i16" || s == "short") return DType::I16;
  if (s == "uint16" || s == "u16" || s == "ushort") return DType::U16;
  if (s == "float32" || s == "f32" || s == "float") return DType::F32;
  fail(where, "unsupported sample type '" + s + "' (expected uint8, int16, uint16, float32 or float64)");
}

namespace {
// Grids above this many bytes are refused before any allocation: the machine
// could not hold them (and a header claiming them is almost surely lying).
size_t memory_limit_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return size_t(1) << 36;
  return size_t(pages) * size_t(page);
}
}  // namespace

size_t validate_geometry(const GridGeometry& g, DType t, const std::string& source) {
  size_t n = 1;
  for (int a = 0; a < 3; ++a) {
    if (g.dims[a] < 2)
      fail(source, "dimension " + std::to_string(a) + " is " + std::to_string(g.dims[a]) +
                       "; a volume needs at least 2 samples along each axis");
    if (g.dims[a] > int64_t(std::numeric_limits<int32_t>::max()))
      fail(source, "dimension " + std::to_string(a) + " = " + std::to_string(g.dims[a]) + " is absurd");
    if (__builtin_mul_overflow(n, size_t(g.dims[a]), &n))
      fail(source, "dims " + std::to_string(g.dims[0]) + "x" + std::to_string(g.dims[1]) + "x" +
                       std::to_string(g.dims[2]) + " overflow the sample count");
  }
  size_t bytes = 0;
  if (__builtin_mul_overflow(n, dtype_size(t), &bytes) || bytes > memory_limit_bytes())
    fail(source, "dims " + std::to_string(g.dims[0]) + "x" + std::to_string(g.dims[1]) + "x" +
                     std::to_string(g.dims[2]) + " need more memory than this machine has");
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(g.spacing[a]) || !(g.spacing[a] > 0))
      fail(source, "spacing along axis " + std::to_string(a) + " must be finite and positive");
    if (!std::isfinite(g.origin[a])) fail(source, "origin must be finite");
  }
  return n;
}

namespace {
// The value range and the first non-finite sample, in parallel over blocks of
// 1 Mi samples (a loaded file's pages fault in here, once); the error names
// the first bad sample in index order whatever the thread count.
template <class T>
void scan_range(const T* p, size_t n, float& lo, float& hi, const GridGeometry& g, const std::string& source) {
  constexpr size_t kBlock = size_t(1) << 20;
  const size_t blocks = (n + kBlock - 1) / kBlock;
  struct Part {
    float mn = std::numeric_limits<float>::infinity(), mx = -std::numeric_limits<float>::infinity();
    size_t bad = SIZE_MAX;
  };
  std::vector<Part> parts(blocks);
  parallel_for(blocks, 0, [&](size_t b) {
    Part q;
    const size_t end = std::min(n, (b + 1) * kBlock);
    for (size_t i = b * kBlock; i < end; ++i) {
      const float v = float(p[i]);
      if constexpr (std::is_floating_point_v<T>) {
        if (!std::isfinite(v)) {
          q.bad = i;
          break;
        }
      }
      q.mn = v < q.mn ? v : q.mn;
      q.mx = v > q.mx ? v : q.mx;
    }
    parts[b] = q;
  });
  float mn = std::numeric_limits<float>::infinity(), mx = -mn;
  for (const Part& q : parts) {
    if (q.bad != SIZE_MAX) {
      const size_t i = q.bad, nx = size_t(g.dims[0]), ny = size_t(g.dims[1]);
      fail(source, std::string(std::isnan(float(p[i])) ? "NaN" : "infinite") + " sample at (" + std::to_string(i % nx) +
                       "," + std::to_string((i / nx) % ny) + "," + std::to_string(i / (nx * ny)) + ")");
    }
    mn = std::fmin(mn, q.mn);
    mx = std::fmax(mx, q.mx);
  }
  lo = mn;
  hi = mx;
}
}  // namespace

Volume::Volume(DType dtype, const GridGeometry& geometry, const void* data, std::shared_ptr<const void> keepalive,
               std::string source)
    : m_dtype(dtype), m_geom(geometry), m_data(data), m_keepalive(std::move(keepalive)), m_source(std::move(source)) {
  m_count = validate_geometry(m_geom, m_dtype, m_source);
  switch (m_dtype) {
    case DType::U8: scan_range(static_cast<const uint8_t*>(m_data), m_count, m_min, m_max, m_geom, m_source); break;
    case DType::I16: scan_range(static_cast<const int16_t*>(m_data), m_count, m_min, m_max, m_geom, m_source); break;
    case DType::U16: scan_range(static_cast<const uint16_t*>(m_data), m_count, m_min, m_max, m_geom, m_source); break;
    case DType::F32: scan_range(static_cast<const float*>(m_data), m_count, m_min, m_max, m_geom, m_source); break;
  }
}

void Volume::set_rescale(double slope, double intercept) {
  if (!std::isfinite(slope) || !std::isfinite(intercept) || slope == 0)
    fail(m_source, "the rescale slope must be finite and non-zero, the intercept finite");
  m_slope = slope;
  m_intercept = intercept;
}

float Volume::stored_at(size_t i) const {
  switch (m_dtype) {
    case DType::U8: return float(static_cast<const uint8_t*>(m_data)[i]);
    case DType::I16: return float(static_cast<const int16_t*>(m_data)[i]);
    case DType::U16: return float(static_cast<const uint16_t*>(m_data)[i]);
    case DType::F32: return static_cast<const float*>(m_data)[i];
  }
  return 0;
}

namespace {
template <class Samples>
std::shared_ptr<Volume> owned_float_volume(const GridGeometry& g, std::shared_ptr<Samples> samples,
                                           std::string source) {
  const size_t n = validate_geometry(g, DType::F32, source);
  if (samples->size() != n) fail(source, "sample count does not match dims");
  const float* p = samples->data();
  return std::make_shared<Volume>(DType::F32, g, p, std::shared_ptr<const void>(samples), std::move(source));
}
}  // namespace

std::shared_ptr<Volume> make_float_volume(const GridGeometry& g, std::shared_ptr<std::vector<float>> samples,
                                          std::string source) {
  return owned_float_volume(g, std::move(samples), std::move(source));
}
std::shared_ptr<Volume> make_float_volume(const GridGeometry& g,
                                          std::shared_ptr<std::vector<float, BulkAllocator<float>>> samples,
                                          std::string source) {
  return owned_float_volume(g, std::move(samples), std::move(source));
}

}  // namespace optivol

#include "optivol/field/volume.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/bulk_allocator.h"
#include "optivol/error.h"
#include "optivol/field/sparse_volume.h"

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

Affine3 GridGeometry::index_to_world() const {
  Affine3 a;
  const float s[3] = {spacing.x, spacing.y, spacing.z};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.m[3 * r + c] = direction[size_t(3 * r + c)] * s[c];
  a.t = origin;
  return a;
}

Bbox GridGeometry::world_bounds() const {
  return transformed_bounds(index_to_world(),
                            {Vec3(0, 0, 0), Vec3(float(dims[0] - 1), float(dims[1] - 1), float(dims[2] - 1))});
}

Bbox SparseInfo::world_bounds() const {
  if (empty()) return {index_to_world.t, index_to_world.t};
  return transformed_bounds(index_to_world, {Vec3(float(lo[0] - 1), float(lo[1] - 1), float(lo[2] - 1)),
                                             Vec3(float(hi[0] + 1), float(hi[1] + 1), float(hi[2] + 1))});
}

void set_index_to_world(GridGeometry& g, const double M[9], const double t[3], const std::string& source) {
  for (int k = 0; k < 9; ++k)
    if (!std::isfinite(M[k])) fail(source, "the index-to-world matrix is not finite");
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(t[a])) fail(source, "the index-to-world offset (origin) is not finite");
  const double det =
      M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
  double len[3];
  for (int c = 0; c < 3; ++c) {
    len[c] = std::sqrt(M[c] * M[c] + M[3 + c] * M[3 + c] + M[6 + c] * M[6 + c]);
    if (!(len[c] > 0)) fail(source, "index axis " + std::to_string(c) + " has a zero step in the world");
  }
  // Singular: the columns' volume is a vanishing fraction of their lengths'.
  if (!(std::fabs(det) > 1e-6 * len[0] * len[1] * len[2]))
    fail(source, "the index-to-world matrix is singular (the index axes are not independent)");
  for (int c = 0; c < 3; ++c) {
    g.spacing[c] = float(len[c]);
    for (int r = 0; r < 3; ++r) g.direction[size_t(3 * r + c)] = float(M[3 * r + c] / len[c]);
  }
  g.origin = Vec3(float(t[0]), float(t[1]), float(t[2]));
}

const char* frame_name(AnatomicalFrame f) {
  switch (f) {
    case AnatomicalFrame::RAS: return "RAS";
    case AnatomicalFrame::LPS: return "LPS";
    case AnatomicalFrame::None: break;
  }
  return "none";
}

std::string orientation_code(const GridGeometry& g) {
  // Each index axis takes the world axis along which its direction is
  // longest, the largest components first, so that the three axes are
  // distinct even for oblique directions (as nibabel's io_orientation picks
  // them from the affine's rotation).
  int axis[3] = {-1, -1, -1};
  bool used[3] = {false, false, false};
  for (int round = 0; round < 3; ++round) {
    int bc = -1, br = -1;
    float best = -1;
    for (int c = 0; c < 3; ++c) {
      if (axis[c] >= 0) continue;
      for (int r = 0; r < 3; ++r) {
        const float v = std::fabs(g.direction[size_t(3 * r + c)]);
        if (!used[r] && v > best) best = v, bc = c, br = r;
      }
    }
    axis[bc] = br;
    used[br] = true;
  }
  static const char* ras[3][2] = {{"R", "L"}, {"A", "P"}, {"S", "I"}};
  static const char* lps[3][2] = {{"L", "R"}, {"P", "A"}, {"S", "I"}};
  static const char* xyz[3][2] = {{"+x", "-x"}, {"+y", "-y"}, {"+z", "-z"}};
  const auto& names = g.frame == AnatomicalFrame::RAS ? ras : (g.frame == AnatomicalFrame::LPS ? lps : xyz);
  std::string code;
  for (int c = 0; c < 3; ++c) code += names[axis[c]][g.direction[size_t(3 * axis[c] + c)] < 0 ? 1 : 0];
  return code;
}

WorldFrame parse_world_frame(const std::string& s, const std::string& where) {
  if (s == "ras" || s == "RAS") return WorldFrame::RAS;
  if (s == "lps" || s == "LPS") return WorldFrame::LPS;
  if (s == "index") return WorldFrame::Index;
  fail(where, "unknown world frame '" + s + "' (expected ras, lps or index)");
}

const char* world_frame_name(WorldFrame w) {
  switch (w) {
    case WorldFrame::RAS: return "ras";
    case WorldFrame::LPS: return "lps";
    case WorldFrame::Index: break;
  }
  return "index";
}

GridGeometry in_world(const GridGeometry& g, WorldFrame w) {
  GridGeometry r = g;
  if (w == WorldFrame::Index) {
    r.spacing = Vec3(1, 1, 1);
    r.origin = Vec3(0, 0, 0);
    r.direction = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    r.frame = AnatomicalFrame::None;
    return r;
  }
  const AnatomicalFrame want = w == WorldFrame::RAS ? AnatomicalFrame::RAS : AnatomicalFrame::LPS;
  if (g.frame == AnatomicalFrame::None || g.frame == want) return r;
  // RAS <-> LPS: x and y change sign (the same map both ways).
  for (int c = 0; c < 3; ++c) {
    r.direction[size_t(c)] = -g.direction[size_t(c)];
    r.direction[size_t(3 + c)] = -g.direction[size_t(3 + c)];
  }
  r.origin = Vec3(-g.origin.x, -g.origin.y, g.origin.z);
  r.frame = want;
  return r;
}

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
  const std::string dims =
      std::to_string(g.dims[0]) + "x" + std::to_string(g.dims[1]) + "x" + std::to_string(g.dims[2]);
  if (__builtin_mul_overflow(n, dtype_size(t), &bytes)) fail(source, "dims " + dims + " overflow the payload size");
  // Refused before any byte is read when the samples alone pass the memory
  // limit (a header that lies, or a volume too large for this machine).
  if (bytes > memory_limit())
    fail(source, "dims " + dims + " need " + format_bytes(bytes) + " of samples, more than the memory limit of " +
                     format_bytes(memory_limit()) + " (--memory-limit raises it)");
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(g.spacing[a]) || !(g.spacing[a] > 0))
      fail(source, "spacing along axis " + std::to_string(a) + " must be finite and positive");
    if (!std::isfinite(g.origin[a])) fail(source, "origin must be finite");
  }
  for (float d : g.direction)
    if (!std::isfinite(d)) fail(source, "the direction matrix must be finite");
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

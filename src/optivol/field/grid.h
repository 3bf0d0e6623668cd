// Regular grids (survey §2.2): the View read by kernels, and the host Owner.
//
// Convention (issue 2): sample (i,j,k) sits at origin + (i,j,k)*spacing
// (vertex-centred, as VTK point data), samples are stored x fastest, and the
// medium fills exactly [origin, origin + (dims-1)*spacing]; outside it is empty.
#pragma once

#include <cstddef>
#include <cstdint>

#include "optivol/core/ray.h"
#include "optivol/core/vec.h"

namespace optivol {

enum class DType : uint8_t { U8, I16, U16, F32 };

enum class Interpolation : uint8_t { Trilinear, Nearest };

// Plain-data view of a grid of T (trivially copyable; pointers + sizes).
template <class T>
struct GridView {
  const T* data = nullptr;
  int32_t nx = 0, ny = 0, nz = 0;
  Vec3 origin;
  Vec3 spacing{1, 1, 1};
  Vec3 inv_spacing{1, 1, 1};

  OPTIVOL_HD Bbox bounds() const {
    return {origin, origin + Vec3(float(nx - 1), float(ny - 1), float(nz - 1)) * spacing};
  }
  OPTIVOL_HD size_t index(int i, int j, int k) const {
    return size_t(i) + size_t(nx) * (size_t(j) + size_t(ny) * size_t(k));
  }
  OPTIVOL_HD float at(int i, int j, int k) const { return float(data[index(i, j, k)]); }

  // Continuous voxel coordinates of a world point.
  OPTIVOL_HD Vec3 to_voxel(Vec3 p) const { return (p - origin) * inv_spacing; }

  // Trilinear reconstruction at voxel coordinates u. Callers sample inside the
  // grid box; the cell index is clamped so that points a rounding error outside
  // reuse the boundary cell (extrapolating by that rounding error).
  OPTIVOL_HD OPTIVOL_INLINE float trilinear(Vec3 u) const {
    int i, j, k;
    float fx, fy, fz;
    cell(u.x, nx, i, fx);
    cell(u.y, ny, j, fy);
    cell(u.z, nz, k, fz);
    const size_t sy = size_t(nx), sz = size_t(nx) * size_t(ny);
    const T* p = data + (size_t(i) + sy * size_t(j) + sz * size_t(k));
    const float c000 = float(p[0]), c100 = float(p[1]);
    const float c010 = float(p[sy]), c110 = float(p[sy + 1]);
    const float c001 = float(p[sz]), c101 = float(p[sz + 1]);
    const float c011 = float(p[sz + sy]), c111 = float(p[sz + sy + 1]);
    const float c00 = c000 + fx * (c100 - c000), c10 = c010 + fx * (c110 - c010);
    const float c01 = c001 + fx * (c101 - c001), c11 = c011 + fx * (c111 - c011);
    const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
    return c0 + fz * (c1 - c0);
  }

  // Nearest-sample reconstruction at voxel coordinates u.
  OPTIVOL_HD OPTIVOL_INLINE float nearest(Vec3 u) const {
    return at(round_clamp(u.x, nx), round_clamp(u.y, ny), round_clamp(u.z, nz));
  }

  template <Interpolation I>
  OPTIVOL_HD OPTIVOL_INLINE float sample(Vec3 u) const {
    if constexpr (I == Interpolation::Trilinear)
      return trilinear(u);
    else
      return nearest(u);
  }

  // Cell index i in [0, n-2] and fraction f in [0, 1] of coordinate u (clamped).
  OPTIVOL_HD static OPTIVOL_INLINE void cell(float u, int n, int& i, float& f) {
    int ii = int(u);  // truncation; u > -1 inside the box
    ii = ii < 0 ? 0 : (ii > n - 2 ? n - 2 : ii);
    i = ii;
    f = u - float(ii);
  }
  OPTIVOL_HD static OPTIVOL_INLINE int round_clamp(float u, int n) {
    int i = int(u + 0.5f);
    return i < 0 ? 0 : (i > n - 1 ? n - 1 : i);
  }
};

}  // namespace optivol

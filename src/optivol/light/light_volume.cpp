#include "optivol/light/light_volume.h"

#include <cmath>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/bulk_allocator.h"

namespace optivol {

std::vector<float> light_volume(const GridView<float>& g, const TransferFunctionView& tf, Vec3 to_light, int threads,
                                const ClipRegion* clip) {
  const int32_t n[3] = {g.nx, g.ny, g.nz};
  const size_t stride[3] = {1, size_t(g.nx), size_t(g.nx) * size_t(g.ny)};
  const size_t count = size_t(g.nx) * size_t(g.ny) * size_t(g.nz);
  check_memory("volume", "a light volume (--light-volume)", count * sizeof(float));
  std::vector<float> T(count, 1.0f);
  // The direction to the light in index units per world unit; the slice axis a
  // is its largest component, so one slice step moves at most one cell along
  // the other two axes.
  const Vec3 li = to_light * g.inv_spacing;
  const float la[3] = {std::fabs(li.x), std::fabs(li.y), std::fabs(li.z)};
  const int a = la[0] >= la[1] ? (la[0] >= la[2] ? 0 : 2) : (la[1] >= la[2] ? 1 : 2);
  if (!(la[a] > 0.0f)) return T;
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  const float s = 1.0f / la[a];  // world length of one slice step
  const float d[3] = {li.x * s, li.y * s, li.z * s};
  const int step = d[a] > 0.0f ? 1 : -1;  // toward the light
  auto value = [&](const int32_t p[3]) { return g.data[p[0] * stride[0] + p[1] * stride[1] + p[2] * stride[2]]; };
  // Bilinear reads of the field and of T in slice k at (x_b, x_c) in [0, n-1]^2.
  auto bilinear = [&](const float* data, int32_t k, float xb, float xc) {
    int32_t ib = int32_t(xb), ic = int32_t(xc);
    ib = ib < n[b] - 1 ? ib : n[b] - 2;
    ic = ic < n[c] - 1 ? ic : n[c] - 2;
    ib = ib > 0 ? ib : 0;
    ic = ic > 0 ? ic : 0;
    const float fb = n[b] > 1 ? xb - float(ib) : 0.0f, fc = n[c] > 1 ? xc - float(ic) : 0.0f;
    const size_t o = size_t(k) * stride[a] + size_t(ib) * stride[b] + size_t(ic) * stride[c];
    const size_t sb = n[b] > 1 ? stride[b] : 0, sc = n[c] > 1 ? stride[c] : 0;
    const float v0 = data[o] + fb * (data[o + sb] - data[o]);
    const float v1 = data[o + sc] + fb * (data[o + sc + sb] - data[o + sc]);
    return v0 + fc * (v1 - v0);
  };
  // The face the light enters through keeps T = 1; each further slice reads the
  // one before it.
  const int32_t first = step > 0 ? n[a] - 2 : 1, last = step > 0 ? -1 : n[a];
  for (int32_t k = first; k != last; k -= step) {
    parallel_for(size_t(n[c]), threads, [&](size_t row) {
      int32_t p[3];
      p[a] = k;
      p[c] = int32_t(row);
      for (int32_t ib = 0; ib < n[b]; ++ib) {
        p[b] = ib;
        const float tau_p = tf(value(p)).tau;
        const float qb = float(ib) + d[b], qc = float(row) + d[c];
        // The length of the step [0, len] toward the light inside the clip region.
        auto inside = [&](float len) {
          if (!clip) return len;
          float t0 = 0, t1 = len;
          const Vec3 P = g.origin + Vec3(float(p[0]), float(p[1]), float(p[2])) * g.spacing;
          return clip_ray(*clip, Ray{P, to_light}, t0, t1) ? t1 - t0 : 0.0f;
        };
        float Tp;
        if (qb >= 0.0f && qb <= float(n[b] - 1) && qc >= 0.0f && qc <= float(n[c] - 1)) {
          const int32_t kq = k + step;
          const float tau_q = tf(bilinear(g.data, kq, qb, qc)).tau;
          Tp = bilinear(T.data(), kq, qb, qc) * std::exp(-0.5f * (tau_p + tau_q) * inside(s));
        } else {
          // The step leaves through a side face: only its part inside the grid
          // holds medium (first order: tau(p) over that part).
          float f = 1.0f;
          if (d[b] > 0.0f) f = std::fmin(f, (float(n[b] - 1) - float(ib)) / d[b]);
          if (d[b] < 0.0f) f = std::fmin(f, float(ib) / -d[b]);
          if (d[c] > 0.0f) f = std::fmin(f, (float(n[c] - 1) - float(row)) / d[c]);
          if (d[c] < 0.0f) f = std::fmin(f, float(row) / -d[c]);
          Tp = std::exp(-tau_p * inside(f * s));
        }
        T[size_t(p[0]) * stride[0] + size_t(p[1]) * stride[1] + size_t(p[2]) * stride[2]] = Tp;
      }
    });
  }
  return T;
}

}  // namespace optivol

#include "optivol/integrate/preintegration.h"

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"

namespace optivol {

PreintegrationTable::PreintegrationTable(const TransferFunction& tf, float f_lo, float f_hi, float l_max, int n, int nl,
                                         int threads)
    : m_n(n), m_nl(nl), m_f_lo(f_lo), m_f_hi(f_hi), m_l_max(l_max) {
  if (n < 2 || n > 1024) fail("preint_size", "the pre-integration table needs 2 to 1024 scalar samples");
  if (nl < 2 || nl > 1024) fail("preint_lengths", "the pre-integration table needs 2 to 1024 length samples");
  if (!(f_hi > f_lo)) m_f_hi = f_hi = f_lo + 1.0f;  // constant field: any range holds it
  if (!(l_max > 0)) fail("preint", "the mesh has no tet with a positive edge length");
  m_data.assign(size_t(n) * size_t(n) * size_t(nl) * 4, 0.0f);
  const TransferFunctionView v = tf.view();
  const float df = (f_hi - f_lo) / float(n - 1), dl = l_max / float(nl - 1);
  auto at = [&](int i, int j, int l) {
    return &m_data[((size_t(i) * size_t(n) + size_t(j)) * size_t(nl) + size_t(l)) * 4];
  };
  auto f_of = [&](int i) { return f_lo + df * float(i); };
  // Layer 0: no length, nothing emitted, T = 1. Layer 1: exact.
  parallel_for(size_t(n), threads, [&](size_t i) {
    for (int j = 0; j < n; ++j) {
      at(int(i), j, 0)[3] = 1.0f;
      Accum a;
      linear_segment(v, dl, f_of(int(i)), f_of(j), a);
      float* p = at(int(i), j, 1);
      p[0] = a.L.x, p[1] = a.L.y, p[2] = a.L.z, p[3] = a.T;
    }
  });
  // Layer k + 1 from layer k (front part, interpolated in its back scalar) and
  // layer 1 (back part, interpolated in its front scalar).
  for (int k = 1; k + 1 < nl; ++k) {
    const float frac = float(k) / float(k + 1);
    parallel_for(size_t(n), threads, [&](size_t ii) {
      const int i = int(ii);
      for (int j = 0; j < n; ++j) {
        const float u = float(i) + float(j - i) * frac;  // index of s
        int u0 = int(u);
        if (u0 > n - 2) u0 = n - 2;
        const float w = u - float(u0);
        const float* f0 = at(i, u0, k);
        const float* f1 = at(i, u0 + 1, k);
        const float* b0 = at(u0, j, 1);
        const float* b1 = at(u0 + 1, j, 1);
        float front[4], back[4];
        for (int c = 0; c < 4; ++c) {
          front[c] = (1 - w) * f0[c] + w * f1[c];
          back[c] = (1 - w) * b0[c] + w * b1[c];
        }
        float* p = at(i, j, k + 1);
        for (int c = 0; c < 3; ++c) p[c] = front[c] + front[3] * back[c];
        p[3] = front[3] * back[3];
      }
    });
  }
}

PreintegratedView PreintegrationTable::view() const {
  PreintegratedView v;
  v.data = m_data.data();
  v.n = m_n;
  v.nl = m_nl;
  v.f_lo = m_f_lo;
  v.inv_df = float(m_n - 1) / (m_f_hi - m_f_lo);
  v.l_max = m_l_max;
  v.inv_dl = float(m_nl - 1) / m_l_max;
  return v;
}

}  // namespace optivol

// Empty-space skipping (issue 2 §6): a coarse grid of macrocells, each covering
// kMacro^3 voxel cells, marked empty when the transfer function gives tau = 0
// and C = 0 over the macrocell's whole value range. Any point inside a cell
// interpolates (trilinear or nearest) from that macrocell's vertices only
// (cubic filters: from a halo around them, with a widened range), so
// an empty macrocell contributes exactly E = 0, T = 1 and skipping it leaves
// the image unchanged.
#pragma once

#include <cstdint>
#include <vector>

#include "optivol/core/ray.h"

namespace optivol {

constexpr int kMacroShift = 2;
constexpr int kMacro = 1 << kMacroShift;

struct MacrocellView {
  const uint8_t* empty = nullptr;  // 1 = skip
  int32_t mx = 0, my = 0, mz = 0;
  // Voxel-space box around every non-empty macrocell (lo > hi when all are
  // empty): rays are clipped to it before the DDA.
  Bbox occupied{{0, 0, 0}, {-1, -1, -1}};

  OPTIVOL_HD OPTIVOL_INLINE int32_t cell_of(float u, int32_t m) const {
    int32_t c = int32_t(u) >> kMacroShift;
    return c < 0 ? 0 : (c >= m ? m - 1 : c);
  }
};

// The empty mask of one classification (a TF, a 2D TF, a set of
// isovalues) over a Macrocells' ranges, without a copy of the ranges
// (Macrocells::classify keeps one beside its ranges): what a
// renderer caches per TF, so that a frame with an unchanged TF touches
// nothing that grows with the volume. Built by for_each(n, fn) over the
// z-layers (in parallel: each layer writes its own cells and its own bounds,
// reduced after).
class EmptyMask {
 public:
  EmptyMask() = default;
  // `r` a Macrocells (its grid size and per-macrocell ranges).
  template <class Ranges, class Pred, class ForEach>
  EmptyMask(const Ranges& r, Pred is_zero, ForEach for_each)
      : m_mx(r.mx()), m_my(r.my()), m_mz(r.mz()), m_empty(r.size()) {
    struct Bounds {
      int32_t lo[3] = {1 << 30, 1 << 30, 1 << 30}, hi[3] = {-1, -1, -1};
    };
    std::vector<Bounds> layer(size_t(m_mz > 0 ? m_mz : 0));
    const std::vector<float>& lo = r.lo();
    const std::vector<float>& hi = r.hi();
    for_each(size_t(m_mz), [&](size_t c) {
      Bounds& bd = layer[c];
      for (int32_t b = 0; b < m_my; ++b)
        for (int32_t a = 0; a < m_mx; ++a) {
          const size_t i = size_t(a) + size_t(m_mx) * (size_t(b) + size_t(m_my) * c);
          m_empty[i] = is_zero(lo[i], hi[i]) ? 1 : 0;
          if (!m_empty[i]) {
            const int32_t q[3] = {a, b, int32_t(c)};
            for (int k = 0; k < 3; ++k) {
              bd.lo[k] = q[k] < bd.lo[k] ? q[k] : bd.lo[k];
              bd.hi[k] = q[k] > bd.hi[k] ? q[k] : bd.hi[k];
            }
          }
        }
    });
    Bounds all;
    for (const Bounds& bd : layer)
      for (int k = 0; k < 3; ++k) {
        all.lo[k] = bd.lo[k] < all.lo[k] ? bd.lo[k] : all.lo[k];
        all.hi[k] = bd.hi[k] > all.hi[k] ? bd.hi[k] : all.hi[k];
      }
    if (all.hi[0] >= 0)
      m_occupied = {
          Vec3(float(all.lo[0] * kMacro), float(all.lo[1] * kMacro), float(all.lo[2] * kMacro)),
          Vec3(float((all.hi[0] + 1) * kMacro), float((all.hi[1] + 1) * kMacro), float((all.hi[2] + 1) * kMacro))};
    chessboard_distances();
  }
  MacrocellView view() const { return {m_empty.data(), m_mx, m_my, m_mz, m_occupied}; }

 private:
  // Each empty cell's byte becomes its chessboard (L-infinity) distance, in
  // cells, to the nearest non-empty cell, saturated at 255 (0: non-empty;
  // every non-zero byte still reads as empty): every cell within distance
  // d - 1 of a cell of distance d is empty, which walk_macrocells uses to
  // leap. Two raster passes of the 26-neighbour chamfer with unit weights,
  // exact for this metric (Rosenfeld & Pfaltz 1966).
  void chessboard_distances() {
    const int32_t nx = m_mx, ny = m_my, nz = m_mz;
    if (nx <= 0 || ny <= 0 || nz <= 0) return;
    for (uint8_t& e : m_empty) e = e ? 255 : 0;
    auto at = [&](int32_t a, int32_t b, int32_t c) -> uint8_t& {
      return m_empty[size_t(a) + size_t(nx) * (size_t(b) + size_t(ny) * size_t(c))];
    };
    auto pass = [&](int32_t s) {  // s = 1: forward, -1: backward
      const int32_t c0 = s > 0 ? 0 : nz - 1, c1 = s > 0 ? nz : -1;
      const int32_t b0 = s > 0 ? 0 : ny - 1, b1 = s > 0 ? ny : -1;
      const int32_t a0 = s > 0 ? 0 : nx - 1, a1 = s > 0 ? nx : -1;
      for (int32_t c = c0; c != c1; c += s)
        for (int32_t b = b0; b != b1; b += s)
          for (int32_t a = a0; a != a1; a += s) {
            uint8_t& d = at(a, b, c);
            if (d == 0) continue;
            int32_t m = d;
            // The 13 neighbours before this cell in the pass's raster order.
            for (int32_t dc = -1; dc <= 0; ++dc)
              for (int32_t db = -1; db <= 1; ++db)
                for (int32_t da = -1; da <= 1; ++da) {
                  if (dc == 0 && (db > 0 || (db == 0 && da >= 0))) continue;
                  const int32_t qa = a + s * da, qb = b + s * db, qc = c + s * dc;
                  if (qa < 0 || qb < 0 || qc < 0 || qa >= nx || qb >= ny || qc >= nz) continue;
                  const int32_t q = at(qa, qb, qc) + 1;
                  m = q < m ? q : m;
                }
            d = uint8_t(m > 255 ? 255 : m);
          }
    };
    pass(1);
    pass(-1);
  }
  int32_t m_mx = 0, m_my = 0, m_mz = 0;
  std::vector<uint8_t> m_empty;
  Bbox m_occupied{{0, 0, 0}, {-1, -1, -1}};
};

// Host owner: per-macrocell value ranges, and the empty mask for one classification.
class Macrocells {
 public:
  Macrocells() = default;
  // Ranges of values over each macrocell's vertices (a macrocell covers vertices
  // kMacro*c .. kMacro*(c+1) inclusive along each axis). `value(i)` reads
  // sample i; `for_each(n, fn)` runs fn(0..n-1), possibly in parallel (one call
  // per z-layer of macrocells, each writing only its own layer).
  // For reconstructions reading beyond the cell (grid.h's cubic filters),
  // `halo` widens the vertex range by that many samples on each side and
  // `overshoot` k widens the value range to [lo - k (hi - lo), hi + k (hi - lo)].
  template <class Sampler, class ForEach>
  Macrocells(int nx, int ny, int nz, Sampler value, ForEach for_each, int halo = 0, float overshoot = 0.0f) {
    auto cells = [](int n) { return (n - 1 + kMacro - 1) / kMacro; };
    m_mx = cells(nx);
    m_my = cells(ny);
    m_mz = cells(nz);
    m_lo.assign(size_t(m_mx) * m_my * m_mz, 3.0e38f);
    m_hi.assign(m_lo.size(), -3.0e38f);
    for_each(size_t(m_mz), [&](size_t c) {
      auto lo_of = [halo](int c0) { return c0 - halo > 0 ? c0 - halo : 0; };
      auto hi_of = [halo](int c0, int n) { return c0 + kMacro + halo < n - 1 ? c0 + kMacro + halo : n - 1; };
      const int k0 = lo_of(int(c) * kMacro), k1 = hi_of(int(c) * kMacro, nz);
      for (int b = 0; b < m_my; ++b)
        for (int a = 0; a < m_mx; ++a) {
          const int j0 = lo_of(b * kMacro), j1 = hi_of(b * kMacro, ny);
          const int i0 = lo_of(a * kMacro), i1 = hi_of(a * kMacro, nx);
          float lo = 3.0e38f, hi = -3.0e38f;
          for (int k = k0; k <= k1; ++k)
            for (int j = j0; j <= j1; ++j) {
              const size_t row = size_t(nx) * (size_t(j) + size_t(ny) * size_t(k));
              for (int i = i0; i <= i1; ++i) {
                const float v = value(row + size_t(i));
                lo = v < lo ? v : lo;
                hi = v > hi ? v : hi;
              }
            }
          const size_t m = size_t(a) + size_t(m_mx) * (size_t(b) + size_t(m_my) * c);
          m_lo[m] = lo - overshoot * (hi - lo);
          m_hi[m] = hi + overshoot * (hi - lo);
        }
    });
  }
  // Marks empty every macrocell for which is_zero(lo, hi) holds.
  template <class Pred>
  void classify(Pred is_zero) {
    m_mask = EmptyMask(*this, is_zero, [](size_t n, auto&& fn) {
      for (size_t c = 0; c < n; ++c) fn(c);
    });
  }
  // Per-macrocell value ranges (x fastest) and the macrocell grid's size.
  const std::vector<float>& lo() const { return m_lo; }
  const std::vector<float>& hi() const { return m_hi; }
  int32_t mx() const { return m_mx; }
  int32_t my() const { return m_my; }
  int32_t mz() const { return m_mz; }
  // The last classification's mask (no mask data before any).
  MacrocellView view() const {
    MacrocellView v = m_mask.view();
    v.mx = m_mx;
    v.my = m_my;
    v.mz = m_mz;
    return v;
  }
  size_t size() const { return m_lo.size(); }
  // The value range of the whole grid.
  float lo_min() const {
    float m = 3.0e38f;
    for (float x : m_lo) m = x < m ? x : m;
    return m;
  }
  float hi_max() const {
    float m = -3.0e38f;
    for (float x : m_hi) m = x > m ? x : m;
    return m;
  }

 private:
  int32_t m_mx = 0, m_my = 0, m_mz = 0;
  std::vector<float> m_lo, m_hi;
  EmptyMask m_mask;
};

}  // namespace optivol

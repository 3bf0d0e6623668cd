// Empty-space skipping (issue 2 §6): a coarse grid of macrocells, each covering
// kMacro^3 voxel cells, marked empty when the transfer function gives tau = 0
// and C = 0 over the macrocell's whole value range. Any point inside a cell
// interpolates (trilinear or nearest) from that macrocell's vertices only
// (cubic filters: from a halo around them, with a widened range), so
// an empty macrocell contributes exactly E = 0, T = 1 and skipping it leaves
// the image unchanged.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>
#include <type_traits>
#include <vector>

#include "optivol/bulk_allocator.h"
#include "optivol/core/ray.h"

namespace optivol {

constexpr int kMacroShift = 2;
// The cap of the empty mask's distances (EmptyMask): a leap crosses at most
// kLeapCap - 2 cells beyond the current one.
constexpr uint8_t kLeapCap = 8;
constexpr int kMacro = 1 << kMacroShift;

struct MacrocellView {
  const uint8_t* empty = nullptr;  // 1 = skip
  int32_t mx = 0, my = 0, mz = 0;
  // Voxel-space box around every non-empty macrocell (lo > hi when all are
  // empty): rays are clipped to it before the DDA.
  Bbox occupied{{0, 0, 0}, {-1, -1, -1}};
  // The shell (EmptyMask::shell): voxel-space boxes that every ray meeting a
  // non-empty macrocell meets too; null when not built.
  const Bbox* shell = nullptr;
  int32_t nshell = 0;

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
    for_each(size_t(m_mz), [&](size_t c) {
      Bounds& bd = layer[c];
      // Neighbouring macrocells often have the same range (air, a constant
      // background): the last answer is reused for an equal one.
      float last_lo = 0, last_hi = -1;
      bool last = false;
      for (int32_t b = 0; b < m_my; ++b)
        for (int32_t a = 0; a < m_mx; ++a) {
          const size_t i = size_t(a) + size_t(m_mx) * (size_t(b) + size_t(m_my) * c);
          const float lo = r.lo(i), hi = r.hi(i);
          if (!(lo == last_lo && hi == last_hi)) {
            last_lo = lo, last_hi = hi;
            last = is_zero(last_lo, last_hi);
          }
          m_empty[i] = last ? 1 : 0;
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
    chessboard_distances(for_each);
    build_shell(for_each);
  }
  MacrocellView view() const {
    return {m_empty.data(), m_mx, m_my, m_mz, m_occupied, m_shell.data(), int32_t(m_shell.size())};
  }
  // The shell of the non-empty macrocells, for culling pixels (render/
  // camera.h, PixelCoverage): the macrocells grouped into bricks of
  // shell_brick()^3, and for each row of bricks that are non-empty and have
  // an empty or missing brick among their 26 neighbours (the boundary of the
  // union of non-empty bricks), one voxel-space box. A ray that meets a
  // non-empty macrocell at t >= 0 meets the union U of non-empty bricks, and
  // meets its boundary there: from outside U it enters U through a boundary
  // brick (the points just before the entry lie in an empty brick or outside
  // the grid, touching the brick entered); from inside U it leaves through
  // one, or ends at the grid's box, whose bricks are boundary bricks. So no
  // ray that misses every shell box meets a non-empty macrocell. The brick
  // side doubles until the shell has at most kMaxShell boxes, which bounds
  // the per-frame projection (the cost of a frame stays with its pixels).
  static constexpr size_t kMaxShell = 2048;
  const std::vector<Bbox>& shell() const { return m_shell; }
  int32_t shell_brick() const { return m_brick; }

 private:
  // Each empty cell's byte becomes its chessboard (L-infinity) distance, in
  // cells, to the nearest non-empty cell, capped at kLeapCap (0: non-empty;
  // every non-zero byte still reads as empty): every cell within distance
  // d - 1 of a cell of distance d is empty, which walk_macrocells uses to
  // leap. The distance is separable, d = min over k' of max(|k - k'|,
  // min over j' of max(|j - j'|, d_x)), with d_x the distance along the row:
  // one pass per axis (x by two sweeps per row; y and z as the minimum over
  // the 2 kLeapCap + 1 cells of a window, whole rows at a time, so the loops
  // vectorize), each parallel over the z-layers (x and y) or the y-rows (z).
  // Capping each pass at kLeapCap gives the capped distance: a term from
  // beyond the window is at least kLeapCap + 1.
  template <class ForEach>
  void chessboard_distances(ForEach for_each) {
    const int32_t nx = m_mx, ny = m_my, nz = m_mz;
    if (nx <= 0 || ny <= 0 || nz <= 0) return;
    const size_t sy = size_t(nx), sz = size_t(nx) * size_t(ny), n = m_empty.size();
    constexpr int32_t C = kLeapCap;
    std::vector<uint8_t, BulkAllocator<uint8_t>> a(n);  // every byte written
    uint8_t* d = m_empty.data();
    // x: the distance along the row, forward then backward sweeps.
    for_each(size_t(nz), [&](size_t c) {
      for (int32_t j = 0; j < ny; ++j) {
        uint8_t* p = d + sy * size_t(j) + sz * c;
        uint8_t run = C;
        for (int32_t i = 0; i < nx; ++i) {
          run = p[i] ? uint8_t(run < C ? run + 1 : C) : 0;
          p[i] = run;
        }
        run = C;
        for (int32_t i = nx - 1; i >= 0; --i) {
          run = p[i] == 0 ? 0 : uint8_t(run < C ? run + 1 : C);
          p[i] = p[i] < run ? p[i] : run;
        }
      }
    });
    // One windowed pass: out = min over |o| <= C of max(|o|, in at offset o
    // rows of `stride` bytes), for the `len` rows along the axis.
    auto window = [&](const uint8_t* in, uint8_t* out, size_t stride, int32_t len, int32_t at, size_t width) {
      uint8_t* __restrict q = out + stride * size_t(at);
      for (size_t i = 0; i < width; ++i) q[i] = in[stride * size_t(at) + i];
      for (int32_t o = 1; o <= C; ++o) {
        const uint8_t w = uint8_t(o);
        for (int32_t r : {at - o, at + o}) {
          if (r < 0 || r >= len) continue;
          const uint8_t* __restrict p = in + stride * size_t(r);
          for (size_t i = 0; i < width; ++i) {
            const uint8_t v = p[i] > w ? p[i] : w;
            q[i] = v < q[i] ? v : q[i];
          }
        }
      }
    };
    // y into a (per z-layer), then z back into the mask (per row of y).
    for_each(size_t(nz), [&](size_t c) {
      for (int32_t j = 0; j < ny; ++j) window(d + sz * c, a.data() + sz * c, sy, ny, j, sy);
    });
    for_each(size_t(ny), [&](size_t j) {
      for (int32_t k = 0; k < nz; ++k) window(a.data() + sy * j, d + sy * j, sz, nz, k, sy);
    });
  }
  template <class ForEach>
  void build_shell(ForEach for_each) {
    const int32_t nx = m_mx, ny = m_my, nz = m_mz;
    if (nx <= 0 || ny <= 0 || nz <= 0 || !(m_occupied.lo.x <= m_occupied.hi.x)) return;
    // Brick side: at most about 32768 bricks to start with.
    const double cells = double(nx) * double(ny) * double(nz);
    int32_t bs = 0;  // the brick side is b = 2^bs macrocells
    while (double(1 << (3 * bs)) * 32768.0 < cells) ++bs;
    for (;; ++bs) {
      const int32_t b = 1 << bs;
      const int32_t bx = (nx + b - 1) / b, by = (ny + b - 1) / b, bz = (nz + b - 1) / b;
      const size_t sy = size_t(bx), sz = size_t(bx) * size_t(by);
      // Occupancy of the bricks, per z-layer of bricks.
      std::vector<uint8_t> occ(sz * size_t(bz), 0);
      for_each(size_t(bz), [&](size_t kb) {
        const int32_t k1 = int32_t(kb + 1) * b < nz ? int32_t(kb + 1) * b : nz;
        for (int32_t k = int32_t(kb) * b; k < k1; ++k)
          for (int32_t j = 0; j < ny; ++j) {
            const uint8_t* row = m_empty.data() + size_t(nx) * (size_t(j) + size_t(ny) * size_t(k));
            uint8_t* o = occ.data() + sy * size_t(j >> bs) + sz * kb;
            for (int32_t i = 0; i < nx; ++i) o[i >> bs] |= uint8_t(row[i] == 0);
          }
      });
      auto on = [&](int32_t i, int32_t j, int32_t k) {
        if (i < 0 || j < 0 || k < 0 || i >= bx || j >= by || k >= bz) return false;
        return occ[size_t(i) + sy * size_t(j) + sz * size_t(k)] != 0;
      };
      auto boundary = [&](int32_t i, int32_t j, int32_t k) {
        for (int32_t dk = -1; dk <= 1; ++dk)
          for (int32_t dj = -1; dj <= 1; ++dj)
            for (int32_t di = -1; di <= 1; ++di)
              if (!on(i + di, j + dj, k + dk)) return true;
        return false;
      };
      std::vector<Bbox> shell;
      bool over = false;
      const float edge = float(b * kMacro);
      auto cap = [](float v, int32_t m) { return v < float(m * kMacro) ? v : float(m * kMacro); };
      for (int32_t k = 0; k < bz && !over; ++k)
        for (int32_t j = 0; j < by && !over; ++j)
          for (int32_t i = 0; i < bx; ++i) {
            if (!on(i, j, k) || !boundary(i, j, k)) continue;
            int32_t e = i + 1;  // the row of boundary bricks from i
            while (e < bx && on(e, j, k) && boundary(e, j, k)) ++e;
            shell.push_back(
                {Vec3(float(i) * edge, float(j) * edge, float(k) * edge),
                 Vec3(cap(float(e) * edge, nx), cap(float(j + 1) * edge, ny), cap(float(k + 1) * edge, nz))});
            i = e - 1;
            if (shell.size() > kMaxShell) {
              over = true;
              break;
            }
          }
      if (!over || (bx == 1 && by == 1 && bz == 1)) {
        m_shell = std::move(shell);
        m_brick = b;
        return;
      }
    }
  }
  int32_t m_mx = 0, m_my = 0, m_mz = 0;
  std::vector<uint8_t, BulkAllocator<uint8_t>> m_empty;  // every byte written
  Bbox m_occupied{{0, 0, 0}, {-1, -1, -1}};
  std::vector<Bbox> m_shell;
  int32_t m_brick = 0;
};

// Per-macrocell value ranges as Macrocells stores them: floats, or (integer
// samples of 16 bits or fewer, without halo or overshoot) 16-bit offsets
// from `offset`, which give the same floats exactly (integers below 2^24).
// Null: no ranges.
struct RangeView {
  const float* lo_f = nullptr;
  const float* hi_f = nullptr;
  const uint16_t* lo_q = nullptr;
  const uint16_t* hi_q = nullptr;
  float offset = 0;
  OPTIVOL_HD OPTIVOL_INLINE bool valid() const { return lo_f != nullptr || lo_q != nullptr; }
  OPTIVOL_HD OPTIVOL_INLINE float lo(size_t i) const { return lo_q ? float(lo_q[i]) + offset : lo_f[i]; }
  OPTIVOL_HD OPTIVOL_INLINE float hi(size_t i) const { return hi_q ? float(hi_q[i]) + offset : hi_f[i]; }
};

// The offset from which a sample type's values fit 16 bits (Macrocells'
// compact ranges): uint8 and uint16 0, int16 -32768; none for other types.
template <class T>
std::optional<float> compact_range_offset() {
  if constexpr (std::is_integral_v<T> && sizeof(T) <= 2)
    return std::is_signed_v<T> ? float(-(1 << (8 * sizeof(T) - 1))) : 0.0f;
  else
    return std::nullopt;
}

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
  // With `compact` (compact_range_offset: every value an integer v with
  // v - *compact in [0, 65535]) and no halo or overshoot, the ranges are
  // kept as 16-bit offsets, 4 bytes per macrocell instead of 8 (issue 13:
  // ch2better's 0.55 M macrocells in 2.2 MB instead of 8.4 MB of huge
  // pages, a 1024^3 volume's 16.8 M in 67 MB instead of 134 MB).
  template <class Sampler, class ForEach>
  Macrocells(int nx, int ny, int nz, Sampler value, ForEach for_each, int halo = 0, float overshoot = 0.0f,
             std::optional<float> compact = std::nullopt) {
    auto cells = [](int n) { return (n - 1 + kMacro - 1) / kMacro; };
    m_mx = cells(nx);
    m_my = cells(ny);
    m_mz = cells(nz);
    m_n = size_t(m_mx) * m_my * m_mz;
    const bool q = compact && halo == 0 && overshoot == 0.0f;
    m_offset = q ? *compact : 0.0f;
    // Not filled first: the loop below writes every macrocell, in parallel
    // (a serial fill would page-fault the whole array on one thread).
    if (q) {
      m_lo16.resize(m_n);
      m_hi16.resize(m_n);
    } else {
      m_lo.resize(m_n);
      m_hi.resize(m_n);
    }
    // Per layer of macrocells (z) and row of them (y): the minimum and the
    // maximum of each column i over the rows the macrocells cover, as whole
    // rows (loops the compiler vectorizes), then over each macrocell's
    // columns; the same vertex sets as one macrocell at a time, in a tenth
    // of the time.
    auto lo_of = [halo](int c0) { return c0 - halo > 0 ? c0 - halo : 0; };
    auto hi_of = [halo](int c0, int n) { return c0 + kMacro + halo < n - 1 ? c0 + kMacro + halo : n - 1; };
    for_each(size_t(m_mz), [&](size_t c) {
      std::vector<float> col_lo(static_cast<size_t>(nx)), col_hi(static_cast<size_t>(nx));
      float* __restrict cl = col_lo.data();
      float* __restrict ch = col_hi.data();
      const int k0 = lo_of(int(c) * kMacro), k1 = hi_of(int(c) * kMacro, nz);
      for (int b = 0; b < m_my; ++b) {
        const int j0 = lo_of(b * kMacro), j1 = hi_of(b * kMacro, ny);
        for (int i = 0; i < nx; ++i) cl[i] = 3.0e38f, ch[i] = -3.0e38f;
        for (int k = k0; k <= k1; ++k)
          for (int j = j0; j <= j1; ++j) {
            const size_t row = size_t(nx) * (size_t(j) + size_t(ny) * size_t(k));
            for (int i = 0; i < nx; ++i) {
              const float v = value(row + size_t(i));
              cl[i] = v < cl[i] ? v : cl[i];
              ch[i] = v > ch[i] ? v : ch[i];
            }
          }
        for (int a = 0; a < m_mx; ++a) {
          const int i0 = lo_of(a * kMacro), i1 = hi_of(a * kMacro, nx);
          float lo = 3.0e38f, hi = -3.0e38f;
          for (int i = i0; i <= i1; ++i) {
            lo = cl[i] < lo ? cl[i] : lo;
            hi = ch[i] > hi ? ch[i] : hi;
          }
          const size_t m = size_t(a) + size_t(m_mx) * (size_t(b) + size_t(m_my) * c);
          if (q) {
            m_lo16[m] = uint16_t(lo - m_offset);
            m_hi16[m] = uint16_t(hi - m_offset);
          } else {
            m_lo[m] = lo - overshoot * (hi - lo);
            m_hi[m] = hi + overshoot * (hi - lo);
          }
        }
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
  RangeView ranges() const {
    RangeView r;
    if (compact())
      r.lo_q = m_lo16.data(), r.hi_q = m_hi16.data(), r.offset = m_offset;
    else if (m_n > 0)
      r.lo_f = m_lo.data(), r.hi_f = m_hi.data();
    return r;
  }
  // (RangeView's decoding, the one rule for both kinds.)
  float lo(size_t i) const { return ranges().lo(i); }
  float hi(size_t i) const { return ranges().hi(i); }
  // The ranges' bytes, and whether they are kept as 16-bit offsets.
  size_t range_bytes() const { return m_lo.size() * 8 + m_lo16.size() * 4; }
  bool compact() const { return !m_lo16.empty(); }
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
  size_t size() const { return m_n; }
  // The value range of the whole grid.
  float lo_min() const {
    const RangeView r = ranges();
    float m = 3.0e38f;
    for (size_t i = 0; i < m_n; ++i) m = r.lo(i) < m ? r.lo(i) : m;
    return m;
  }
  float hi_max() const {
    const RangeView r = ranges();
    float m = -3.0e38f;
    for (size_t i = 0; i < m_n; ++i) m = r.hi(i) > m ? r.hi(i) : m;
    return m;
  }

 private:
  int32_t m_mx = 0, m_my = 0, m_mz = 0;
  size_t m_n = 0;
  float m_offset = 0;
  std::vector<float, BulkAllocator<float>> m_lo, m_hi;            // float ranges
  std::vector<uint16_t, BulkAllocator<uint16_t>> m_lo16, m_hi16;  // or compact ones
  EmptyMask m_mask;
};

}  // namespace optivol

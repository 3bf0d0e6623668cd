// CPU packet kernel for the most common grid configuration: post-
// classification of float32 or integer samples, trilinear reconstruction,
// front to back. It integrates the same lattice as march_grid
// (traverse/grid_march.h), with its own empty-space walk
// (integrate_walk_packets), and takes 16 consecutive samples of a ray at
// once: positions, trilinear
// reconstruction (gathers), the transfer function (gathers into its piece
// table) and the segment scheme run in SIMD lanes, and the compositing too
// (a prefix product of the transmittances), the packet where early
// termination stops the ray up to the segment where the scalar estimator
// stops. The formulas are the scalar ones: the schemes'
// `lanes` functions and the same exponentials (math/exp.h).
#pragma once

#include <cstdint>
#include <type_traits>

#include "optivol/backend/cpu/simd.h"
#include "optivol/field/gradient.h"
#include "optivol/field/grid.h"
#include "optivol/light/shade_lanes.h"
#include "optivol/medium/grid_medium.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render/camera.h"
#include "optivol/render/composite.h"
#include "optivol/traverse/grid_march.h"

namespace optivol {

using PL = Lanes<V16f>;

// The cells and fractions of 16 voxel positions (same clamping as
// GridView::cell): b is the index of each cell's first corner.
struct CellLanes {
  V16i b;
  V16i i, j, k;  // the first corner's indices
  V16f fx, fy, fz;
};
OPTIVOL_INLINE CellLanes cell_lanes(int32_t nx, int32_t ny, int32_t nz, V16f ux, V16f uy, V16f uz) {
  auto cell = [](V16f u, int32_t n, V16i& i, V16f& f) {
    V16i ii = PL::trunc(u);
    ii = ii < 0 ? PL::splat_i(0) : ii;
    ii = ii > n - 2 ? PL::splat_i(n - 2) : ii;
    i = ii;
    f = u - PL::to_float(ii);
  };
  CellLanes c;
  cell(ux, nx, c.i, c.fx);
  cell(uy, ny, c.j, c.fy);
  cell(uz, nz, c.k, c.fz);
  c.b = c.i + c.j * nx + c.k * (nx * ny);
  return c;
}

#if defined(__AVX512F__)
// One 128-bit load(l) for each of lanes first..first+3, as one register.
template <class Load>
OPTIVOL_INLINE __m512i four_lanes(Load&& load, int first) {
  __m512i z = _mm512_castsi128_si512(load(first));
  z = _mm512_inserti32x4(z, load(first + 1), 1);
  z = _mm512_inserti32x4(z, load(first + 2), 2);
  return _mm512_inserti32x4(z, load(first + 3), 3);
}
// Lanes 0-7 of a then 0-7 of b (join_lo), or lanes 8-15 of each (join_hi).
OPTIVOL_INLINE __m512 join_lo(__m512 a, __m512 b) {
  return _mm512_permutex2var_ps(a, _mm512_set_epi32(23, 22, 21, 20, 19, 18, 17, 16, 7, 6, 5, 4, 3, 2, 1, 0), b);
}
OPTIVOL_INLINE __m512 join_hi(__m512 a, __m512 b) {
  return _mm512_permutex2var_ps(a, _mm512_set_epi32(31, 30, 29, 28, 27, 26, 25, 24, 15, 14, 13, 12, 11, 10, 9, 8), b);
}
// Elements o and o + 1 after each lane's first corner bi[l], of 4-byte
// elements p (floats or codes, as bits): one 8-byte load per lane (gathers
// cost about as much per instruction as 8 such loads), four lanes to a
// register, 128 bits each; two rounds of permutes separate the two.
OPTIVOL_INLINE void word_pairs(const uint32_t* p, const int32_t* bi, int32_t o, __m512& w0, __m512& w1) {
  const __m512i pick4 = _mm512_set_epi32(29, 25, 21, 17, 13, 9, 5, 1, 28, 24, 20, 16, 12, 8, 4, 0);
  auto load = [&](int l) { return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p + (size_t(bi[l]) + size_t(o)))); };
  __m512 q[4];
  for (int r = 0; r < 4; ++r) q[r] = _mm512_castsi512_ps(four_lanes(load, 4 * r));
  // Element o of lanes 0-7, then o + 1 of lanes 0-7; the same for 8-15.
  const __m512 t01 = _mm512_permutex2var_ps(q[0], pick4, q[1]), t23 = _mm512_permutex2var_ps(q[2], pick4, q[3]);
  w0 = join_lo(t01, t23);
  w1 = join_hi(t01, t23);
}
#endif

// The 8 corners of the cells c (first corners b; x-neighbours adjacent) of
// samples p, as floats. Lanes off in `m` may read their (valid, clamped)
// cells like the others; interpolate_lanes clears them.
struct CornerLanes {
  V16f c000, c100, c010, c110, c001, c101, c011, c111;
};
template <class T>
OPTIVOL_INLINE CornerLanes corner_lanes(const GridView<T>& g, const CellLanes& c, V16i m) {
  const T* p = g.data;
  const int32_t sy = g.nx, sz = g.nx * g.ny;
  CornerLanes k;
#if defined(__AVX512F__)
  // Lanes off in m read their (valid, clamped) cells like the others.
  (void)m;
  // float32: x-neighbours are adjacent, so each lane loads the pair as one
  // 8-byte load (word_pairs). Integer samples, converted in registers (no
  // float copy of the volume): one 32-bit gather per x-pair. 16-bit samples:
  // the word at element b + o is exactly the pair (b + o + 1 is the cell's own
  // corner, inside the volume). 8-bit samples: the word holds the pair and two
  // more bytes, so the address is clamped to the volume's last word and the
  // pair shifted into place, and no load reads past the samples' end (a
  // mapped file's last page). (Integer arithmetic in the vector extension's
  // operators: GCC 12's AVX-512 shift and convert intrinsics warn
  // -Wmaybe-uninitialized.)
  using V16u = uint32_t __attribute__((vector_size(64)));
  [[maybe_unused]] alignas(64) int32_t bi[16];
  if constexpr (std::is_same_v<T, float>)
    _mm512_store_si512(reinterpret_cast<__m512i*>(bi), reinterpret_cast<__m512i>(c.b));
  auto gather = [&](V16i at) {
    const __m512i i = reinterpret_cast<__m512i>(at);
    return reinterpret_cast<V16u>(
        _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), __mmask16(0xffff), i, p, int(sizeof(T))));
  };
  auto pair = [&](int32_t o, V16f& x0, V16f& x1) {
    if constexpr (std::is_same_v<T, float>) {
      __m512 a, b;
      word_pairs(reinterpret_cast<const uint32_t*>(p), bi, o, a, b);
      x0 = reinterpret_cast<V16f>(a);
      x1 = reinterpret_cast<V16f>(b);
    } else {
      const V16i at = c.b + o;
      V16i lo, hi;
      if constexpr (sizeof(T) == 1) {
        const int32_t last = g.nx * g.ny * g.nz - 4;
        const V16i a = at < last ? at : PL::splat_i(last);
        const V16u w = gather(a) >> reinterpret_cast<V16u>((at - a) * 8);
        lo = reinterpret_cast<V16i>(w & 0xffu);
        hi = reinterpret_cast<V16i>((w >> 8) & 0xffu);
      } else if constexpr (std::is_signed_v<T>) {
        const V16i w = reinterpret_cast<V16i>(gather(at));
        lo = (w << 16) >> 16;  // arithmetic: sign-extends
        hi = w >> 16;
      } else {
        const V16u w = gather(at);
        lo = reinterpret_cast<V16i>(w & 0xffffu);
        hi = reinterpret_cast<V16i>(w >> 16);
      }
      x0 = PL::to_float(lo);
      x1 = PL::to_float(hi);
    }
  };
  pair(0, k.c000, k.c100);
  pair(sy, k.c010, k.c110);
  pair(sz, k.c001, k.c101);
  pair(sz + sy, k.c011, k.c111);
#else
  auto gl = [&](int32_t o) {
    V16f r;
    for (int l = 0; l < 16; ++l) r[l] = m[l] ? float(p[c.b[l] + o]) : 0.0f;
    return r;
  };
  k.c000 = gl(0), k.c100 = gl(1), k.c010 = gl(sy), k.c110 = gl(sy + 1);
  k.c001 = gl(sz), k.c101 = gl(sz + 1), k.c011 = gl(sz + sy), k.c111 = gl(sz + sy + 1);
#endif
  return k;
}

// The trilinear blend of a cell's corners k at the cells' fractions, in
// GridView::trilinear's order of operations. Lanes off in `m` give 0.
OPTIVOL_INLINE V16f blend_corners(const CornerLanes& k, const CellLanes& c, V16i m) {
  const V16f c00 = k.c000 + c.fx * (k.c100 - k.c000), c10 = k.c010 + c.fx * (k.c110 - k.c010);
  const V16f c01 = k.c001 + c.fx * (k.c101 - k.c001), c11 = k.c011 + c.fx * (k.c111 - k.c011);
  const V16f c0 = c00 + c.fy * (c10 - c00), c1 = c01 + c.fy * (c11 - c01);
  return m ? c0 + c.fz * (c1 - c0) : PL::splat(0.0f);
}

// Trilinear interpolation of the grid's samples (any dtype) at the cells c.
template <class T>
OPTIVOL_INLINE V16f interpolate_lanes(const GridView<T>& g, const CellLanes& c, V16i m) {
  return blend_corners(corner_lanes(g, c, m), c, m);
}

// Trilinear reconstruction on 16 lanes.
template <class T>
OPTIVOL_INLINE V16f trilinear_lanes(const GridView<T>& g, V16f ux, V16f uy, V16f uz) {
  return interpolate_lanes(g, cell_lanes(g.nx, g.ny, g.nz, ux, uy, uz), PL::splat_i(-1));
}

#if defined(__AVX512F__)
// The gradient volume (field/gradient.h: x y z 0 halves per grid point, times
// `scale`) interpolated at the cells c, for the lanes set in m (others 0), in
// GradientView::at's order of operations. A corner's x-neighbour is the next
// 8 bytes, so each lane loads its four x-pairs as 16-byte loads (gathers cost
// about as much per instruction as 8 such loads, whatever their width), the
// halves are converted with the hardware instruction, and the interpolation
// runs on the interleaved (x, y, z, 0) layout, 4 lanes per register; one
// shuffle at the end separates the components.
OPTIVOL_INLINE void gradient_lanes_half(const GradientView& v, const CellLanes& c, V16i m, V16f& gx, V16f& gy,
                                        V16f& gz) {
  const uint16_t* data = reinterpret_cast<const uint16_t*>(v.data);
  const float scale = v.scale;
  const int32_t sy = v.nx, sz = v.nx * v.ny;
  alignas(64) int32_t bi[16];
  _mm512_store_si512(reinterpret_cast<__m512i*>(bi), reinterpret_cast<__m512i>(c.b));
  // Corners o and o + 1: 4 registers each, lanes 4q..4q+3 in register q.
  struct Q {
    __m512 v[4];
  };
  auto pair = [&](int32_t o, Q& q0, Q& q1) {
    auto load = [&](int l) {
      return _mm_loadu_si128(reinterpret_cast<const __m128i*>(data + 4 * (size_t(bi[l]) + size_t(o))));
    };
    for (int r = 0; r < 4; ++r) {
      const __m512i z = four_lanes(load, 4 * r);
      // Lanes 4r, 4r+1 as (corner o, corner o+1) each, then 4r+2, 4r+3.
      // (The zero-masked forms: GCC 12's plain ones start from an undefined
      // register and warn -Wmaybe-uninitialized.)
      const __mmask16 all = 0xffff;
      const __m512 a = _mm512_maskz_cvtph_ps(all, _mm512_maskz_extracti64x4_epi64(0xff, z, 0));
      const __m512 d = _mm512_maskz_cvtph_ps(all, _mm512_maskz_extracti64x4_epi64(0xff, z, 1));
      q0.v[r] = _mm512_maskz_shuffle_f32x4(all, a, d, _MM_SHUFFLE(2, 0, 2, 0));
      q1.v[r] = _mm512_maskz_shuffle_f32x4(all, a, d, _MM_SHUFFLE(3, 1, 3, 1));
    }
  };
  // Each lane's weight repeated over its 4 components.
  auto spread = [](V16f w, Q& out) {
    for (int r = 0; r < 4; ++r) {
      const __m512i idx =
          _mm512_set_epi32(4 * r + 3, 4 * r + 3, 4 * r + 3, 4 * r + 3, 4 * r + 2, 4 * r + 2, 4 * r + 2, 4 * r + 2,
                           4 * r + 1, 4 * r + 1, 4 * r + 1, 4 * r + 1, 4 * r, 4 * r, 4 * r, 4 * r);
      out.v[r] = _mm512_maskz_permutexvar_ps(__mmask16(0xffff), idx, reinterpret_cast<__m512>(w));
    }
  };
  Q wx, wy, wz;
  spread(c.fx, wx);
  spread(c.fy, wy);
  spread(c.fz, wz);
  auto lerp = [](const Q& a, const Q& d, const Q& w) {
    Q r;
    for (int i = 0; i < 4; ++i) r.v[i] = _mm512_add_ps(a.v[i], _mm512_mul_ps(_mm512_sub_ps(d.v[i], a.v[i]), w.v[i]));
    return r;
  };
  Q a0, a1;
  pair(0, a0, a1);
  const Q c00 = lerp(a0, a1, wx);
  pair(sy, a0, a1);
  const Q c10 = lerp(a0, a1, wx);
  pair(sz, a0, a1);
  const Q c01 = lerp(a0, a1, wx);
  pair(sz + sy, a0, a1);
  const Q c11 = lerp(a0, a1, wx);
  const Q r = lerp(lerp(c00, c10, wy), lerp(c01, c11, wy), wz);
  // Separate the components: x of lanes 0-7 and y of lanes 0-7 from
  // registers 0 and 1, the same from 2 and 3, then join the halves.
  const __m512i pick_xy = _mm512_set_epi32(29, 25, 21, 17, 13, 9, 5, 1, 28, 24, 20, 16, 12, 8, 4, 0);
  const __m512i pick_z = _mm512_set_epi32(30, 26, 22, 18, 14, 10, 6, 2, 30, 26, 22, 18, 14, 10, 6, 2);
  const __m512 xy01 = _mm512_permutex2var_ps(r.v[0], pick_xy, r.v[1]);
  const __m512 xy23 = _mm512_permutex2var_ps(r.v[2], pick_xy, r.v[3]);
  const __m512 z01 = _mm512_permutex2var_ps(r.v[0], pick_z, r.v[1]);
  const __m512 z23 = _mm512_permutex2var_ps(r.v[2], pick_z, r.v[3]);
  // Lanes off in m read their (valid, clamped) cells like the others, and are
  // cleared here.
  const V16f zero = PL::splat(0.0f);
  gx = m ? reinterpret_cast<V16f>(join_lo(xy01, xy23)) * scale : zero;
  gy = m ? reinterpret_cast<V16f>(join_hi(xy01, xy23)) * scale : zero;
  gz = m ? reinterpret_cast<V16f>(join_lo(z01, z23)) * scale : zero;
}
#endif

// The gradient volume (field/gradient.h) interpolated at the cells c, for the
// lanes set in m (others 0), in GradientView::at_cell's order of operations.
// 4-byte codes: each corner's codes loaded as x-pairs (word_pairs), decoded
// in lanes by the same decode_gradient, then interpolated per component;
// halves: gradient_lanes_half. Without AVX-512, at_cell lane by lane.
OPTIVOL_INLINE void gradient_lanes(const GradientView& v, const CellLanes& c, V16i m, V16f& gx, V16f& gy, V16f& gz) {
#if defined(__AVX512F__)
  if (!v.compact) {
    gradient_lanes_half(v, c, m, gx, gy, gz);
    return;
  }
  const int32_t sy = v.nx, sz = v.nx * v.ny;
  alignas(64) int32_t bi[16];
  _mm512_store_si512(reinterpret_cast<__m512i*>(bi), reinterpret_cast<__m512i>(c.b));
  struct G {
    V16f x, y, z;
  };
  auto decode = [&](__m512 w) {
    G g;
    decode_gradient<V16f>(reinterpret_cast<V16i>(w), v.scale, g.x, g.y, g.z);
    return g;
  };
  auto lerp = [](const G& a, const G& b, V16f w) {
    return G{a.x + (b.x - a.x) * w, a.y + (b.y - a.y) * w, a.z + (b.z - a.z) * w};
  };
  auto row = [&](int32_t o) {
    __m512 w0, w1;
    word_pairs(v.data, bi, o, w0, w1);
    return lerp(decode(w0), decode(w1), c.fx);
  };
  const G c00 = row(0), c10 = row(sy), c01 = row(sz), c11 = row(sz + sy);
  const G r = lerp(lerp(c00, c10, c.fy), lerp(c01, c11, c.fy), c.fz);
  // Lanes off in m read their (valid, clamped) cells like the others, and are
  // cleared here, as are lanes below the code's resolution (GradientView::at_cell).
  const V16f zero = PL::splat(0.0f);
  const V16i keep = m & (r.x * r.x + r.y * r.y + r.z * r.z >= v.resolution2());
  gx = keep ? r.x : zero;
  gy = keep ? r.y : zero;
  gz = keep ? r.z : zero;
#else
  for (int l = 0; l < PL::width; ++l) {
    const Vec3 g = m[l] ? v.at_cell(size_t(c.b[l]), c.fx[l], c.fy[l], c.fz[l]) : Vec3();
    gx[l] = g.x;
    gy[l] = g.y;
    gz[l] = g.z;
  }
#endif
}

// Samples of a row (sample_row), and a cell's four rows (central_rows).
struct SampleRow {
  V16f f[4];  // f[d + 1]
};
struct CentralRows {
  SampleRow C[2][2];  // C[dy][dz]
};

#if defined(__AVX512F__)
// Samples e + d of the grid's samples as floats, for d = -1..2 (wide: f[0..3])
// or 0..1 (f[1], f[2]), at element indices e whose e and e + 1 lie in the
// samples. Reads that a face leaves unused (e - 1 before the first sample,
// e + 2 past the last) are moved to a sample inside, so no load leaves the
// samples: uint8 one 32-bit word moved inside and shifted back into place,
// 16-bit samples x-pairs as 32-bit words, float one gather per sample.
template <class T>
OPTIVOL_INLINE SampleRow sample_row(const GridView<T>& g, V16i e, bool wide) {
  using V16u = uint32_t __attribute__((vector_size(64)));
  const T* p = g.data;
  const int32_t total = g.nx * g.ny * g.nz;
  auto gather = [&](V16i at) {
    return reinterpret_cast<V16u>(_mm512_mask_i32gather_epi32(_mm512_setzero_si512(), __mmask16(0xffff),
                                                              reinterpret_cast<__m512i>(at), p, int(sizeof(T))));
  };
  auto clamp = [](V16i at, int32_t lo, int32_t hi) {
    at = at < lo ? PL::splat_i(lo) : at;
    return at > hi ? PL::splat_i(hi) : at;
  };
  SampleRow r{};
  if constexpr (sizeof(T) == 1) {
    // One 32-bit word from e - 1 (wide) or e, moved into the samples and
    // shifted back into place.
    const V16i at = wide ? e - 1 : e;
    const V16i a = clamp(at, 0, total - 4);
    const V16i zero = PL::splat_i(0);
    const V16u up = reinterpret_cast<V16u>(at < a ? (a - at) * 8 : zero);
    const V16u down = reinterpret_cast<V16u>(at > a ? (at - a) * 8 : zero);
    const V16u w = (gather(a) << up) >> down;
    for (int d = 0; d < (wide ? 4 : 2); ++d)
      r.f[wide ? d : d + 1] = PL::to_float(reinterpret_cast<V16i>((w >> uint32_t(8 * d)) & 0xffu));
  } else if constexpr (sizeof(T) == 2) {
    // x-pairs as 32-bit words: (e, e + 1) always lies in the row; e - 1
    // and e + 2 from the pairs before and after, moved into the samples
    // where the face leaves them unused.
    auto split = [](V16u w, V16f& lo, V16f& hi) {
      if constexpr (std::is_signed_v<T>) {
        const V16i s = reinterpret_cast<V16i>(w);
        lo = PL::to_float((s << 16) >> 16);
        hi = PL::to_float(s >> 16);
      } else {
        lo = PL::to_float(reinterpret_cast<V16i>(w & 0xffffu));
        hi = PL::to_float(reinterpret_cast<V16i>(w >> 16));
      }
    };
    split(gather(e), r.f[1], r.f[2]);
    if (wide) {
      V16f unused;
      split(gather(clamp(e - 1, 0, total - 2)), r.f[0], unused);
      split(gather(clamp(e + 1, 0, total - 2)), unused, r.f[3]);
    }
  } else {
    for (int d = wide ? -1 : 0; d <= (wide ? 2 : 1); ++d)
      r.f[d + 1] = PL::gather(reinterpret_cast<const float*>(p), clamp(e + d, 0, total - 1));
  }
  return r;
}

// A cell's four x-rows (y, y + 1 by z, z + 1) from x - 1 to x + 2: the
// trilinear corners and the x-differences at the corners.
template <class T>
OPTIVOL_INLINE CentralRows central_rows(const GridView<T>& g, const CellLanes& c) {
  const int32_t sy = g.nx, sz = g.nx * g.ny;
  CentralRows r;
  for (int dy = 0; dy < 2; ++dy)
    for (int dz = 0; dz < 2; ++dz) r.C[dy][dz] = sample_row(g, c.b + (dy * sy + dz * sz), true);
  return r;
}
#endif
// interpolate_lanes from the rows: the same corners, the same blend.
OPTIVOL_INLINE V16f interpolate_rows(const CentralRows& r, const CellLanes& c, V16i m) {
  return blend_corners({r.C[0][0].f[1], r.C[0][0].f[2], r.C[1][0].f[1], r.C[1][0].f[2], r.C[0][1].f[1], r.C[0][1].f[2],
                        r.C[1][1].f[1], r.C[1][1].f[2]},
                       c, m);
}

// Central differences (field/gradient.h: one-sided at the faces) at the 8
// grid points of the cells c, from the samples as stored, times the inverse
// spacing, interpolated trilinearly: GradientSource::at's on-the-fly
// gradient, in its order of operations, for the lanes set in m (others 0),
// with no gradient volume and no float copy (issue 13). Each lane reads the
// cell's four x-rows from x - 1 to x + 2, and x-pairs of the rows beyond in
// y and z; the samples differ by exact float subtractions. Reads that a face
// leaves unused (x - 1 at x = 0, row y - 1 at y = 0, ...) are moved to a
// sample in the volume, so no load leaves the samples.
template <class T>
OPTIVOL_INLINE void central_gradient_lanes(const GridView<T>& g, const CellLanes& c, V16i m, Vec3 inv_spacing, V16f& gx,
                                           V16f& gy, V16f& gz, const CentralRows* rows = nullptr) {
#if !defined(__AVX512F__)
  (void)rows;
  // Lane by lane, GradientSource::at's own formulas.
  for (int l = 0; l < PL::width; ++l) {
    Vec3 q[8];
    for (int n = 0; n < 8; ++n)
      q[n] =
          grid_gradient(g, c.i[l] + (n & 1), c.j[l] + ((n >> 1) & 1), c.k[l] + (n >> 2), GradientEstimator::Central) *
          inv_spacing;
    auto lerp3 = [](Vec3 a, Vec3 b, float w) { return a + (b - a) * w; };
    const Vec3 c0 = lerp3(lerp3(q[0], q[1], c.fx[l]), lerp3(q[2], q[3], c.fx[l]), c.fy[l]);
    const Vec3 c1 = lerp3(lerp3(q[4], q[5], c.fx[l]), lerp3(q[6], q[7], c.fx[l]), c.fy[l]);
    const Vec3 r = m[l] ? lerp3(c0, c1, c.fz[l]) : Vec3();
    gx[l] = r.x, gy[l] = r.y, gz[l] = r.z;
  }
#else
  // rows: the cell's CentralRows, read already (the shaded kernel's
  // interpolation); null: read here.
  const int32_t sy = g.nx, sz = g.nx * g.ny;
  CentralRows own;
  if (!rows) {
    own = central_rows(g, c);
    rows = &own;
  }
  const CentralRows& cr = *rows;
  // The rows beyond the cell in y and z, moved inside at the faces.
  const V16i ym = c.j > 0 ? PL::splat_i(-sy) : PL::splat_i(0);
  const V16i yp = c.j + 2 <= g.ny - 1 ? PL::splat_i(2 * sy) : PL::splat_i(sy);
  const V16i zm = c.k > 0 ? PL::splat_i(-sz) : PL::splat_i(0);
  const V16i zp = c.k + 2 <= g.nz - 1 ? PL::splat_i(2 * sz) : PL::splat_i(sz);
  const auto& C = cr.C;                  // C[dy][dz]: x - 1 .. x + 2
  SampleRow Ym[2], Yp[2], Zm[2], Zp[2];  // [dz] for y, [dy] for z: x .. x + 1
  for (int q = 0; q < 2; ++q) {
    Ym[q] = sample_row(g, c.b + ym + q * sz, false);
    Yp[q] = sample_row(g, c.b + yp + q * sz, false);
    Zm[q] = sample_row(g, c.b + zm + q * sy, false);
    Zp[q] = sample_row(g, c.b + zp + q * sy, false);
  }
  const V16i i1 = c.i + 1, j1 = c.j + 1, k1 = c.k + 1;
  // Corner n = (a, b, e): x + a, y + b, z + e, as GradientSource::at numbers them.
  struct G3 {
    V16f x, y, z;
  };
  G3 q[8];
  auto corners = [&](auto interior) {
    // central_1d at index n of an axis of size N from f(-1), f(0), f(1); in
    // a packet whose cells all lie a sample or more inside every face, the
    // central difference alone (the same value: no lane is one-sided).
    auto d1 = [](V16i n, int32_t N, V16f fm, V16f f0, V16f f1) {
      if constexpr (decltype(interior)::value) {
        (void)n, (void)N, (void)f0;
        return 0.5f * (f1 - fm);
      } else {
        const V16f one_sided = n == 0 ? f1 - f0 : f0 - fm;
        return (n == 0) | (n == N - 1) ? one_sided : 0.5f * (f1 - fm);
      }
    };
    for (int n = 0; n < 8; ++n) {
      const int a = n & 1, b = (n >> 1) & 1, e = n >> 2;
      const SampleRow& r = C[b][e];
      const V16f f0 = r.f[a + 1];
      q[n].x = d1(a ? i1 : c.i, g.nx, r.f[a], f0, r.f[a + 2]) * inv_spacing.x;
      const V16f ym1 = b ? C[0][e].f[a + 1] : Ym[e].f[a + 1], yp1 = b ? Yp[e].f[a + 1] : C[1][e].f[a + 1];
      q[n].y = d1(b ? j1 : c.j, g.ny, ym1, f0, yp1) * inv_spacing.y;
      const V16f zm1 = e ? C[b][0].f[a + 1] : Zm[b].f[a + 1], zp1 = e ? Zp[b].f[a + 1] : C[b][1].f[a + 1];
      q[n].z = d1(e ? k1 : c.k, g.nz, zm1, f0, zp1) * inv_spacing.z;
    }
  };
  const V16i inner = (c.i >= 1) & (i1 <= g.nx - 2) & (c.j >= 1) & (j1 <= g.ny - 2) & (c.k >= 1) & (k1 <= g.nz - 2);
  if (PL::all(inner | ~m))  // (lanes off in m are cleared below)
    corners(std::true_type{});
  else
    corners(std::false_type{});
  auto lerp = [](const G3& u, const G3& v, V16f w) {
    return G3{u.x + (v.x - u.x) * w, u.y + (v.y - u.y) * w, u.z + (v.z - u.z) * w};
  };
  const G3 c0 = lerp(lerp(q[0], q[1], c.fx), lerp(q[2], q[3], c.fx), c.fy);
  const G3 c1 = lerp(lerp(q[4], q[5], c.fx), lerp(q[6], q[7], c.fx), c.fy);
  const G3 r = lerp(c0, c1, c.fz);
  const V16f zero = PL::splat(0.0f);
  gx = m ? r.x : zero;
  gy = m ? r.y : zero;
  gz = m ? r.z : zero;
#endif
}

// The gradient of the trilinear reconstruction in the cells c (field/
// gradient.h, cell_gradient: trilinear_derivative on lanes) from the corners
// k loaded for the value, times the inverse spacing, for the lanes set in m
// (others 0): no load of its own.
OPTIVOL_INLINE void cell_gradient_lanes(const CornerLanes& k, const CellLanes& c, V16i m, Vec3 inv_spacing, V16f& gx,
                                        V16f& gy, V16f& gz) {
  trilinear_derivative<V16f>(k.c000, k.c100, k.c010, k.c110, k.c001, k.c101, k.c011, k.c111, c.fx, c.fy, c.fz, gx, gy,
                             gz);
  const V16f zero = PL::splat(0.0f);
  gx = m ? gx * inv_spacing.x : zero;
  gy = m ? gy * inv_spacing.y : zero;
  gz = m ? gz * inv_spacing.z : zero;
}

// The packet kernel's shading: none, or the lane source term of
// light/shade_lanes.h with the precomputed gradient volume, or (fly) with
// central differences of the samples in lanes, or (cell) with the
// derivative of the trilinear reconstruction from the value's own corners.
struct NoPacketShading {};
struct PacketShading {
  GradientView grad;  // Stored: the precomputed gradient volume
  RayShading ray;
  // Stored (gradient_lanes), OnTheFly (central_gradient_lanes) or Cell
  // (cell_gradient_lanes).
  GradientSource::Mode mode = GradientSource::Mode::Stored;
  Vec3 inv_spacing;  // (OnTheFly, Cell) index to world units
  OPTIVOL_INLINE bool fly() const { return mode == GradientSource::Mode::OnTheFly; }
};

// TransferFunctionView::operator() on 16 lanes.
OPTIVOL_INLINE void classify_lanes(const TransferFunctionView& tf, V16f v, V16f& tau, Rgb3<V16f>& C) {
  static_assert(TransferFunctionView::kLanePieces == PL::width);
  if (tf.piece_lanes) {
    // At most 16 pieces: each lane's piece is the number of breakpoints at
    // or below its value (piece_index's count; 0 below the first and for
    // NaN, whose comparisons are false), and its coefficients are picked
    // from the nine rows by that index, a permute in registers: no reduction
    // over the lanes, no scalar lookup, no branch on how many pieces the
    // packet spans.
    V16i k = PL::splat_i(0);
    for (int32_t j = 0; j < tf.n; ++j) k -= v >= tf.x[j];  // true is -1
    auto row = [&](int i) {
      V16f r;
      __builtin_memcpy(&r, tf.piece_lanes + i * PL::width, sizeof(r));
      return __builtin_shuffle(r, k);
    };
    const V16f d = v - row(0);
    tau = row(1) + d * row(2);
    C.r = row(3) + d * row(4);
    C.g = row(5) + d * row(6);
    C.b = row(7) + d * row(8);
    if (!tf.premultiplied) {
      C.r *= tau;
      C.g *= tau;
      C.b *= tau;
    }
    return;
  }
  const V16i below = !(v >= tf.x0);  // also NaN
  // Neighbouring samples of a smooth field span few pieces: piece_index is
  // monotone, so every lane's piece lies between those of the smallest and
  // the largest lane, k_lo..k_hi. For a short span each lane picks its piece
  // by comparisons with the breakpoints between (piece j covers
  // [x[j-1], x[j]); the last j with x[j-1] <= v wins, as piece_index counts
  // them) and the pieces' coefficients are broadcast, not gathered. Lanes
  // below the first breakpoint, and NaN, take piece 0 as piece_index does.
  constexpr int32_t kSelectSpan = 4;  // pieces beyond the first, then gathers
  const V16f vc = below ? PL::splat(-INFINITY) : v;
  const int32_t k_lo = tf.piece_index(PL::hmin(vc)), k_hi = tf.piece_index(PL::hmax(vc));
  if (k_hi - k_lo <= kSelectSpan) {
    const TfPiece& q = tf.piece[k_lo];
    V16f x0 = PL::splat(q.x0), tau0 = PL::splat(q.tau0), dtau = PL::splat(q.dtau);
    V16f r0 = PL::splat(q.r0), dr = PL::splat(q.dr), g0 = PL::splat(q.g0), dg = PL::splat(q.dg);
    V16f b0 = PL::splat(q.b0), db = PL::splat(q.db);
    for (int32_t j = k_lo + 1; j <= k_hi; ++j) {
      const V16i m = vc >= tf.x[j - 1];
      const TfPiece& p = tf.piece[j];
      x0 = m ? p.x0 : x0;
      tau0 = m ? p.tau0 : tau0;
      dtau = m ? p.dtau : dtau;
      r0 = m ? p.r0 : r0;
      dr = m ? p.dr : dr;
      g0 = m ? p.g0 : g0;
      dg = m ? p.dg : dg;
      b0 = m ? p.b0 : b0;
      db = m ? p.db : db;
    }
    const V16f d = v - x0;
    tau = tau0 + d * dtau;
    C.r = r0 + d * dr;
    C.g = g0 + d * dg;
    C.b = b0 + d * db;
  } else {
    // The bin clamped in float before the conversion: a value far above the
    // TF (or +inf, or NaN) would convert to INT_MIN and gather far outside
    // the table (NaN and lanes below take piece 0 after the scan).
    V16f fb = (v - tf.x0) * tf.inv_w;
    fb = fb < 0.0f ? PL::splat(0.0f) : fb;
    fb = fb < float(tf.nbins - 1) ? fb : PL::splat(float(tf.nbins - 1));  // also NaN
    const V16i b = PL::trunc(fb);
    V16i k = PL::gather_i(tf.bin, b);
    for (int32_t s = 0; s < tf.scan; ++s) k -= PL::gather(tf.x, k) <= v;  // true is -1
    k = below ? PL::splat_i(0) : k;
    const float* pf = &tf.piece[0].x0;
    constexpr int32_t stride = sizeof(TfPiece) / sizeof(float);
    const V16i base = k * stride;
    const V16f d = v - PL::gather(pf, base);
    tau = PL::gather(pf, base + 1) + d * PL::gather(pf, base + 2);
    C.r = PL::gather(pf, base + 3) + d * PL::gather(pf, base + 4);
    C.g = PL::gather(pf, base + 5) + d * PL::gather(pf, base + 6);
    C.b = PL::gather(pf, base + 7) + d * PL::gather(pf, base + 8);
  }
  if (!tf.premultiplied) {
    C.r *= tau;
    C.g *= tau;
    C.b *= tau;
  }
}

// Ray set-up 16 rays at a time (issue 13): the camera's rays through pixel
// centres, their clipping to the grid box and the occupied box, their
// lattices and the walk's intervals, the same operations as CameraView::ray
// and march_start lane by lane, so that each lane's start is theirs bit for
// bit (GridMarch.LaneStartsEqualTheScalarOnes).
struct RayLanes {
  V16f ox, oy, oz, dx, dy, dz;
  Ray ray(int l) const { return {Vec3(ox[l], oy[l], oz[l]), Vec3(dx[l], dy[l], dz[l])}; }
};

// CameraView::ray_at on 16 image points (px, py).
OPTIVOL_INLINE RayLanes camera_rays_lanes(const CameraView& c, V16f px, V16f py, int width, int height) {
  const float aspect = float(width) / float(height);
  const V16f x = 2.0f * px / float(width) - 1.0f;
  const V16f y = 1.0f - 2.0f * py / float(height);
  RayLanes r;
  if (c.orthographic) {
    const V16f sx = x * c.parallel_scale * aspect, sy = y * c.parallel_scale;
    r.ox = c.position.x + c.right.x * sx + c.up.x * sy;
    r.oy = c.position.y + c.right.y * sx + c.up.y * sy;
    r.oz = c.position.z + c.right.z * sx + c.up.z * sy;
    r.dx = PL::splat(c.forward.x), r.dy = PL::splat(c.forward.y), r.dz = PL::splat(c.forward.z);
    return r;
  }
  const V16f sx = x * c.tan_half * aspect, sy = y * c.tan_half;
  const V16f dx = c.forward.x + c.right.x * sx + c.up.x * sy;
  const V16f dy = c.forward.y + c.right.y * sx + c.up.y * sy;
  const V16f dz = c.forward.z + c.right.z * sx + c.up.z * sy;
  const V16f inv = 1.0f / PL::sqrt(dx * dx + dy * dy + dz * dz);  // normalize: a * (1 / |a|)
  r.ox = PL::splat(c.position.x), r.oy = PL::splat(c.position.y), r.oz = PL::splat(c.position.z);
  r.dx = dx * inv, r.dy = dy * inv, r.dz = dz * inv;
  return r;
}

// The empty mask's bytes (0: non-empty, else the chessboard distance to the
// nearest non-empty macrocell: EmptyMask) at macrocell indices `at`, for the
// lanes set in m (others 0; their indices need not be valid).
OPTIVOL_INLINE V16i mask_lanes(const MacrocellView& mc, V16i at, V16i m) {
  V16i e;
#if defined(__AVX512F__)
  const int32_t n = mc.mx * mc.my * mc.mz;
  if (n >= 4) {
    // One 32-bit gather: each word's address clamped to the mask's last word
    // (and to 0) and its byte shifted into place (as the uint8 samples: no
    // load past the mask's end).
    using V16u = uint32_t __attribute__((vector_size(64)));
    at = m ? at : PL::splat_i(0);
    const V16i w = at < n - 4 ? at : PL::splat_i(n - 4);
    const V16u v = reinterpret_cast<V16u>(_mm512_mask_i32gather_epi32(_mm512_setzero_si512(), __mmask16(0xffff),
                                                                      reinterpret_cast<__m512i>(w), mc.empty, 1)) >>
                   reinterpret_cast<V16u>((at - w) * 8);
    e = reinterpret_cast<V16i>(v & 0xffu);
    return m ? e : PL::splat_i(0);
  }
#endif
  for (int l = 0; l < PL::width; ++l) e[l] = m[l] ? int32_t(mc.empty[at[l]]) : 0;
  return e;
}

// The empty mask's bytes of the macrocells holding the cells c, for the
// lanes set in m (others 0).
OPTIVOL_INLINE V16i macrocell_lanes(const MacrocellView& mc, const CellLanes& c, V16i m) {
  return mask_lanes(mc, (c.i >> kMacroShift) + mc.mx * ((c.j >> kMacroShift) + mc.my * (c.k >> kMacroShift)), m);
}

// first_macrocell (the packet kernel's walk, up to its first non-empty
// macrocell: traverse/grid_march.h) on 16 rays at once, for the lanes set in
// `go`: the DDA from entries (o, iv, c, t_max, t_delta: macro_entry in
// lanes) over [0, L] from `start`, with velocities v. Lanes where it meets a
// non-empty macrocell get found set and a = start + the DDA parameter at
// which the scalar walk enters it, which is the start of the run it reports:
// the same operations lane by lane, so a is the scalar walk's bit for bit
// (GridMarch.LaneStartsEqualTheScalarOnes; whole rays:
// PacketKernel.RaysInTurnEqualOneRayAtATime). The loop runs until every
// lane has found its cell or left; rays of neighbouring pixels take about as
// many steps.
OPTIVOL_INLINE void first_cells_lanes(const MacrocellView& mc, V16i go, V16f start, V16f L, const V16f (&o)[3],
                                      const V16f (&v)[3], const V16f (&iv)[3], const V16i (&c0)[3],
                                      const V16f (&tmax0)[3], const V16f (&tdelta0)[3], V16i& found, V16f& a) {
  const int32_t m[3] = {mc.mx, mc.my, mc.mz};
  const V16i zero = PL::splat_i(0);
  V16i s[3], stride[3], c[3];
  V16f t[3], dl[3];
  for (int q = 0; q < 3; ++q) {
    s[q] = (v[q] < 0.0f) - (v[q] > 0.0f);  // 1, -1 or 0 (true is -1)
    c[q] = c0[q], t[q] = tmax0[q], dl[q] = tdelta0[q];
  }
  stride[0] = s[0], stride[1] = s[1] * mc.mx, stride[2] = s[2] * (mc.mx * mc.my);
  V16i idx = c[0] + mc.mx * (c[1] + mc.my * c[2]);
  V16f tc = PL::splat(0.0f);
  V16i live = go;
  found = zero;
  a = PL::splat(0.0f);
  while (!PL::all(live == 0)) {
    const V16i x_next = (t[0] < t[1]) & (t[0] < t[2]), y_next = ~x_next & (t[1] < t[2]);
    const V16i z_next = ~x_next & ~y_next;
    const V16f tm = x_next ? t[0] : (y_next ? t[1] : t[2]);
    const V16f te = tm < L ? tm : L;
    const V16i e = mask_lanes(mc, idx, live);
    // A non-empty macrocell: the run starts at tc.
    const V16i hit = live & (e == 0);
    found |= hit;
    a = hit ? start + tc : a;
    live &= ~hit;
    // Empty-space leaping (walk_macrocells): out of the cube of radius e - 2
    // around the cell.
    const V16i far = live & (e >= 3);
    V16i leap = zero;
    if (!PL::all(far == 0)) {
      const V16i r = e - 2;
      V16f tl = L;
      for (int q = 0; q < 3; ++q) {
        const V16i face = s[q] > 0 ? c[q] + r + 1 : c[q] - r;
        const V16f tq = (PL::to_float(face * kMacro) - o[q]) * iv[q];
        tl = (s[q] != 0) & (tq < tl) ? tq : tl;
      }
      const V16i gone = far & (tl >= L);
      live &= ~gone;
      leap = far & ~gone & (tl > te);
      if (!PL::all(leap == 0)) {
        tc = leap ? tl : tc;
        for (int q = 0; q < 3; ++q) {
          V16i cq;
          V16f tq, dq;
          macro_axis(o[q] + v[q] * tl, o[q], v[q], iv[q], m[q], cq, tq, dq);
          c[q] = leap ? cq : c[q], t[q] = leap ? tq : t[q], dl[q] = leap ? dq : dl[q];
        }
        idx = leap ? c[0] + mc.mx * (c[1] + mc.my * c[2]) : idx;
      }
    }
    // One step along the axis whose face comes first; the ray leaves at L
    // or at the grid of macrocells' faces.
    V16i step = live & ~leap;
    const V16i end = step & (te >= L);
    live &= ~end;
    step &= ~end;
    tc = step ? te : tc;
    V16i n[3];
    n[0] = x_next ? c[0] + s[0] : c[0];
    n[1] = y_next ? c[1] + s[1] : c[1];
    n[2] = z_next ? c[2] + s[2] : c[2];
    V16i out = zero;
    for (int q = 0; q < 3; ++q) out |= (n[q] < 0) | (n[q] >= m[q]);
    live &= ~(step & out);
    step &= ~out;
    for (int q = 0; q < 3; ++q) c[q] = step ? n[q] : c[q];
    idx += step ? (x_next ? stride[0] : (y_next ? stride[1] : stride[2])) : zero;
    t[0] = step & x_next ? tm + dl[0] : t[0];
    t[1] = step & y_next ? tm + dl[1] : t[1];
    t[2] = step & z_next ? tm + dl[2] : t[2];
  }
}

// march_start on 16 rays (GridLattice's box, mask and voxel map), jitter and
// reach per lane, into st[0..15]. Lanes whose lattice would need more than
// 2^30 samples are set up by march_start itself.
OPTIVOL_INLINE void march_start_lanes(const GridLattice& g, const RayLanes& r, V16f jitter, const MarchSetup& setup,
                                      V16f reach0, V16f reach1, MarchStart* st) {
  const V16f o[3] = {r.ox, r.oy, r.oz}, d[3] = {r.dx, r.dy, r.dz};
  V16f t_in, t_out;
  V16i hit = intersect_slabs(g.box, o, d, t_in, t_out);
  if (setup.clip) hit &= clip_interval(*setup.clip, o, d, t_in, t_out);  // as march_start
  const float dt = setup.dt;
  const V16f u = 1.0f - jitter;
  const V16f span = (t_out - t_in) / dt - u;
  const V16i whole = span < 1.0e9f;
  const V16f cs = (span > 0.0f) & whole ? span : PL::splat(0.0f);
  const V16i ks = PL::trunc(cs);
  const V16i K = span > 0.0f ? ks - (PL::to_float(ks) < span) : PL::splat_i(0);  // (true is -1)
  V16f u0[3], du[3];
  for (int a = 0; a < 3; ++a) {
    u0[a] = (o[a] - g.origin[a]) * g.inv_spacing[a];
    du[a] = d[a] * g.inv_spacing[a];  // VoxelMap::linear
  }
  V16f margin = PL::splat(0.0f), ta = margin, tb = margin;
  V16i walk = hit;
  if (setup.skip_empty) {
    margin = 1e-4f * (t_out - t_in) + 1e-6f * dt;
    const MacrocellView& mc = g.empty;
    if (!(mc.occupied.lo.x <= mc.occupied.hi.x)) {
      walk = PL::splat_i(0);
    } else {
      walk &= intersect_slabs(mc.occupied, u0, du, ta, tb);
      ta = ta > reach0 ? ta : reach0;
      tb = tb < reach1 ? tb : reach1;
      ta = ta - margin > t_in ? ta - margin : t_in;
      tb = tb + margin < t_out ? tb + margin : t_out;
      walk &= ta < tb;
    }
  }
  // The walk's first macrocell front to back from ta (macro_entry in lanes).
  V16f eo[3], eiv[3], etm[3], etd[3];
  V16i ec[3];
  if (setup.skip_empty) {
    const int32_t m[3] = {g.empty.mx, g.empty.my, g.empty.mz};
    for (int a = 0; a < 3; ++a) {
      eo[a] = u0[a] + du[a] * ta;
      eiv[a] = macro_reciprocal(du[a]);
      macro_axis(eo[a] + du[a] * 0.0f, eo[a], du[a], eiv[a], m[a], ec[a], etm[a], etd[a]);
    }
  }
  // The walk to each ray's first non-empty macrocell, in lanes (its indices
  // in 32 bits).
  V16i first = PL::splat_i(0);
  V16f first_a = PL::splat(0.0f);
  const bool first_lanes = setup.skip_empty && int64_t(g.empty.mx) * g.empty.my * g.empty.mz < (int64_t(1) << 31) - 64;
  if (first_lanes) first_cells_lanes(g.empty, walk & whole, ta, tb - ta, eo, du, eiv, ec, etm, etd, first, first_a);
  for (int l = 0; l < PL::width; ++l) {
    MarchStart& s = st[l];
    if (!whole[l] && hit[l]) {  // a lattice too long for 32-bit lanes
      s = march_start(g.empty, g.box, g.to_voxel(), r.ray(l), jitter[l], setup, RaySpan{reach0[l], reach1[l]});
      continue;
    }
    s.mode = !hit[l] ? MarchStart::None
                     : (!setup.skip_empty ? MarchStart::Whole : (walk[l] ? MarchStart::Walk : MarchStart::None));
    if (s.mode == MarchStart::None) continue;
    RayLattice& lat = s.lat;
    lat.t_in = t_in[l], lat.t_out = t_out[l], lat.dt = dt, lat.u = u[l], lat.K = K[l];
    lat.u0 = Vec3(u0[0][l], u0[1][l], u0[2][l]);
    lat.du = Vec3(du[0][l], du[1][l], du[2][l]);
    s.margin = margin[l], s.ta = ta[l], s.tb = tb[l];
    if (s.mode == MarchStart::Walk) {
      s.has_entry = true;
      MacroEntry& e = s.entry;
      e.o = Vec3(eo[0][l], eo[1][l], eo[2][l]);
      for (int a = 0; a < 3; ++a)
        e.c[a] = ec[a][l], e.iv[a] = eiv[a][l], e.t_max[a] = etm[a][l], e.t_delta[a] = etd[a][l];
      s.has_first = first_lanes;
      s.first_found = first[l] != 0;
      s.first_a = first_a[l];
    }
  }
}

// The chessboard distance (EmptyMask) from which a packet in empty space
// hands the ray back to the macrocell walk's leaps (PacketRay): nearer to a
// non-empty macrocell, packets go on, each passed over by its mask test at a
// small part of a packet's cost.
constexpr int32_t kPacketLeave = 3;

// One ray front to back on the packet kernel (issue 13), as a cursor that
// takes one packet of 16 samples at a time in two halves: prepare() finds
// the next packet and issues its loads, compute() reconstructs, classifies,
// integrates and composites it. Cursors stepped in turn
// (integrate_rays_packets) have some rays' loads in flight while another's
// packet computes.
//
// The walk: the macrocell walk (walk_macrocells) leaps through empty space
// to the first non-empty macrocell, and from there packets go straight on,
// each reading the empty mask at its samples' macrocells: a packet whose
// samples all lie in empty macrocells (tau = C = 0 at each: macrocell.h),
// after a sample with tau = C = 0 or none, has only segments with E = 0 and
// T = 1 exactly, and is passed over without its reconstruction; if the last
// of its samples lies at chessboard distance >= kPacketLeave, the walk leaps
// again from that sample (taken again as the next range's first). The ray
// ends at early ray termination or the walk's end. Through non-empty space
// this replaces the walk's step per macrocell (one per 1.7 samples at a step
// of one voxel) by one mask gather per packet. The segments integrated are
// those of march_walk's ranges plus segments in empty macrocells, which are
// E = 0 and T = 1 exactly; only the packets' grouping of the sums differs
// (float rounding, as for any two partitions into packets). A ray without
// skipping (MarchStart::Whole) is one range over its whole lattice, the mask
// not read.
template <class Scheme, class Shading, class Sample>
struct PacketRay {
  static constexpr int W = PL::width;
  enum State : int32_t { Idle, Walk, Range, Done };
  const GridView<Sample>* g = nullptr;
  const TransferFunctionView* tf = nullptr;
  const MacrocellView* mc = nullptr;  // the empty mask
  const Shading* shading = nullptr;
  const MarchStart* st = nullptr;
  Scheme scheme{};
  float ert_threshold = 0;
  int32_t state = Idle;
  int32_t id = 0;  // the caller's index of the ray
  // The walk.
  int64_t k_end = 0, next = -1;  // next: the first sample the next range may start at
  float t_walk = 0;
  const MacroEntry* entry = nullptr;
  // The range: samples k..k1, the previous sample's properties.
  int64_t k = 0, k1 = 0;
  float prev_t = 0, prev_tau = 0, prev_r = 0, prev_g = 0, prev_b = 0;
  bool have_prev = false;
  bool masked = false;  // the range's packets read the mask (not in a Whole ray)
  // The packet prepared: its samples, cells and loads.
  int n = 0;
  V16f t;
  V16i in_range;
  CellLanes cells;
  CornerLanes corners;
  CentralRows rows;  // (shading on the fly) the cells' four x-rows
  // The sums: the packets' weighted emissions summed per lane and reduced
  // once, when a run of packets ends (the reduction of 16 lanes costs more
  // than a packet's other compositing).
  V16f L_r, L_g, L_b;
  Accum a;
  uint64_t samples = 0;

  // The inputs every ray of a call shares.
  OPTIVOL_INLINE void bind(const GridView<Sample>& g_, const TransferFunctionView& tf_, const MacrocellView& mc_,
                           const Scheme& scheme_, float ert_threshold_) {
    g = &g_, tf = &tf_, mc = &mc_, scheme = scheme_, ert_threshold = ert_threshold_;
  }
  OPTIVOL_INLINE void begin(const MarchStart& s, int32_t ray) {
    st = &s;
    id = ray;
    a = Accum{};
    samples = 0;
    L_r = L_g = L_b = PL::splat(0.0f);
    if (s.mode == MarchStart::None) {
      state = Done;
    } else if (s.mode == MarchStart::Whole) {
      begin_range(-1, s.lat.K);
      k_end = s.lat.K;
      masked = false;
    } else {
      k_end = lattice_index_after(s, s.tb);
      next = -1;
      t_walk = s.ta;
      entry = s.has_entry ? &s.entry : nullptr;
      masked = true;
      state = Walk;
      if (s.has_first) {
        // The first walk, taken in lanes already (first_cells_lanes); a
        // later walk starts where the range left.
        entry = nullptr;
        if (!s.first_found) {
          state = Done;
        } else {
          range_from(s.first_a);
        }
      }
    }
  }
  OPTIVOL_INLINE void begin_range(int64_t ka, int64_t kb) {
    k = ka, k1 = kb;
    have_prev = false;
    prev_t = prev_tau = prev_r = prev_g = prev_b = 0;
    state = Range;
  }
  OPTIVOL_INLINE void flush() {
    a.L.x += PL::sum(L_r);
    a.L.y += PL::sum(L_g);
    a.L.z += PL::sum(L_b);
    L_r = L_g = L_b = PL::splat(0.0f);  // (the ray may go on after the serial path)
  }
  // Leaps to the next non-empty macrocell (first_macrocell); the ray ends
  // where there is none.
  OPTIVOL_INLINE void walk() {
    float ra = 0;
    const bool found = first_macrocell(*mc, st->lat.u0, st->lat.du, t_walk, st->tb, entry, ra);
    entry = nullptr;
    if (!found) {
      state = Done;
      return;
    }
    range_from(ra);
  }
  // The range from the sample at or before the walk's parameter ra (not
  // before `next`) to the walk's end.
  OPTIVOL_INLINE void range_from(float ra) {
    const int64_t ka = lattice_index_before(*st, ra);
    begin_range(ka > next ? ka : next, k_end);
  }
  // The range ran to sample `left` (k1 + 1: to its end): the ray ends there
  // or the walk goes on from it.
  OPTIVOL_INLINE void leave(int64_t left) {
    flush();
    if (left >= k_end) {
      state = Done;
      return;
    }
    next = left;
    t_walk = st->lat.t_of(left);
    state = Walk;
  }
  // The next packet to compute, its loads issued; false if there is none
  // this step (passed over, or the ray ended or went back to the walk).
  OPTIVOL_INLINE bool prepare() {
    if (state == Walk) walk();
    if (state != Range) return false;
    const RayLattice& lat = st->lat;
    n = k1 - k + 1 < W ? int(k1 - k + 1) : W;
    // Sample parameters, as RayLattice::t_of.
    const V16f kk = PL::iota() + float(k);
    t = lat.t_in + (kk + lat.u) * lat.dt;
    t = t < lat.t_out ? t : PL::splat(lat.t_out);
    t = kk < 0.0f ? PL::splat(lat.t_in) : t;
    t = kk >= float(lat.K) ? PL::splat(lat.t_out) : t;
    const V16f ux = lat.u0.x + lat.du.x * t, uy = lat.u0.y + lat.du.y * t, uz = lat.u0.z + lat.du.z * t;
    cells = cell_lanes(g->nx, g->ny, g->nz, ux, uy, uz);
    in_range = kk < float(k1 + 1);  // lanes past k1 repeat t_out (or later samples)
    // (After a sample with tau or C > 0 the packet has a segment to
    // integrate whatever its macrocells: the mask is not read.)
    if (masked && (!have_prev || (prev_tau == 0.0f && prev_r == 0.0f && prev_g == 0.0f && prev_b == 0.0f))) {
      const V16i e = macrocell_lanes(*mc, cells, in_range);
      if (PL::all((e != 0) | !in_range)) {
        prev_t = t[n - 1];
        prev_tau = prev_r = prev_g = prev_b = 0.0f;
        have_prev = true;
        if (e[n - 1] >= kPacketLeave)
          leave(k + n - 1);
        else if ((k += W) > k1)
          leave(k1 + 1);
        return false;
      }
    }
#if defined(__AVX512F__)
    // Integer samples, unshaded: the next packet's rows prefetched (the four
    // corner rows of the cells where lanes 0, 4, 8, 12 and 15 will be a
    // packet on), so that their cache misses overlap this packet's work. The
    // corner gathers of ch2better wait on memory (a third of the frame, and
    // as much at a step of 8 voxels, where no line is shared between
    // samples); this gave ch2better 1.05-1.10x on one thread and 1.13x at
    // 64 x 64 (docs/performance.md, "Tenth session"). Not for float samples
    // (blobs 0.94-0.97x: its 8 MB stay cached) nor shaded ones (1.00x: the
    // gradient's arithmetic, not its loads, sets their pace). Prefetches do
    // not fault, and the cells are clamped into the grid anyway.
    if constexpr (!std::is_same_v<Sample, float> && std::is_same_v<Shading, NoPacketShading>) {
      const V16f tn = t + float(W) * lat.dt;
      const CellLanes nc =
          cell_lanes(g->nx, g->ny, g->nz, lat.u0.x + lat.du.x * tn, lat.u0.y + lat.du.y * tn, lat.u0.z + lat.du.z * tn);
      alignas(64) int32_t nb[W];
      _mm512_store_si512(reinterpret_cast<__m512i*>(nb), reinterpret_cast<__m512i>(nc.b));
      const int64_t sy = g->nx, sz = int64_t(g->nx) * g->ny;
      for (int l : {0, 4, 8, 12, 15})
        for (int64_t o : {int64_t(0), sy, sz, sy + sz})
          _mm_prefetch(reinterpret_cast<const char*>(g->data + nb[l] + o), _MM_HINT_T0);
    }
    // Shading with central differences on the fly reads the cell's four
    // x-rows once, for the value and the gradient.
    if constexpr (std::is_same_v<Shading, PacketShading>) {
      if (shading->fly()) {
        rows = central_rows(*g, cells);
        return true;
      }
    }
#endif
    corners = corner_lanes(*g, cells, in_range);
    return true;
  }
  // The packet prepared, integrated and composited.
  OPTIVOL_INLINE void compute() {
    [[maybe_unused]] const RayLattice& lat = st->lat;
    V16f tau;
    Rgb3<V16f> C;
    // (Shading on the fly: the value from the cell's x-rows, read once for
    // the value and the gradient.)
    [[maybe_unused]] const CentralRows* fly_rows = nullptr;
#if defined(__AVX512F__)
    if constexpr (std::is_same_v<Shading, PacketShading>) fly_rows = shading->fly() ? &rows : nullptr;
#endif
    const V16f value =
        fly_rows ? interpolate_rows(*fly_rows, cells, in_range) : blend_corners(corners, cells, in_range);
    classify_lanes(*tf, value, tau, C);
    if constexpr (std::is_same_v<Shading, PacketShading>) {
      // Survey §3: the source term lit at each sample that has one; dark
      // lanes and lanes past the range read no gradient.
      const V16i lit = in_range & ((C.r != 0.0f) | (C.g != 0.0f) | (C.b != 0.0f));
      bool any = false;
      for (int l = 0; l < PL::width; ++l) any |= lit[l] != 0;
      if (any) {
        const V16f ux = lat.u0.x + lat.du.x * t, uy = lat.u0.y + lat.du.y * t, uz = lat.u0.z + lat.du.z * t;
        V16f gx, gy, gz;
        if (shading->fly())
          central_gradient_lanes(*g, cells, lit, shading->inv_spacing, gx, gy, gz, fly_rows);
        else if (shading->mode == GradientSource::Mode::Cell)
          cell_gradient_lanes(corners, cells, lit, shading->inv_spacing, gx, gy, gz);
        else
          gradient_lanes(shading->grad, cells, lit, gx, gy, gz);
        shade_lanes(shading->ray, gx, gy, gz, ux, uy, uz, C);
      }
    }
    samples += uint64_t(n);
    // Segment l joins sample l-1 (lane 0: the last sample of the previous packet) and sample l.
    const V16f t_f = PL::shift_in(t, prev_t);
    const Rgb3<V16f> C_f = {PL::shift_in(C.r, prev_r), PL::shift_in(C.g, prev_g), PL::shift_in(C.b, prev_b)};
    V16f ds = t - t_f;
    ds = ds < 0.0f ? PL::splat(0.0f) : ds;
    Rgb3<V16f> E;
    V16f T;
    scheme.lanes(ds, PL::shift_in(tau, prev_tau), C_f, tau, C, E, T);
    // Compositing, front to back: with Tx_l the product of the segments'
    // transmittances before l in this packet, L += T sum_l Tx_l E_l and
    // T *= prod_l T_l (survey §2.2). Lanes without a segment get E = 0, T = 1.
    const V16f lane = PL::iota();
    const V16i valid = (lane >= float(have_prev ? 0 : 1)) & (lane < float(n));
    T = valid ? T : PL::splat(1.0f);
    const V16f incl = PL::prefix_product(T);
    // The packet's segments up to `last`: all of them or, in the packet where
    // early termination ends the ray, those up to the first after which T
    // falls below the threshold, where the scalar estimator stops too
    // (emission_absorption), and no further. (A serial loop over that
    // packet's segments did this before: ch2better, whose every ray ends so,
    // is 1.02-1.05x faster without it; docs/performance.md.)
    const bool ends = a.T * incl[n - 1] < ert_threshold;
    int last = n - 1;
    V16i taken = valid;
    if (ends) {
      const int first = PL::first_set(valid & (incl * a.T < ert_threshold));
      last = first < n ? first : n - 1;  // (none below: rounding; lane n - 1 holds the packet's T)
      taken &= lane <= float(last);
    }
    const V16f w = taken ? PL::shift_by<1>(incl, 1.0f) * a.T : PL::splat(0.0f);
    L_r += E.r * w;
    L_g += E.g * w;
    L_b += E.b * w;
    a.T *= incl[last];
    if (ends) {
      flush();
      state = Done;
      return;
    }
    prev_t = t[n - 1];
    prev_tau = tau[n - 1];
    prev_r = C.r[n - 1];
    prev_g = C.g[n - 1];
    prev_b = C.b[n - 1];
    have_prev = true;
    if ((k += W) > k1) leave(k1 + 1);
  }
};

// One ray front to back on the packet kernel from its set-up: PacketRay alone.
template <class Scheme, class Shading = NoPacketShading, class Sample>
OPTIVOL_INLINE void integrate_walk_packets(const GridView<Sample>& g, const TransferFunctionView& tf,
                                           const MacrocellView& mc, const MarchStart& st, const Scheme& scheme,
                                           float ert_threshold, Accum& a, uint64_t& samples,
                                           const Shading& shading = {}) {
  PacketRay<Scheme, Shading, Sample> r;
  r.bind(g, tf, mc, scheme, ert_threshold);
  r.shading = &shading;
  r.begin(st, 0);
  while (r.state != r.Done)
    if (r.prepare()) r.compute();
  a = r.a;
  samples += r.samples;
}

// Rays in flight in integrate_rays_packets: two gave blobs 1.12x over one
// (ch2better 1.01-1.03x); four, ch2better 1.01-1.05x over two and blobs
// 1.01-1.02x (frames alternating in one process, docs/performance.md,
// "Sixteenth session"); six or eight, no more.
constexpr int kRaysInFlight = 4;

// Rays st[0..n-1] (shading[l] each), kRaysInFlight at a time in turn: each
// step prepares a packet of each ray, then computes them, so that some rays'
// loads are in flight while another's packet computes; a ray that ends hands
// its place to the next. Each ray's arithmetic is integrate_walk_packets'
// (the same image bit for bit). Results into a[l], samples[l].
template <class Scheme, class Shading = NoPacketShading, class Sample>
OPTIVOL_INLINE void integrate_rays_packets(const GridView<Sample>& g, const TransferFunctionView& tf,
                                           const MacrocellView& mc, const MarchStart* st, int n, const Scheme& scheme,
                                           float ert_threshold, Accum* a, uint64_t* samples, const Shading* shading) {
  using Cursor = PacketRay<Scheme, Shading, Sample>;
  Cursor rs[kRaysInFlight];
  int next = 0;
  for (Cursor& r : rs) r.bind(g, tf, mc, scheme, ert_threshold);
  auto start = [&](Cursor& r) {
    while (next < n && st[next].mode == MarchStart::None) {
      a[next] = Accum{};
      samples[next] = 0;
      ++next;
    }
    if (next == n) {
      r.state = Cursor::Idle;
      return;
    }
    r.shading = &shading[next];
    r.begin(st[next], next);
    ++next;
  };
  auto end = [&](Cursor& r) {
    if (r.state != Cursor::Done) return;
    a[r.id] = r.a;
    samples[r.id] = r.samples;
    start(r);
  };
  for (Cursor& r : rs) start(r);
  for (;;) {
    bool any = false, p[kRaysInFlight];
    for (int i = 0; i < kRaysInFlight; ++i) {
      any |= rs[i].state != Cursor::Idle;
      p[i] = rs[i].state != Cursor::Idle && rs[i].prepare();
    }
    if (!any) break;
    for (int i = 0; i < kRaysInFlight; ++i)
      if (p[i]) rs[i].compute();
    for (Cursor& r : rs) end(r);
  }
}

}  // namespace optivol

// Segment schemes for tetrahedral meshes (survey §2.3–2.5). Inside a linear
// tet the scalar f varies linearly along a ray segment, from f0 at its front to
// f1 at its back over length D; each scheme composites that segment into the
// accumulator front to back:
//  - constant:      Iteration B with the mean of the end optical properties;
//  - linear:        Williams–Max closed form, exact for a piecewise-linear TF:
//                   the segment is cut at the TF's breakpoints, where tau and
//                   the colour are linear along each piece (Williams, Max & Stein);
//  - preintegrated: the Röttger–Kraus–Ertl table (f_front, f_back, D);
//  - gauss:         n-point Gauss–Legendre for the emission integral, the
//                   optical depth to each node the integral of the
//                   polynomial through the n nodes' tau (exact for tau of
//                   degree n - 1 along the segment; the whole segment's depth
//                   for degree 2n - 1): n samples per segment;
//  - riemann/exact: Iteration A / B on sub-steps no longer than `substep`.
// Isosurfaces: the exact crossing of each isovalue on the linear segment cuts
// it, and a surface of opacity iso_opacity in the TF colour at the isovalue is
// composited there.
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>

#include "optivol/integrate/exact.h"
#include "optivol/integrate/linear.h"
#include "optivol/integrate/riemann.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render/composite.h"

namespace optivol {

enum class MeshScheme { Constant, Linear, Preintegrated, Gauss, Riemann, Exact };

// The pre-integration table: for scalar samples i, j (front, back) and length
// samples l, entry (E rgb, T) at ((i * n + j) * nl + l) * 4.
struct PreintegratedView {
  const float* data = nullptr;
  int32_t n = 0, nl = 0;
  float f_lo = 0, inv_df = 0;   // (n - 1) / (f_hi - f_lo)
  float l_max = 0, inv_dl = 0;  // (nl - 1) / l_max

  // Trilinear in (f_front, f_back, D), D <= l_max; scalars clamp to the range.
  OPTIVOL_HD inline SegmentResult lookup(float ff, float fb, float D) const {
    auto coord = [](float u, int32_t m, int32_t& i0, float& w) {
      u = u < 0.0f ? 0.0f : (u > float(m - 1) ? float(m - 1) : u);
      i0 = int32_t(u);
      if (i0 > m - 2) i0 = m - 2;
      w = u - float(i0);
    };
    int32_t i, j, l;
    float wi, wj, wl;
    coord((ff - f_lo) * inv_df, n, i, wi);
    coord((fb - f_lo) * inv_df, n, j, wj);
    coord(D * inv_dl, nl, l, wl);
    float acc[4] = {0, 0, 0, 0};
    for (int di = 0; di < 2; ++di)
      for (int dj = 0; dj < 2; ++dj) {
        const float w2 = (di ? wi : 1.0f - wi) * (dj ? wj : 1.0f - wj);
        const float* p = data + ((size_t(i + di) * size_t(n) + size_t(j + dj)) * size_t(nl) + size_t(l)) * 4;
        for (int c = 0; c < 4; ++c) acc[c] += w2 * ((1.0f - wl) * p[c] + wl * p[4 + c]);
      }
    return {Rgb(acc[0], acc[1], acc[2]), acc[3]};
  }
};

struct MeshOptics {
  TransferFunctionView tf;
  float substep = 0;  // riemann / exact
  int32_t gauss_n = 0;
  double gauss_x[16] = {}, gauss_w[16] = {};  // nodes and weights on [0, 1]
  // gauss_a[i * 16 + j] = int_0^{x_i} l_j: the depth to node i from the
  // samples at the nodes (l_j their Lagrange basis).
  double gauss_a[16 * 16] = {};
  PreintegratedView pre;
  const float* iso = nullptr;  // isovalues
  int32_t niso = 0;
  float iso_opacity = 1;
};

// The TF piece of a ray's last segment end: the next segment starts at that
// very scalar, so its piece is not looked up again.
struct PieceHint {
  float f = NAN;
  int32_t k = 0;
};

// The linear scheme's pieces of one segment: cut at the TF breakpoints
// between f0 and f1, each piece (length len > 0) with tau and the colour at
// its two ends, linear in between: piece(len, tau_a, tau_b, colour_a, colour_b).
template <class Piece>
OPTIVOL_HD OPTIVOL_INLINE void linear_pieces(const TransferFunctionView& tf, float D, float f0, float f1, Piece&& piece,
                                             PieceHint* hint = nullptr) {
  if (!(D > 0.0f)) return;
  auto cut = [&](int32_t k, float fa, float fb, float len) OPTIVOL_LAMBDA_INLINE {
    if (!(len > 0.0f)) return;
    const TfPiece& p = tf.piece[k];
    const float da = fa - p.x0, db = fb - p.x0;
    // (Comparisons, not fmaxf, which is a library call; NaN gives 0 as fmaxf does.)
    const float ua = p.tau0 + da * p.dtau, ub = p.tau0 + db * p.dtau;
    const float ta = ua > 0.0f ? ua : 0.0f, tb = ub > 0.0f ? ub : 0.0f;
    piece(len, ta, tb, Rgb(p.r0 + da * p.dr, p.g0 + da * p.dg, p.b0 + da * p.db),
          Rgb(p.r0 + db * p.dr, p.g0 + db * p.dg, p.b0 + db * p.db));
  };
  const int32_t k0 = hint && hint->f == f0 ? hint->k : tf.piece_index(f0), k1 = tf.piece_index(f1);
  if (hint) *hint = {f1, k1};
  if (k0 == k1) {
    cut(k0, f0, f1, D);
    return;
  }
  // Piece k covers [x[k-1], x[k]); the crossings are the breakpoints between.
  const float inv = 1.0f / (f1 - f0);
  float s_prev = 0.0f, f_prev = f0;
  const int32_t step = k1 > k0 ? 1 : -1;
  for (int32_t k = k0; k != k1; k += step) {
    const float xb = step > 0 ? tf.x[k] : tf.x[k - 1];
    const float s = (xb - f0) * inv;
    cut(k, f_prev, xb, (s - s_prev) * D);
    s_prev = s;
    f_prev = xb;
  }
  cut(k1, f_prev, f1, (1.0f - s_prev) * D);
}

// One piece by the Williams–Max closed form (thin pieces in float:
// williams_max_thin; else the double form). Always inlined, so the float form
// rounds as the including translation unit says (an out-of-line copy is one
// the linker picks from any unit, with its own contraction of multiply-adds).
OPTIVOL_HD OPTIVOL_INLINE SegmentResult linear_piece(float len, float ta, float tb, Rgb ra, Rgb rb,
                                                     bool premultiplied) {
  SegmentResult r;
  if (williams_max_thin(len, ta, tb, ra, rb, premultiplied, r.E, r.T)) return r;
  const float ca[3] = {ra.x, ra.y, ra.z}, cb[3] = {rb.x, rb.y, rb.z};
  const LinearSegmentResult w = williams_max(len, ta, tb, ca, cb, premultiplied);
  return {Rgb(float(w.E[0]), float(w.E[1]), float(w.E[2])), float(w.T)};
}

// The linear scheme on one segment: its pieces composited in order (always
// inlined, as linear_piece is: preintegration.cpp, which contracts, calls it too).
OPTIVOL_HD OPTIVOL_INLINE void linear_segment(const TransferFunctionView& tf, float D, float f0, float f1, Accum& a) {
  linear_pieces(tf, D, f0, f1, [&](float len, float ta, float tb, Rgb ra, Rgb rb) OPTIVOL_LAMBDA_INLINE {
    composite_behind(a, linear_piece(len, ta, tb, ra, rb, tf.premultiplied));
  });
}

// The optical properties at the last segment's back end: a ray's next segment
// starts at that very scalar, so the TF is evaluated once per point.
struct OpticalCache {
  float f = 0;
  Optical o;
  bool valid = false;
  OPTIVOL_HD OPTIVOL_INLINE Optical at(const TransferFunctionView& tf, float v) {
    if (!(valid && f == v)) {
      f = v;
      o = tf(v);
      valid = true;
    }
    return o;
  }
};

// Whether a scheme samples the source term (works with any optical function
// along the segment); linear and preintegrated need a 1D TF of the scalar.
constexpr bool samples_source(MeshScheme s) { return s != MeshScheme::Linear && s != MeshScheme::Preintegrated; }

// A segment of length D whose optical properties at fraction x in [0, 1]
// are at(x), by a sampling scheme:
// the same rules as mesh_segment with at(x) in place of tf(f0 + x (f1 - f0)).
template <MeshScheme S, class At>
OPTIVOL_HD inline void sampled_segment(const MeshOptics& m, float D, const At& at, Accum& a) {
  static_assert(samples_source(S), "linear and preintegrated integrate a 1D TF of the scalar");
  if (!(D > 0.0f)) return;
  if constexpr (S == MeshScheme::Constant) {
    composite_behind(a, Exact::integrate({D, 0.0f, 1.0f, at(0.0f), at(1.0f)}));
  } else if constexpr (S == MeshScheme::Riemann || S == MeshScheme::Exact) {
    const float fn = ceilf(D / m.substep);
    const int32_t n = fn < 1.0f ? 1 : (fn > 1e6f ? 1000000 : int32_t(fn));
    const float h = D / float(n), inv = 1.0f / float(n);
    Optical front = at(0.0f);
    for (int32_t i = 1; i <= n; ++i) {
      const Optical back = at(i == n ? 1.0f : float(i) * inv);
      const Segment seg{h, 0.0f, 0.0f, front, back};
      composite_behind(a, S == MeshScheme::Riemann ? Riemann::integrate(seg) : Exact::integrate(seg));
      front = back;
    }
  } else {
    // E = D sum_i w_i C(x_i) exp(-phi(x_i)), phi(x_i) = D sum_j a_ij tau(x_j):
    // the optical properties at the n nodes only, the depth to each node
    // the integral of their interpolating polynomial.
    Optical o[16];
    double depth = 0.0;
    for (int32_t j = 0; j < m.gauss_n; ++j) {
      o[j] = at(float(m.gauss_x[j]));
      depth += m.gauss_w[j] * double(o[j].tau);
    }
    double E[3] = {0, 0, 0};
    for (int32_t i = 0; i < m.gauss_n; ++i) {
      double phi = 0.0;
      for (int32_t j = 0; j < m.gauss_n; ++j) phi += m.gauss_a[i * 16 + j] * double(o[j].tau);
      const double w = m.gauss_w[i] * std::exp(-double(D) * phi);
      E[0] += w * double(o[i].C.x);
      E[1] += w * double(o[i].C.y);
      E[2] += w * double(o[i].C.z);
    }
    composite_behind(a, {Rgb(float(E[0] * D), float(E[1] * D), float(E[2] * D)), float(std::exp(-double(D) * depth))});
  }
}

template <MeshScheme S>
OPTIVOL_HD inline void mesh_segment(const MeshOptics& m, float D, float f0, float f1, Accum& a, OpticalCache& oc) {
  if (!(D > 0.0f)) return;
  const TransferFunctionView& tf = m.tf;
  if constexpr (S == MeshScheme::Linear) {
    linear_segment(tf, D, f0, f1, a);
  } else if constexpr (S == MeshScheme::Preintegrated) {
    // Segments longer than the table's range are cut into equal pieces.
    const float fn = ceilf(D / m.pre.l_max);
    const int32_t n = fn < 1.0f ? 1 : int32_t(fn);
    const float h = D / float(n), df = (f1 - f0) / float(n);
    for (int32_t i = 0; i < n; ++i) {
      const float fa = f0 + df * float(i), fb = i + 1 == n ? f1 : fa + df;
      const SegmentResult r = m.pre.lookup(fa, fb, h);
      composite_behind(a, r);
    }
  } else {
    // The sampling schemes on the TF of the linear scalar; the ends through
    // the cache (a ray's next segment starts at this one's back value).
    const float df = f1 - f0;
    sampled_segment<S>(
        m, D, [&](float x) { return x == 0.0f ? oc.at(tf, f0) : (x == 1.0f ? oc.at(tf, f1) : tf(f0 + df * x)); }, a);
  }
}

// One tet segment with isosurfaces: cut at each isovalue crossing, in ray
// order. A crossing belongs to the segment where (f >= v) changes, so a
// crossing exactly at a shared face is composited once.
template <MeshScheme S>
OPTIVOL_HD inline void mesh_segment_iso(const MeshOptics& m, float D, float f0, float f1, Accum& a, OpticalCache& oc) {
  if (m.niso == 0) {
    mesh_segment<S>(m, D, f0, f1, a, oc);
    return;
  }
  float xs[8];
  float vs[8];
  int32_t nx = 0;
  for (int32_t k = 0; k < m.niso && nx < 8; ++k) {
    const float v = m.iso[k];
    if ((f0 >= v) == (f1 >= v)) continue;
    float x = (v - f0) / (f1 - f0);
    x = x < 0.0f ? 0.0f : (x > 1.0f ? 1.0f : x);
    int32_t i = nx++;
    while (i > 0 && xs[i - 1] > x) {
      xs[i] = xs[i - 1];
      vs[i] = vs[i - 1];
      --i;
    }
    xs[i] = x;
    vs[i] = v;
  }
  float x_prev = 0.0f, f_prev = f0;
  for (int32_t i = 0; i < nx; ++i) {
    mesh_segment<S>(m, (xs[i] - x_prev) * D, f_prev, vs[i], a, oc);
    const Rgb c = m.tf.color(vs[i]);
    composite_behind(a, {c * m.iso_opacity, 1.0f - m.iso_opacity});
    x_prev = xs[i];
    f_prev = vs[i];
  }
  mesh_segment<S>(m, (1.0f - x_prev) * D, f_prev, f1, a, oc);
}

// Calls fn(std::integral_constant<MeshScheme, s>{}) (kernels are templates on the scheme).
template <class Fn>
void with_mesh_scheme(MeshScheme s, Fn&& fn) {
  switch (s) {
    case MeshScheme::Constant: fn(std::integral_constant<MeshScheme, MeshScheme::Constant>{}); break;
    case MeshScheme::Linear: fn(std::integral_constant<MeshScheme, MeshScheme::Linear>{}); break;
    case MeshScheme::Preintegrated: fn(std::integral_constant<MeshScheme, MeshScheme::Preintegrated>{}); break;
    case MeshScheme::Gauss: fn(std::integral_constant<MeshScheme, MeshScheme::Gauss>{}); break;
    case MeshScheme::Riemann: fn(std::integral_constant<MeshScheme, MeshScheme::Riemann>{}); break;
    case MeshScheme::Exact: fn(std::integral_constant<MeshScheme, MeshScheme::Exact>{}); break;
  }
}

}  // namespace optivol

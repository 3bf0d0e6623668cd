// CPU packet kernel for the most common grid configuration: post-
// classification of float32 samples, trilinear reconstruction, front to back.
// It walks the same lattice ranges as march_grid (traverse/grid_march.h) but
// takes 16 consecutive samples of a ray at once: positions, trilinear
// reconstruction (gathers), the transfer function (gathers into its piece
// table) and the segment scheme run in SIMD lanes, and only the compositing
// with its early-termination test stays serial, segment by segment, exactly
// as in the scalar estimator. The formulas are the scalar ones: the schemes'
// `lanes` functions and the same exponentials (math/exp.h).
#pragma once

#include <cstdint>
#include <type_traits>

#include "optivol/backend/cpu/simd.h"
#include "optivol/field/grid.h"
#include "optivol/light/shade_lanes.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render/composite.h"
#include "optivol/traverse/grid_march.h"

namespace optivol {

using PL = Lanes<V16f>;

// The cells and fractions of 16 voxel positions (same clamping as
// GridView::cell): b is the index of each cell's first corner.
struct CellLanes {
  V16i b;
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
  V16i i, j, k;
  CellLanes c;
  cell(ux, nx, i, c.fx);
  cell(uy, ny, j, c.fy);
  cell(uz, nz, k, c.fz);
  c.b = i + j * nx + k * (nx * ny);
  return c;
}

// Trilinear interpolation of the float array p (nx by ny slices, `stride`
// floats per grid point) at the cells c: the grid's samples (stride 1) or one
// component of the gradient volume (stride 3), in GridView::trilinear's and
// GradientView::at's order of operations.
OPTIVOL_INLINE V16f interpolate_lanes(const float* p, int32_t nx, int32_t ny, int32_t stride, const CellLanes& c) {
  const int32_t sy = nx, sz = nx * ny;
  const V16i b = c.b * stride;
  const V16f c000 = PL::gather(p, b), c100 = PL::gather(p, b + stride);
  const V16f c010 = PL::gather(p, b + sy * stride), c110 = PL::gather(p, b + (sy + 1) * stride);
  const V16f c001 = PL::gather(p, b + sz * stride), c101 = PL::gather(p, b + (sz + 1) * stride);
  const V16f c011 = PL::gather(p, b + (sz + sy) * stride), c111 = PL::gather(p, b + (sz + sy + 1) * stride);
  const V16f c00 = c000 + c.fx * (c100 - c000), c10 = c010 + c.fx * (c110 - c010);
  const V16f c01 = c001 + c.fx * (c101 - c001), c11 = c011 + c.fx * (c111 - c011);
  const V16f c0 = c00 + c.fy * (c10 - c00), c1 = c01 + c.fy * (c11 - c01);
  return c0 + c.fz * (c1 - c0);
}

// Trilinear reconstruction on 16 lanes.
OPTIVOL_INLINE V16f trilinear_lanes(const GridView<float>& g, V16f ux, V16f uy, V16f uz) {
  return interpolate_lanes(g.data, g.nx, g.ny, 1, cell_lanes(g.nx, g.ny, g.nz, ux, uy, uz));
}

// The packet kernel's shading: none, or the lane source term of
// light/shade_lanes.h with the precomputed gradient volume.
struct NoPacketShading {};
struct PacketShading {
  const float* grad = nullptr;  // the gradient volume, x y z per grid point (world units)
  RayShading ray;
};

// TransferFunctionView::operator() on 16 lanes.
OPTIVOL_INLINE void classify_lanes(const TransferFunctionView& tf, V16f v, V16f& tau, Rgb3<V16f>& C) {
  const V16i below = !(v >= tf.x0);  // also NaN
  V16f fb = (v - tf.x0) * tf.inv_w;
  fb = fb < 0.0f ? PL::splat(0.0f) : fb;
  V16i b = PL::trunc(fb);
  b = b > tf.nbins - 1 ? PL::splat_i(tf.nbins - 1) : b;
  // Neighbouring samples of a smooth field usually fall in one piece: find
  // lane 0's piece with scalar code and, if every lane lies in its interval,
  // broadcast that piece instead of gathering the table.
  const float v0 = v[0];
  const int32_t k0 = tf.piece_index(v0);
  const float lo = k0 > 0 ? tf.x[k0 - 1] : -INFINITY, hi = tf.x[k0];  // piece k covers [x[k-1], x[k])
  bool same = true;
  const V16i inside = (v >= lo) & (v < hi);
  for (int l = 0; l < PL::width; ++l) same &= inside[l] != 0;
  if (same) {
    const TfPiece& q = tf.piece[k0];
    const V16f d = v - q.x0;
    tau = q.tau0 + d * q.dtau;
    C.r = q.r0 + d * q.dr;
    C.g = q.g0 + d * q.dg;
    C.b = q.b0 + d * q.db;
  } else {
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

// Integrates the segments of samples ka..kb of one lattice, front to back,
// into `a`; returns false when early ray termination stopped the ray.
template <class Scheme, class Shading = NoPacketShading>
OPTIVOL_INLINE bool integrate_range_packets(const GridView<float>& g, const TransferFunctionView& tf,
                                            const RayLattice& lat, int64_t ka, int64_t kb, float ert_threshold,
                                            Accum& a, uint64_t& samples, const Shading& shading = {}) {
  constexpr int W = PL::width;
  float prev_t = 0, prev_tau = 0, prev_r = 0, prev_g = 0, prev_b = 0;
  bool have_prev = false;
  alignas(64) float E_r[W], E_g[W], E_b[W], T_s[W];
  for (int64_t k = ka; k <= kb; k += W) {
    const int n = kb - k + 1 < W ? int(kb - k + 1) : W;
    // Sample parameters, as RayLattice::t_of.
    const V16f kk = PL::iota() + float(k);
    V16f t = lat.t_in + (kk + lat.u) * lat.dt;
    t = t < lat.t_out ? t : PL::splat(lat.t_out);
    t = kk < 0.0f ? PL::splat(lat.t_in) : t;
    t = kk >= float(lat.K) ? PL::splat(lat.t_out) : t;
    const V16f ux = lat.u0.x + lat.du.x * t, uy = lat.u0.y + lat.du.y * t, uz = lat.u0.z + lat.du.z * t;
    V16f tau;
    Rgb3<V16f> C;
    const CellLanes cells = cell_lanes(g.nx, g.ny, g.nz, ux, uy, uz);
    classify_lanes(tf, interpolate_lanes(g.data, g.nx, g.ny, 1, cells), tau, C);
    if constexpr (std::is_same_v<Shading, PacketShading>) {
      // Survey §3: the source term lit at each sample, unless all are dark.
      bool dark = true;
      for (int l = 0; l < PL::width; ++l) dark &= C.r[l] == 0.0f && C.g[l] == 0.0f && C.b[l] == 0.0f;
      if (!dark) {
        const V16f gx = interpolate_lanes(shading.grad, g.nx, g.ny, 3, cells);
        const V16f gy = interpolate_lanes(shading.grad + 1, g.nx, g.ny, 3, cells);
        const V16f gz = interpolate_lanes(shading.grad + 2, g.nx, g.ny, 3, cells);
        shade_lanes(shading.ray, gx, gy, gz, ux, uy, uz, C);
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
    Scheme::lanes(ds, PL::shift_in(tau, prev_tau), C_f, tau, C, E, T);
    // Compositing, front to back: with Tx_l the product of the segments'
    // transmittances before l in this packet, L += T sum_l Tx_l E_l and
    // T *= prod_l T_l (survey §2.2). Lanes without a segment get E = 0, T = 1.
    const V16f lane = PL::iota();
    const V16i valid = (lane >= float(have_prev ? 0 : 1)) & (lane < float(n));
    T = valid ? T : PL::splat(1.0f);
    const V16f incl = PL::prefix_product(T);
    if (!(a.T * incl[n - 1] < ert_threshold)) {
      const V16f w = valid ? PL::shift_by<1>(incl, 1.0f) * a.T : PL::splat(0.0f);
      a.L.x += PL::sum(E.r * w);
      a.L.y += PL::sum(E.g * w);
      a.L.z += PL::sum(E.b * w);
      a.T *= incl[n - 1];
    } else {
      // This packet ends the ray: composite serially to stop at the exact
      // segment where T falls below the threshold, as emission_absorption does.
      *reinterpret_cast<V16f*>(E_r) = E.r;
      *reinterpret_cast<V16f*>(E_g) = E.g;
      *reinterpret_cast<V16f*>(E_b) = E.b;
      *reinterpret_cast<V16f*>(T_s) = T;
      for (int l = have_prev ? 0 : 1; l < n; ++l) {
        a.L.x += E_r[l] * a.T;
        a.L.y += E_g[l] * a.T;
        a.L.z += E_b[l] * a.T;
        a.T *= T_s[l];
        if (a.T < ert_threshold) return false;
      }
    }
    prev_t = t[n - 1];
    prev_tau = tau[n - 1];
    prev_r = C.r[n - 1];
    prev_g = C.g[n - 1];
    prev_b = C.b[n - 1];
    have_prev = true;
  }
  return true;
}

}  // namespace optivol

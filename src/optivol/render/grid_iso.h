// Exact isosurfaces of the trilinear interpolant on a regular grid (survey
// §2.5 and §3.1; Parker et al. 1998, Marmitt et al. 2004). Inside cell
// (i, j, k) the ray u(t) = u0 + t du runs through local coordinates
// p(t) = a + t d, and the trilinear interpolant along it,
//   f(t) = sum over corners c_xyz W_x(p_x) W_y(p_y) W_z(p_z),  W_1 = p, W_0 = 1 - p,
// is a cubic in t. Its roots are found per cell in double precision: the
// derivative's roots split the cell's interval into monotone pieces, and the
// first piece whose ends bracket the isovalue is bisected to the last bit.
// Cells whose corner range misses every isovalue are skipped, a macrocell at
// a time, with the same DDA as the ray marcher.
//
// Each crossing is a surface of opacity iso_opacity in the TF colour at the
// isovalue, shaded with the chosen model at the hit (normal: the gradient
// estimator there), composited front to back. Tangent touches without a sign
// change are not crossings (a set of rays of measure zero).
#pragma once

#include <cmath>
#include <cstdint>

#include "optivol/core/affine.h"
#include "optivol/core/clip.h"
#include "optivol/field/grid.h"
#include "optivol/light/shade.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render/composite.h"
#include "optivol/render/emission_absorption.h"
#include "optivol/traverse/grid_march.h"

namespace optivol {

struct Cubic {
  double c[4] = {0, 0, 0, 0};  // c0 + c1 s + c2 s^2 + c3 s^3
  OPTIVOL_HD OPTIVOL_INLINE double operator()(double s) const { return ((c[3] * s + c[2]) * s + c[1]) * s + c[0]; }
};

// The trilinear interpolant of cell (i, j, k) along p(s) = a + s d (local
// cell coordinates), minus `iso`.
template <class Corners>
OPTIVOL_HD inline Cubic cell_cubic(const Corners& g, int i, int j, int k, const double a[3], const double d[3],
                                   double iso) {
  Cubic r;
  for (int n = 0; n < 8; ++n) {
    const int b[3] = {n & 1, (n >> 1) & 1, n >> 2};
    // (p0 + p1 s) for each axis' weight, multiplied out.
    double q[4] = {1, 0, 0, 0};
    for (int ax = 0; ax < 3; ++ax) {
      const double w0 = b[ax] ? a[ax] : 1 - a[ax], w1 = b[ax] ? d[ax] : -d[ax];
      for (int m = 3; m >= 1; --m) q[m] = q[m] * w0 + q[m - 1] * w1;
      q[0] *= w0;
    }
    const double v = g.at(i + b[0], j + b[1], k + b[2]);
    for (int m = 0; m < 4; ++m) r.c[m] += v * q[m];
  }
  r.c[0] -= iso;
  return r;
}

// The first s in [lo, hi] where f reaches zero with a sign change (or is
// zero at lo); false if none.
OPTIVOL_HD inline bool first_root(const Cubic& f, double lo, double hi, double& root) {
  // Breakpoints: the derivative's roots inside (lo, hi).
  double bp[4];
  int nb = 0;
  bp[nb++] = lo;
  const double A = 3 * f.c[3], B = 2 * f.c[2], C = f.c[1];
  double r[2];
  int nr = 0;
  if (std::fabs(A) > 1e-300) {
    const double disc = B * B - 4 * A * C;
    if (disc > 0) {
      const double sq = std::sqrt(disc);
      const double qq = -0.5 * (B + (B >= 0 ? sq : -sq));  // stable quadratic roots
      r[nr++] = qq / A;
      if (qq != 0) r[nr++] = C / qq;
    }
  } else if (std::fabs(B) > 1e-300) {
    r[nr++] = -C / B;
  }
  if (nr == 2 && r[0] > r[1]) {
    const double t = r[0];
    r[0] = r[1];
    r[1] = t;
  }
  for (int m = 0; m < nr; ++m)
    if (r[m] > lo && r[m] < hi) bp[nb++] = r[m];
  bp[nb++] = hi;
  for (int m = 0; m + 1 < nb; ++m) {
    double a = bp[m], b = bp[m + 1];
    double fa = f(a), fb = f(b);
    if (fa == 0) {
      root = a;
      return true;
    }
    if ((fa < 0) == (fb < 0) && fb != 0) continue;
    // Bisection to the last representable split (monotone piece).
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (a + b);
      if (!(mid > a && mid < b)) break;
      const double fm = f(mid);
      if ((fm < 0) == (fa < 0) && fm != 0) {
        a = mid;
        fa = fm;
      } else {
        b = mid;
      }
    }
    root = b;
    return true;
  }
  return false;
}

// Visits the crossings of the isovalues along the voxel-space ray
// u(t) = u0 + t du for t in [t_in, t_out], in ray order: visit(t, k, cell)
// with the crossing's world t, the isovalue's index and the cell; returns
// false to stop. The lattice's samples: g.at(i, j, k) (any reader: a dense
// grid's view, a sparse tree's accessor), its cells (i, j, k) with
// cell_lo <= (i, j, k) <= cell_hi; runs(u0, du, t_in, t_out, fn) hands
// fn(ra, rb) -> bool the intervals whose value range may hold an isovalue
// (a dense grid's macrocells, a sparse tree's regions), in order.
template <class Corners, class Runs, class Visit>
OPTIVOL_HD inline void iso_crossings_in(const Corners& g, const int cell_lo[3], const int cell_hi[3], Runs&& runs,
                                        const float* iso, int32_t niso, Vec3 u0, Vec3 du, float t_in, float t_out,
                                        Visit&& visit) {
  double t_last = -1e300;  // crossings at or before it were visited (a root on a shared face)
  bool go = true;
  const float margin = 1e-4f * (t_out - t_in) + 1e-6f;
  runs(u0, du, t_in, t_out, [&](float ra, float rb) {
    ra = ra - margin > t_in ? ra - margin : t_in;
    rb = rb + margin < t_out ? rb + margin : t_out;
    // Cell DDA over [ra, rb], starting in the cell that holds u(ra).
    const Vec3 us = u0 + du * ra;
    int c[3], step[3];
    double tmax[3], tdelta[3];
    for (int ax = 0; ax < 3; ++ax) {
      int ci = int(std::floor(us[ax]));
      ci = ci < cell_lo[ax] ? cell_lo[ax] : (ci > cell_hi[ax] ? cell_hi[ax] : ci);
      c[ax] = ci;
      const double v = du[ax];
      if (v > 0) {
        step[ax] = 1;
        tmax[ax] = ra + (double(ci + 1) - us[ax]) / v;
        tdelta[ax] = 1.0 / v;
      } else if (v < 0) {
        step[ax] = -1;
        tmax[ax] = ra + (double(ci) - us[ax]) / v;
        tdelta[ax] = -1.0 / v;
      } else {
        step[ax] = 0;
        tmax[ax] = 1e300;
        tdelta[ax] = 1e300;
      }
    }
    for (;;) {
      const int ax = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : (tmax[1] < tmax[2] ? 1 : 2);
      const double te = tmax[ax] < rb ? tmax[ax] : double(rb);
      // The cell's corner range: skip it unless an isovalue lies within.
      float lo = 3e38f, hi = -3e38f;
      for (int m = 0; m < 8; ++m) {
        const float v = g.at(c[0] + (m & 1), c[1] + ((m >> 1) & 1), c[2] + (m >> 2));
        lo = v < lo ? v : lo;
        hi = v > hi ? v : hi;
      }
      bool any = false;
      for (int32_t q = 0; q < niso; ++q) any |= iso[q] >= lo && iso[q] <= hi;
      if (any) {
        // The exact slab interval of the cell, in s = t - t0 from its entry.
        double t0 = t_in, t1 = t_out;
        double a[3], d[3];
        for (int k = 0; k < 3; ++k) {
          const double o = double(u0[k]) - double(c[k]), v = du[k];
          if (v != 0) {
            double x0 = (0 - o) / v, x1 = (1 - o) / v;
            if (x0 > x1) {
              const double s = x0;
              x0 = x1;
              x1 = s;
            }
            t0 = x0 > t0 ? x0 : t0;
            t1 = x1 < t1 ? x1 : t1;
          }
          a[k] = o;
          d[k] = v;
        }
        if (t1 > t0) {
          for (int k = 0; k < 3; ++k) a[k] += d[k] * t0;
          // All isovalues' first roots in this cell, the earliest first.
          for (;;) {
            double best = 1e300;
            int32_t which = -1;
            // Strictly after the last crossing, by a margin far below any
            // feature (a root on a shared face is found by one cell only).
            const double eps = 1e-9 * (t1 - t0) + 1e-13 * std::fabs(t_last);
            const double lo_s = t_last + eps > t0 ? t_last + eps - t0 : 0.0;
            for (int32_t q = 0; q < niso; ++q) {
              if (!(iso[q] >= lo && iso[q] <= hi)) continue;
              const Cubic f = cell_cubic(g, c[0], c[1], c[2], a, d, double(iso[q]));
              double s;
              if (lo_s < t1 - t0 && first_root(f, lo_s, t1 - t0, s) && s < best) {
                best = s;
                which = q;
              }
            }
            if (which < 0) break;
            t_last = t0 + best;
            if (!visit(t_last, which, c)) {
              go = false;
              return false;
            }
          }
        }
      }
      if (te >= rb) break;
      c[ax] += step[ax];
      if (c[ax] < cell_lo[ax] || c[ax] > cell_hi[ax]) break;
      tmax[ax] += tdelta[ax];
    }
    return go;
  });
}

// On a dense grid: its samples, cells [0, n - 2], and the runs of the
// macrocells `mc` does not mark (those whose range holds no isovalue).
template <class Visit>
OPTIVOL_HD inline void iso_crossings(const GridView<float>& g, const MacrocellView& mc, const float* iso, int32_t niso,
                                     Vec3 u0, Vec3 du, float t_in, float t_out, Visit&& visit) {
  const int lo[3] = {0, 0, 0}, hi[3] = {g.nx - 2, g.ny - 2, g.nz - 2};
  iso_crossings_in(
      g, lo, hi, [&](Vec3 o, Vec3 d, float a, float b, auto&& fn) { walk_macrocells<true>(mc, o, d, a, b, fn); }, iso,
      niso, u0, du, t_in, t_out, visit);
}

// The isosurface tracer: a classifier-like object that render_grid_tiles
// hands whole rays (trace_grid_ray calls trace).
// Where a tracer's rays meet a grid's samples: the map of the rays' frame
// to voxel coordinates ((x - origin) / spacing on axis-aligned and rotated
// grids, in their frame; A^-1 on sheared ones, in world), so the ray u0 + t
// du in voxels keeps the ray's parameter t (world units); the voxel box
// [0, n - 1]^3; the clip region in voxel coordinates (none: n = 0); and the
// map of the gradient source's gradients to the rays' frame (the identity
// where the source divides by the spacing; A^-T where it differentiates in
// index units: a gradient is a covector).
struct VoxelFrame {
  Vec3 origin;     // the world (frame) position of voxel (0, 0, 0)
  Affine3 linear;  // x - origin to voxels (t unused)
  Bbox box;
  ClipRegion clip;
  Affine3 normal_map;
  float min_edge = 1;  // the smallest voxel edge (world units)
  float diagonal = 1;  // the box's diagonal (world units)

  // The grid's own frame: origin and spacing; `frame_clip` in that frame.
  static VoxelFrame of(const GridView<float>& g, const ClipRegion* frame_clip) {
    VoxelFrame v;
    v.origin = g.origin;
    v.linear = Affine3::scale_translate(g.inv_spacing, Vec3());
    v.box = {Vec3(0, 0, 0), Vec3(float(g.nx - 1), float(g.ny - 1), float(g.nz - 1))};
    if (frame_clip) v.clip = frame_clip->in_frame(Affine3::scale_translate(g.spacing, g.origin));
    v.min_edge = std::fmin(g.spacing.x, std::fmin(g.spacing.y, g.spacing.z));
    v.diagonal = length((v.box.hi - v.box.lo) * g.spacing);
    return v;
  }
  // A grid placed by `a` (index to world), read through an index-unit view;
  // `world_clip` in world coordinates.
  static VoxelFrame placed(const Affine3& a, const Affine3& inv, const int64_t dims[3], const ClipRegion& world_clip) {
    VoxelFrame v;
    v.origin = a.t;
    v.linear = inv;
    v.box = {Vec3(0, 0, 0), Vec3(float(dims[0] - 1), float(dims[1] - 1), float(dims[2] - 1))};
    v.clip = world_clip.in_frame(a);
    v.normal_map = inv.linear_transpose();
    v.min_edge = std::fmin(length(a.column(0)), std::fmin(length(a.column(1)), length(a.column(2))));
    v.diagonal = length(a.linear(v.box.hi - v.box.lo));
    return v;
  }
  OPTIVOL_HD OPTIVOL_INLINE Vec3 voxel(Vec3 x) const { return linear.linear(x - origin); }
  OPTIVOL_HD OPTIVOL_INLINE Vec3 normal(Vec3 g) const { return normal_map.linear(g); }
  // The ray in voxels and where it meets the box inside the clip region.
  OPTIVOL_HD OPTIVOL_INLINE bool meets(const Ray& r, Vec3& u0, Vec3& du, float& a, float& b) const {
    u0 = voxel(r.o);
    du = linear.linear(r.d);
    const Ray ur{u0, du};
    return intersect(box, ur, a, b) && (!clip.active() || clip_ray(clip, ur, a, b)) && a < b;
  }
};

// One crossing composited front to back into acc: the TF's colour c at the
// isovalue, shaded at p (world) on the gradient that grad() gives (asked
// only when a surface model needs it) and seen along view, with the
// surfaces' opacity. Returns whether the ray goes on (early termination).
template <class Grad>
OPTIVOL_HD OPTIVOL_INLINE bool composite_iso_hit(Accum& acc, Rgb c, float opacity, bool shaded,
                                                 const ShadingSetup& shading, Vec3 p, Vec3 view, Grad&& grad,
                                                 float ert_threshold) {
  if (shaded) {
    const Vec3 g = shading.use_phase ? Vec3() : grad();
    if (shading.model == ShadingModel::Gooch)
      c = gooch(shading, g, p, view, Optical{1.0f, c});
    else
      c = c * reflected(shading, g, p, view);
  }
  composite_behind(acc, {c * opacity, 1.0f - opacity});
  return acc.T >= ert_threshold && acc.T > 0.0f;
}

struct IsoSurfaceTracer {
  GridView<float> grid;
  VoxelFrame frame;
  TransferFunctionView tf;
  MacrocellView mc;
  const float* iso = nullptr;
  int32_t niso = 0;
  float opacity = 1;
  bool shaded = false;
  ShadingSetup shading;
  GradientSource grad;
  float ert_threshold = 0;

  // job: the frame's background (job.ea.background).
  template <class Job>
  OPTIVOL_HD inline RayRadiance trace(const Job& job, const Ray& ray) const {
    RayRadiance out;
    Accum acc;
    float t_in, t_out;
    Vec3 u0, du;
    // The clip region narrows the ray: the surfaces are cut exactly where
    // it ends.
    if (frame.meets(ray, u0, du, t_in, t_out)) {
      iso_crossings(grid, mc, iso, niso, u0, du, t_in, t_out, [&](double t, int32_t q, const int*) {
        ++out.samples;
        const float th = float(t);
        return composite_iso_hit(
            acc, tf.color(iso[q]), opacity, shaded, shading, ray.o + ray.d * th, -ray.d,
            [&] { return frame.normal(grad.at(u0 + du * th)); }, ert_threshold);
      });
    }
    out.L = acc.L + job.ea.background * acc.T;
    out.T = acc.T;
    return out;
  }
};

}  // namespace optivol

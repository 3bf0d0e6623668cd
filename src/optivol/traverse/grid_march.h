// Ray marching through a regular grid (survey §2.2): the ray's part inside the
// grid box [t_in, t_out] is cut at samples t_k = t_in + (k + u) dt, k = 0..K-1,
// with u in (0, 1] (u = 1 - jitter), plus the box boundaries themselves
// (k = -1 and k = K), so the first and last partial steps are integrated
// rather than dropped. Each consecutive pair of samples is one Segment handed
// to `visit`, front to back or back to front.
//
// Empty-space skipping: a 3D DDA walks the macrocells along the ray and merges
// consecutive non-empty ones into runs; only the segments that overlap a run
// are integrated. A segment outside every run lies wholly in empty macrocells,
// where tau = C = 0 at both its ends, so every scheme gives it E = 0, T = 1
// exactly and skipping it leaves the image bit-identical (macrocell.h). Runs
// are widened by a small margin so that rounding in the DDA near macrocell
// faces can only add segments, never drop one.
#pragma once

#include <cstdint>

#include "optivol/core/clip.h"
#include "optivol/core/lanes.h"
#include "optivol/core/ray.h"
#include "optivol/integrate/segment.h"
#include "optivol/traverse/macrocell.h"

namespace optivol {

struct MarchSetup {
  float dt = 0.01f;        // step in world units
  bool skip_empty = true;  // use the macrocell mask
  // The clip region in the march's frame (core/clip.h; null: none): the
  // lattice starts where the ray enters the clipped box and ends where it
  // leaves, so the cut is exact.
  const ClipRegion* clip = nullptr;
};

// 1 / va for the walk's faces (0 for 0: a zero component never reaches a
// face), on one float or on lanes of rays. One reciprocal per axis and ray
// (the walk's divisions, at every entry and leap, were a measurable part of
// a ray's set-up).
template <class F>
OPTIVOL_HD OPTIVOL_INLINE F macro_reciprocal(F va) {
  using L = Lanes<F>;
  return L::select((va > L::splat(0.0f)) | (va < L::splat(0.0f)), L::splat(1.0f) / va, L::splat(0.0f));
}

// One axis of a walk's cell (the macrocell holding coordinate u, among m)
// for the DDA from origin coordinate oa with velocity va (iva =
// macro_reciprocal(va)), on one float or on lanes of rays (Lanes<F>;
// march_start_lanes): the cell, the parameter (from the origin) of the
// cell's next face and the parameter per cell. The same operations for every
// F, so lanes equal the scalar walk's start bit for bit.
template <class F>
OPTIVOL_HD OPTIVOL_INLINE void macro_axis(F u, F oa, F va, F iva, int32_t m, typename Lanes<F>::I& c, F& t_max,
                                          F& t_delta) {
  using L = Lanes<F>;
  using I = typename L::I;
  // MacrocellView::cell_of.
  I k = L::trunc(u) >> kMacroShift;
  k = L::select_i(k < L::splat_i(0), L::splat_i(0), k);
  c = L::select_i(k >= L::splat_i(m), L::splat_i(m - 1), k);
  const auto pos = va > L::splat(0.0f), neg = va < L::splat(0.0f);
  const F face = L::to_float(L::select_i(pos, (c + L::splat_i(1)) << kMacroShift, c << kMacroShift));
  t_max = L::select(pos | neg, (face - oa) * iva, L::splat(3.0e38f));
  t_delta =
      L::select(pos, L::splat(float(kMacro)) * iva, L::select(neg, -L::splat(float(kMacro)) * iva, L::splat(3.0e38f)));
}

// The walk's start front to back from t_in (walk_macrocells): the DDA origin
// u0 + t_in du, and per axis the cell, reciprocal, next face and step.
struct MacroEntry {
  Vec3 o;
  int32_t c[3];
  float iv[3], t_max[3], t_delta[3];
};

OPTIVOL_HD OPTIVOL_INLINE MacroEntry macro_entry(const MacrocellView& mc, Vec3 o, Vec3 v) {
  MacroEntry e;
  e.o = o;
  const int32_t m[3] = {mc.mx, mc.my, mc.mz};
  for (int a = 0; a < 3; ++a) {
    e.iv[a] = macro_reciprocal(v[a]);
    macro_axis(o[a] + v[a] * 0.0f, o[a], v[a], e.iv[a], m[a], e.c[a], e.t_max[a], e.t_delta[a]);
  }
  return e;
}

// Walks the macrocells met by u(t) = u0 + t du for t in [t_in, t_out], in the
// marching direction, and calls run(a, b) (a < b, forward t) for each maximal
// run of non-empty macrocells. run returns false to stop. Empty cells are
// leapt over by the mask's chessboard distances (EmptyMask). With First
// (front to back only), the walk stops in the first non-empty macrocell and
// calls run(a, b) once, a where it enters that cell and b at the cell's end:
// the packet kernel's walk (first_macrocell).
// The per-axis state lives in named scalars and the stepping axis is picked
// without branches (which axis steps next is data-dependent and would be
// mispredicted often), so the loop runs in registers. entry: the start front
// to back, set up already (march_start_lanes); null: computed here.
template <bool FrontToBack, bool First = false, class Run>
OPTIVOL_HD OPTIVOL_INLINE void walk_macrocells(const MacrocellView& mc, Vec3 u0, Vec3 du, float t_in, float t_out,
                                               Run&& run, const MacroEntry* entry = nullptr) {
  static_assert(FrontToBack || !First);
  const float L = t_out - t_in;
  const float start = FrontToBack ? t_in : t_out;
  const float dir = FrontToBack ? 1.0f : -1.0f;
  const Vec3 v = du * dir;
  // DDA origin, parameter tau' in [0, L]; per axis the cell, the parameter
  // of its next face, the parameter per cell and the step of the cell index.
  const MacroEntry e0 = FrontToBack && entry ? *entry : macro_entry(mc, u0 + du * start, v);
  const Vec3 o = e0.o;
  const float ivx = e0.iv[0], ivy = e0.iv[1], ivz = e0.iv[2];
  const int32_t sx = v.x > 0.0f ? 1 : (v.x < 0.0f ? -1 : 0);
  const int32_t sy = v.y > 0.0f ? 1 : (v.y < 0.0f ? -1 : 0);
  const int32_t sz = v.z > 0.0f ? 1 : (v.z < 0.0f ? -1 : 0);
  const int64_t stride_x = sx, stride_y = int64_t(sy) * mc.mx, stride_z = int64_t(sz) * mc.mx * mc.my;
  int32_t cx = e0.c[0], cy = e0.c[1], cz = e0.c[2];
  float tx = e0.t_max[0], ty = e0.t_max[1], tz = e0.t_max[2];
  float dx = e0.t_delta[0], dy = e0.t_delta[1], dz = e0.t_delta[2];
  auto index = [&] { return int64_t(cx) + int64_t(mc.mx) * (int64_t(cy) + int64_t(mc.my) * int64_t(cz)); };
  // The cell at DDA parameter t and its next faces (after a leap).
  auto enter = [&](float t) {
    macro_axis(o.x + v.x * t, o.x, v.x, ivx, mc.mx, cx, tx, dx);
    macro_axis(o.y + v.y * t, o.y, v.y, ivy, mc.my, cy, ty, dy);
    macro_axis(o.z + v.z * t, o.z, v.z, ivz, mc.mz, cz, tz, dz);
    return index();
  };
  int64_t idx = index();
  auto flush = [&](float ra, float rb) {
    return FrontToBack ? run(start + ra, start + rb) : run(start - rb, start - ra);
  };
  float tc = 0.0f, run_a = 0.0f, run_b = 0.0f;
  bool in_run = false;
  for (;;) {
    const bool x_next = tx < ty && tx < tz, y_next = !x_next && ty < tz;
    const float tm = x_next ? tx : (y_next ? ty : tz);
    const float te = tm < L ? tm : L;
    const int32_t e = mc.empty[idx];
    if (!e) {
      if constexpr (First) {
        flush(tc, te);
        return;
      }
      if (!in_run) run_a = tc;
      run_b = te;
      in_run = true;
    } else {
      if (in_run) {
        in_run = false;
        if (!flush(run_a, run_b)) return;
      }
      if (e >= 3) {
        // Empty-space leaping: every cell within chessboard distance e - 1
        // is empty (EmptyMask), so the ray leaves the cube of radius e - 2
        // around this cell (one cell of slack for rounding) without meeting
        // a non-empty one; the walk resumes in the cell it is in there.
        const int32_t r = e - 2;
        float tl = L;
        auto leave = [&](int32_t step, int32_t c, float oa, float iva) {
          if (step == 0) return;
          const int32_t face = step > 0 ? c + r + 1 : c - r;
          const float ta = (float(face * kMacro) - oa) * iva;
          tl = ta < tl ? ta : tl;
        };
        leave(sx, cx, o.x, ivx);
        leave(sy, cy, o.y, ivy);
        leave(sz, cz, o.z, ivz);
        if (tl >= L) break;
        if (tl > te) {
          tc = tl;
          idx = enter(tl);
          continue;
        }
      }
    }
    if (te >= L) break;
    tc = te;
    // One step along the axis whose face comes first (selects, no branches).
    const int32_t nx_ = x_next ? cx + sx : cx, ny_ = y_next ? cy + sy : cy;
    const bool z_next = !x_next && !y_next;
    const int32_t nz_ = z_next ? cz + sz : cz;
    if ((uint32_t(nx_) >= uint32_t(mc.mx)) | (uint32_t(ny_) >= uint32_t(mc.my)) | (uint32_t(nz_) >= uint32_t(mc.mz)))
      break;
    cx = nx_, cy = ny_, cz = nz_;
    idx += x_next ? stride_x : (y_next ? stride_y : stride_z);
    tx = x_next ? tm + dx : tx;
    ty = y_next ? tm + dy : ty;
    tz = z_next ? tm + dz : tz;
  }
  if (in_run) flush(run_a, L);
}

// The parameter a where the walk front to back from t_in enters its first
// non-empty macrocell (walk_macrocells with First); false if there is none
// before t_out.
OPTIVOL_HD OPTIVOL_INLINE bool first_macrocell(const MacrocellView& mc, Vec3 u0, Vec3 du, float t_in, float t_out,
                                               const MacroEntry* entry, float& a) {
  bool found = false;
  auto run = [&](float ra, float) {
    a = ra;
    found = true;
    return false;
  };
  walk_macrocells<true, true>(mc, u0, du, t_in, t_out, run, entry);
  return found;
}

// The sample lattice of one ray (see the top of this file).
struct RayLattice {
  float t_in = 0, t_out = 0, dt = 1, u = 1;
  int64_t K = 0;  // interior samples: k = 0..K-1; k = -1 is t_in, k = K is t_out
  Vec3 u0, du;    // voxel coordinates u(t) = u0 + t du
  OPTIVOL_HD OPTIVOL_INLINE float t_of(int64_t k) const {
    if (k < 0) return t_in;
    if (k >= K) return t_out;
    const float t = t_in + (float(k) + u) * dt;
    return t < t_out ? t : t_out;
  }
  OPTIVOL_HD OPTIVOL_INLINE Vec3 voxel_at(float t) const { return u0 + du * t; }
};

// Cuts `ray` into its lattice and calls range(lattice, ka, kb) for each range
// of samples ka < kb whose segments must be integrated, in marching order and
// without overlap; range returns false to stop (early ray termination).
// With empty-space skipping, the walk covers `reach` only (the part of the
// ray that can meet a non-empty macrocell, from the tile loop's culling:
// render/camera.h, cover_boxes), widened by the margin below; the lattice is
// still the whole box's, so the image is unchanged.
// march_ranges is march_start (the lattice and the walk's interval) and then
// march_walk; the CPU tile loop sets up 16 rays at once with the lanes form
// of march_start (render/packet_grid.h, march_start_lanes), whose starts are
// the same bit for bit, and walks each its own way (integrate_walk_packets).

// One ray's set-up: its lattice, and the interval [ta, tb] the walk covers
// (mode Walk), the whole lattice as one range (Whole: no skipping), or
// nothing (None: the ray misses the box or the occupied region).
struct MarchStart {
  enum Mode : int32_t { None = 0, Walk = 1, Whole = 2 };
  RayLattice lat;
  float ta = 0, tb = 0, margin = 0;
  int32_t mode = None;
  // The walk's first macrocell front to back from ta, when set up already
  // (march_start_lanes; the scalar march_start leaves it to the walk).
  bool has_entry = false;
  MacroEntry entry;
  // The walk's first non-empty macrocell from ta, found already for 16 rays
  // at once (render/packet_grid.h, first_cells_lanes): first_found, and
  // first_a, the parameter where first_macrocell enters it (where the whole
  // walk's first run starts). Without has_first the walk finds it itself.
  bool has_first = false, first_found = false;
  float first_a = 0;
};

// Frame -> voxel coordinates, (p - origin) * inv, with its linear part for
// directions. A ray's voxel velocity is d * inv: the difference of the map at
// o + d and at o loses the bits of d below the magnitude of o's voxel
// coordinates (a camera 350 voxels from the origin: 3e-5 voxel per unit t,
// 1e-2 voxel after 300 steps, enough to change an MRI's samples by a few
// units; Orientation.SameAnatomyInOtherIndexOrdersRendersTheSameImage).
struct VoxelMap {
  Vec3 origin, inv;
  OPTIVOL_HD OPTIVOL_INLINE Vec3 operator()(Vec3 p) const { return (p - origin) * inv; }
  OPTIVOL_HD OPTIVOL_INLINE Vec3 linear(Vec3 d) const { return d * inv; }
};

// The lattice's step, offset and interior sample count K over [t_in, t_out].
OPTIVOL_HD OPTIVOL_INLINE void lattice_samples(RayLattice& lat, float dt, float jitter) {
  lat.dt = dt;
  const float u = lat.u = 1.0f - jitter;
  const float span = (lat.t_out - lat.t_in) / dt - u;  // interior k satisfy k < span
  lat.K = span > 0.0f ? int64_t(span) + (float(int64_t(span)) < span ? 1 : 0) : 0;
}

// The margin by which a walk widens its runs (rounding in the walk near a
// cell's faces can then only add segments, never drop one).
OPTIVOL_HD OPTIVOL_INLINE float lattice_margin(const RayLattice& lat) {
  return 1e-4f * (lat.t_out - lat.t_in) + 1e-6f * lat.dt;
}

template <class ToVoxel>
OPTIVOL_HD OPTIVOL_INLINE MarchStart march_start(const MacrocellView& mc, const Bbox& box, ToVoxel to_voxel,
                                                 const Ray& ray, float jitter, const MarchSetup& setup,
                                                 RaySpan reach = {}) {
  MarchStart st;
  RayLattice& lat = st.lat;
  if (!intersect(box, ray, lat.t_in, lat.t_out)) return st;
  if (setup.clip && !clip_ray(*setup.clip, ray, lat.t_in, lat.t_out)) return st;
  const float t_in = lat.t_in, t_out = lat.t_out;
  lattice_samples(lat, setup.dt, jitter);
  lat.u0 = to_voxel(ray.o);
  // The voxel-space velocity per unit t: the map's linear part where it has
  // one (VoxelMap), exact to a rounding of d; (o + d) - o would keep only the
  // bits of d above o's magnitude.
  if constexpr (requires { to_voxel.linear(ray.d); })
    lat.du = to_voxel.linear(ray.d);
  else
    lat.du = to_voxel(ray.o + ray.d) - lat.u0;
  if (!setup.skip_empty) {
    st.mode = MarchStart::Whole;
    return st;
  }
  const float margin = st.margin = lattice_margin(lat);
  // Clip to the occupied box (voxel space), widened by the margin; the sample
  // lattice stays that of the whole grid box, so the image is unchanged.
  float ta, tb;
  const Ray vray{lat.u0, lat.du};
  if (!(mc.occupied.lo.x <= mc.occupied.hi.x) || !intersect(mc.occupied, vray, ta, tb)) return st;
  ta = ta > reach.t0 ? ta : reach.t0;
  tb = tb < reach.t1 ? tb : reach.t1;
  ta = ta - margin > t_in ? ta - margin : t_in;
  tb = tb + margin < t_out ? tb + margin : t_out;
  if (!(ta < tb)) return st;
  st.ta = ta;
  st.tb = tb;
  st.mode = MarchStart::Walk;
  return st;
}

// The sample index at or before forward time a, less the walk's margin, and
// at or after b, plus the margin (clamped to [-1, K]): a run's ends as a range
// of samples (lattice_walk; the packet kernel's walk, render/packet_grid.h).
OPTIVOL_HD OPTIVOL_INLINE int64_t lattice_index_before(const MarchStart& st, float a) {
  const RayLattice& lat = st.lat;
  a -= st.margin;
  if (a <= lat.t_in) return -1;
  const float x = (a - lat.t_in) / lat.dt - lat.u;
  if (x < 0.0f) return -1;
  const int64_t k = int64_t(x);
  return k < lat.K ? k : lat.K;
}
OPTIVOL_HD OPTIVOL_INLINE int64_t lattice_index_after(const MarchStart& st, float b) {
  const RayLattice& lat = st.lat;
  b += st.margin;
  if (b >= lat.t_out) return lat.K;
  const float x = (b - lat.t_in) / lat.dt - lat.u;
  if (x <= 0.0f) return 0;
  const int64_t k = int64_t(x) + (float(int64_t(x)) < x ? 1 : 0);
  return k < lat.K ? k : lat.K;
}

// The lattice's ranges from the runs of a walk (march_walk over the grid's
// macrocells; a sparse medium's tree regions: medium/vdb_medium.h):
// runs(run) calls run(a, b) for each run of non-empty cells over
// [st.ta, st.tb] in marching order (forward t, a < b), as walk_macrocells
// does, and stops when run returns false.
template <bool FrontToBack, class Runs, class Range>
OPTIVOL_HD OPTIVOL_INLINE void lattice_walk(const MarchStart& st, Runs&& runs, Range&& range) {
  if (st.mode == MarchStart::None) return;
  const RayLattice& lat = st.lat;
  const int64_t K = lat.K;
  if (st.mode == MarchStart::Whole) {
    range(lat, int64_t(-1), K);
    return;
  }
  // `done` is where the previous range ended, so overlapping ranges are clipped.
  int64_t done = FrontToBack ? -2 : K + 1;
  bool go = true;
  runs([&](float a, float b) {
    int64_t ka = lattice_index_before(st, a), kb = lattice_index_after(st, b);
    if (FrontToBack) {
      if (ka < done) ka = done;
    } else if (kb > done) {
      kb = done;
    }
    if (ka < kb) {
      go = range(lat, ka, kb);
      done = FrontToBack ? kb : ka;
    }
    return go;
  });
}

template <bool FrontToBack, class Range>
OPTIVOL_HD OPTIVOL_INLINE void march_walk(const MacrocellView& mc, const MarchStart& st, Range&& range) {
  lattice_walk<FrontToBack>(
      st,
      [&](auto&& run) {
        walk_macrocells<FrontToBack>(mc, st.lat.u0, st.lat.du, st.ta, st.tb, run, st.has_entry ? &st.entry : nullptr);
      },
      range);
}

template <bool FrontToBack, class ToVoxel, class Range>
OPTIVOL_HD OPTIVOL_INLINE void march_ranges(const MacrocellView& mc, const Bbox& box, ToVoxel to_voxel, const Ray& ray,
                                            float jitter, const MarchSetup& setup, Range&& range, RaySpan reach = {}) {
  march_walk<FrontToBack>(mc, march_start(mc, box, to_voxel, ray, jitter, setup, reach), range);
}

// The segments of the ranges that ranges(range) hands to range(lattice, ka,
// kb) (march_ranges, or a sparse medium's walk), one sample at a time:
// cls.eval(u, f, optical) classifies voxel-space point u; visit(segment)
// returns false to stop. Returns the number of field samples taken.
template <bool FrontToBack, class Cls, class Ranges, class Visit>
OPTIVOL_HD OPTIVOL_INLINE uint64_t lattice_segments(const Cls& cls, Ranges&& ranges, Visit&& visit) {
  uint64_t samples = 0;
  ranges([&](const RayLattice& lat, int64_t ka, int64_t kb) {
    int64_t k = FrontToBack ? ka : kb;
    const int64_t k_end = FrontToBack ? kb : ka;
    float t = lat.t_of(k), f;
    Optical o;
    cls.eval(lat.voxel_at(t), f, o);
    ++samples;
    Segment seg;
    while (k != k_end) {
      const int64_t kn = FrontToBack ? k + 1 : k - 1;
      const float tn = lat.t_of(kn);
      float fn;
      Optical on;
      cls.eval(lat.voxel_at(tn), fn, on);
      ++samples;
      if (FrontToBack) {
        seg.ds = tn - t;
        seg.f_front = f;
        seg.f_back = fn;
        seg.front = o;
        seg.back = on;
      } else {
        seg.ds = t - tn;
        seg.f_front = fn;
        seg.f_back = f;
        seg.front = on;
        seg.back = o;
      }
      if (seg.ds < 0.0f) seg.ds = 0.0f;
      k = kn;
      t = tn;
      f = fn;
      o = on;
      if (!visit(seg)) return false;
    }
    return true;
  });
  return samples;
}

// Walks the segments of `ray` inside `box`, one sample at a time.
// `cls.eval(u, f, optical)` classifies voxel-space point u; `to_voxel` maps
// world to voxel coordinates (affine). `visit(const Segment&)` returns false
// to stop (early ray termination). Returns the number of field samples taken.
template <bool FrontToBack, class Cls, class ToVoxel, class Visit>
OPTIVOL_HD OPTIVOL_INLINE uint64_t march_grid(const Cls& cls, const MacrocellView& mc, const Bbox& box,
                                              ToVoxel to_voxel, const Ray& ray, float jitter, const MarchSetup& setup,
                                              Visit&& visit) {
  return lattice_segments<FrontToBack>(
      cls, [&](auto&& range) { march_ranges<FrontToBack>(mc, box, to_voxel, ray, jitter, setup, range); }, visit);
}

}  // namespace optivol

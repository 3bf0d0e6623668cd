// Cell-traversal ray casting of tetrahedral meshes (survey §2.3; Garrity 1990,
// Weiler et al. 2003, Marmitt & Slusallek 2006). A ray enters the mesh through
// a boundary face found in a BVH, then walks from tet to tet through exit
// faces; each tet yields one segment with its length and the scalar at both
// ends. After a boundary exit the BVH gives the next entry, so non-convex
// meshes and meshes with holes are walked correctly.
//
// Robustness (rays through vertices and edges). Every decision is taken from
// the signs of e(p, q) = d . (p x q), the Plücker product of the ray with the
// edge (p, q), points relative to the ray origin. Each e is computed from the
// edge's two point ids in a canonical order (smaller id first) and an exact
// sign is exact (a floating-point filter, then an exact expansion), and an
// exact zero is resolved by a symbolic perturbation of the ray (a tiny
// translation in a fixed frame normal to it). So every decision is that of one
// real line in general position: neighbouring tets always agree on which side
// of an edge the ray passes, and a ray through an edge or vertex, or lying in
// a face, takes exactly one path through the cells around it: none skipped,
// none counted twice. Barycentric weights of the exit
// point are the same products, so the exit point's parameter and scalar are
// carried into the next tet rather than recomputed. Both tet orientations work
// because faces are ordered by the ray's crossing, never by stored winding.
// The translation unit running this is compiled with -ffp-contract=off so that
// no product is fused differently in two places.
#pragma once

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <initializer_list>

#include "optivol/core/ray.h"
#include "optivol/field/tet_mesh_view.h"

namespace optivol {

// BVH node: count > 0: leaf over faces [first, first + count); count == 0:
// inner node whose children are this + 1 and `first`.
struct BvhNode {
  float lo[3];
  int32_t first;
  float hi[3];
  int32_t count;
};

// The ray with a frame (u, v) of the plane normal to d, v = d x u: the
// direction of the symbolic perturbation that breaks exact ties.
struct RayFrame {
  Vec3 o, d, u, v;
};

OPTIVOL_HD OPTIVOL_INLINE RayFrame ray_frame(const Ray& r) {
  const Vec3 d = r.d;
  const float ax = std::fabs(d.x), ay = std::fabs(d.y), az = std::fabs(d.z);
  const Vec3 axis = (ax <= ay && ax <= az) ? Vec3(1, 0, 0) : (ay <= az ? Vec3(0, 1, 0) : Vec3(0, 0, 1));
  const Vec3 u = normalize(cross(d, axis));
  return {r.o, d, u, cross(d, u)};
}

// A point seen from the ray: p = P - o (float: the geometry all predicates
// are exact on), m = p x d and ma, the magnitudes of m's terms (its
// rounding bound).
struct WalkVertex {
  int32_t id;
  float f;
  Vec3 p, m, ma;
};

OPTIVOL_HD OPTIVOL_INLINE WalkVertex walk_vertex(const TetMeshView& mesh, int32_t id, const RayFrame& r) {
  const MeshPoint& q = mesh.points[id];
  WalkVertex w;
  w.id = id;
  w.f = q.f;
  w.p = Vec3(q.x - r.o.x, q.y - r.o.y, q.z - r.o.z);
  const Vec3 p = w.p, d = r.d;
  w.m = cross(p, d);
  w.ma = Vec3(std::fabs(p.y * d.z) + std::fabs(p.z * d.y), std::fabs(p.z * d.x) + std::fabs(p.x * d.z),
              std::fabs(p.x * d.y) + std::fabs(p.y * d.x));
  return w;
}

namespace detail {
OPTIVOL_HD OPTIVOL_INLINE void two_sum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bb = s - a;
  e = (a - (s - bb)) + (b - bb);
}

// Exact sign of p . (q x d) for float p, q, d: six products p_a q_b d_c, each
// exact as a double pair (p_a q_b is exact in double; the product with d_c
// splits by FMA), summed into a nonoverlapping expansion (Shewchuk 1997)
// whose largest nonzero component has the sign of the sum.
OPTIVOL_HD inline int exact_sign(Vec3 p, Vec3 q, Vec3 d) {
  const double a[6] = {double(p.x) * q.y,  -double(p.x) * q.z, double(p.y) * q.z,
                       -double(p.y) * q.x, double(p.z) * q.x,  -double(p.z) * q.y};
  const double c[6] = {d.z, d.y, d.x, d.z, d.y, d.x};
  // A double filter first: the sum of the six products a_i c_i in double is
  // a dot product of length 6, within gamma_6 = 6u / (1 - 6u) of sum |a_i c_i|
  // (u = 2^-53; Higham, Accuracy and Stability, 3.1); 16u taken. It decides
  // the sign of all but rays within ~1e-15 relative of the edge's line, for
  // which the expansion below runs (MeshWalk.EdgeSignsAreExact).
  {
    double sum = 0.0, mag = 0.0;
    for (int i = 0; i < 6; ++i) {
      const double t = a[i] * c[i];
      sum += t;
      mag += std::fabs(t);
    }
    if (std::fabs(sum) > 1.8e-15 * mag) return sum > 0.0 ? 1 : -1;
  }
  double h[12];
  int n = 0;
  for (int i = 0; i < 6; ++i) {
    const double hi = a[i] * c[i];
    const double lo = std::fma(a[i], c[i], -hi);
    for (double x : {lo, hi}) {
      double qq = x;
      for (int k = 0; k < n; ++k) two_sum(qq, h[k], qq, h[k]);
      h[n++] = qq;
    }
  }
  for (int k = n - 1; k >= 0; --k)
    if (h[k] != 0.0) return h[k] > 0.0 ? 1 : -1;
  return 0;
}

// The slow path of edge_product: exact sign, and for an exact zero (the ray
// meets the edge's line) the sign for the ray moved by eps u + eps^2 v,
// e - eps (q - p).v + eps^2 (q - p).u. p has the smaller id.
OPTIVOL_HD inline float edge_product_exact(const WalkVertex& p, const WalkVertex& q, const RayFrame& r, float e) {
  int s = exact_sign(p.p, q.p, r.d);
  if (s == 0) {
    const Vec3 dq = q.p - p.p;
    const float rv = dot(dq, r.v), ru = dot(dq, r.u);
    s = rv != 0.0f ? (rv > 0.0f ? -1 : 1) : (ru >= 0.0f ? 1 : -1);
  }
  // The value only weighs barycentric sums: keep it when its sign is right.
  return s > 0 ? (e > 0.0f ? e : FLT_MIN) : (e < 0.0f ? e : -FLT_MIN);
}
}  // namespace detail

// e(p, q) = d . (p x q) = p . (q x d), antisymmetric, evaluated from the
// smaller id so that an edge gets the same value wherever it is met. Its sign
// is exact: the float value when it exceeds its rounding bound (the cross
// product rounds each component once, the dot product three times: under 6
// ulps of the sum of the terms' magnitudes; 8 is used), else the exact
// expansion; an exact zero takes the sign of a symbolically perturbed ray. So
// all decisions are those of one real line in general position.
OPTIVOL_HD OPTIVOL_INLINE float edge_product(const WalkVertex& p, const WalkVertex& q, const RayFrame& r) {
  const bool swap = p.id > q.id;
  const WalkVertex& a = swap ? q : p;
  const WalkVertex& b = swap ? p : q;
  float e = dot(a.p, b.m);
  const float bound = 4.8e-7f * (std::fabs(a.p.x) * b.ma.x + std::fabs(a.p.y) * b.ma.y + std::fabs(a.p.z) * b.ma.z);
  if (!(std::fabs(e) > bound)) e = detail::edge_product_exact(a, b, r, e);
  return swap ? -e : e;
}

// The face (A, B, C) through which the ray enters a tet: e(A,B), e(B,C),
// e(C,A) > 0, with the parameter and scalar of the crossing.
struct WalkFace {
  WalkVertex a, b, c;
  float eab, ebc, eca;
  int32_t tet;
  float t, f;
};

struct WalkStats {
  uint32_t segments = 0;
  uint32_t ties = 0;     // sign patterns no line gives: impossible with exact signs (counted as a check)
  uint32_t entries = 0;  // boundary entries (1 for convex meshes)
  bool aborted = false;  // the step guard fired
};

// The point where the ray crosses triangle (a, b, c), from its edge products:
// barycentric weights e(B,C) for A, e(C,A) for B, e(A,B) for C; its ray
// parameter t and interpolated scalar f.
OPTIVOL_HD OPTIVOL_INLINE void face_crossing(const WalkVertex& a, const WalkVertex& b, const WalkVertex& c, float eab,
                                             float ebc, float eca, Vec3 d, float& t, float& f) {
  const float s = 1.0f / (ebc + eca + eab);
  const float wa = ebc * s, wb = eca * s, wc = eab * s;
  t = dot(a.p * wa + b.p * wb + c.p * wc, d);
  f = a.f * wa + b.f * wb + c.f * wc;
}

// Whether the ray's line enters bf's tet through bf (all three products
// positive; bf faces into its tet), with the crossing in `out`.
OPTIVOL_HD OPTIVOL_INLINE bool enters_face(const TetMeshView& mesh, const BoundaryFace& bf, const RayFrame& fr,
                                           WalkFace& out) {
  const WalkVertex a = walk_vertex(mesh, bf.v[0], fr);
  const WalkVertex b = walk_vertex(mesh, bf.v[1], fr);
  const float eab = edge_product(a, b, fr);
  if (!(eab > 0.0f)) return false;
  const WalkVertex c = walk_vertex(mesh, bf.v[2], fr);
  const float ebc = edge_product(b, c, fr);
  if (!(ebc > 0.0f)) return false;
  const float eca = edge_product(c, a, fr);
  if (!(eca > 0.0f)) return false;
  out = {a, b, c, eab, ebc, eca, bf.tet, 0, 0};
  face_crossing(a, b, c, eab, ebc, eca, fr.d, out.t, out.f);
  return true;
}

namespace detail {
OPTIVOL_HD OPTIVOL_INLINE bool slab(const BvhNode& n, Vec3 o, Vec3 inv, float t_lo, float t_hi, float& t_near) {
  float t0 = t_lo, t1 = t_hi;
  for (int a = 0; a < 3; ++a) {
    float ta = (n.lo[a] - o[a]) * inv[a], tb = (n.hi[a] - o[a]) * inv[a];
    if (ta > tb) {
      const float s = ta;
      ta = tb;
      tb = s;
    }
    t0 = ta > t0 ? ta : t0;
    t1 = tb < t1 ? tb : t1;
  }
  t_near = t0;
  return t0 <= t1;
}
}  // namespace detail

// The first boundary face the ray enters with t > t_lo (and t >= 0, unless
// `behind`: the line's first entry, behind the eye too). Returns false when
// there is none. Nearer children are visited first, and nodes starting
// beyond the best hit so far are skipped.
OPTIVOL_HD inline bool first_entry(const TetMeshView& mesh, const Ray& ray, const RayFrame& fr, float t_lo,
                                   WalkFace& out, bool behind = false) {
  if (!mesh.nodes) return false;
  const Vec3 o = ray.o, d = ray.d;
  const Vec3 inv(1.0f / d.x, 1.0f / d.y, 1.0f / d.z);
  float best = FLT_MAX;
  bool found = false;
  int32_t stack[64];
  int sp = 0;
  const float lo = behind ? t_lo : (t_lo > 0.0f ? t_lo : 0.0f);
  float tn;
  if (!detail::slab(mesh.nodes[0], o, inv, lo, best, tn)) return false;
  stack[sp++] = 0;
  while (sp > 0) {
    const int32_t ni = stack[--sp];
    const BvhNode& n = mesh.nodes[ni];
    if (n.count == 0) {
      // Boxes are padded at build time, so rounding here never drops a face.
      float t_l, t_r;
      const bool hl = detail::slab(mesh.nodes[ni + 1], o, inv, lo, best, t_l);
      const bool hr = detail::slab(mesh.nodes[n.first], o, inv, lo, best, t_r);
      if (hl && hr) {
        const bool left_first = t_l <= t_r;
        stack[sp++] = left_first ? n.first : ni + 1;
        stack[sp++] = left_first ? ni + 1 : n.first;
      } else if (hl) {
        stack[sp++] = ni + 1;
      } else if (hr) {
        stack[sp++] = n.first;
      }
      continue;
    }
    if (found && !detail::slab(n, o, inv, lo, best, tn)) continue;
    for (int32_t i = n.first; i < n.first + n.count; ++i) {
      WalkFace hit;
      if (!enters_face(mesh, mesh.faces[i], fr, hit)) continue;
      if (!(hit.t > t_lo) || (hit.t < 0.0f && !behind) || hit.t >= best) continue;
      best = hit.t;
      found = true;
      out = hit;
    }
  }
  return found;
}

// Every boundary face the ray crosses at t >= 0, in no particular order:
// on_hit(t, tet, entering) (entering: into `tet`; else leaving it). The same
// exact predicates as first_entry, so a ray through an edge or vertex crosses
// exactly one face there.
template <class OnHit>
OPTIVOL_HD inline void boundary_crossings(const TetMeshView& mesh, const Ray& ray, OnHit&& on_hit) {
  if (!mesh.nodes) return;
  const RayFrame fr = ray_frame(ray);
  const Vec3 o = ray.o, d = ray.d;
  const Vec3 inv(1.0f / d.x, 1.0f / d.y, 1.0f / d.z);
  int32_t stack[64];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const int32_t ni = stack[--sp];
    const BvhNode& n = mesh.nodes[ni];
    float tn;
    if (!detail::slab(n, o, inv, 0.0f, FLT_MAX, tn)) continue;
    if (n.count == 0) {
      stack[sp++] = n.first;
      stack[sp++] = ni + 1;
      continue;
    }
    for (int32_t i = n.first; i < n.first + n.count; ++i) {
      const BoundaryFace& bf = mesh.faces[i];
      const WalkVertex a = walk_vertex(mesh, bf.v[0], fr);
      const WalkVertex b = walk_vertex(mesh, bf.v[1], fr);
      const WalkVertex c = walk_vertex(mesh, bf.v[2], fr);
      const float eab = edge_product(a, b, fr), ebc = edge_product(b, c, fr), eca = edge_product(c, a, fr);
      const bool in = eab > 0.0f && ebc > 0.0f && eca > 0.0f;
      const bool out = eab < 0.0f && ebc < 0.0f && eca < 0.0f;
      if (!in && !out) continue;
      float t, f;
      face_crossing(a, b, c, eab, ebc, eca, d, t, f);
      if (t >= 0.0f) on_hit(t, bf.tet, in);
    }
  }
}

// A ray's walk as explicit state: walk_begin, then walk_step per tet.
// (Stepping two or four rays in turn, so that their latency chains overlap,
// was measured slower: a mispredicted exit face flushes the other rays'
// work, and a branch-free exit choice waits on its data; docs/performance.md.)
struct WalkState {
  Ray ray;
  RayFrame fr;
  // The entry face's points A, B, C live in slots v[ia], v[ib], v[ic]; the
  // fourth slot takes each new apex, so no vertex is copied twice.
  WalkVertex v[4];
  int ia, ib, ic, ifree;
  float eab, ebc, eca;
  int32_t tet;
  float t, f;
  float t_entry;  // this component's entry
  float t_lo;     // a boundary entry is looked for beyond this
  int32_t steps;
  bool enter;  // the next step starts with a boundary entry beyond t_lo
  bool done;
  WalkStats st;
};

// One segment of the walk: ray parameters, scalars at both ends, its tet.
struct WalkSegment {
  float ta, tb, fa, fb;
  int32_t tet;
};

OPTIVOL_HD OPTIVOL_INLINE void walk_enter(WalkState& w, const WalkFace& entry) {
  ++w.st.entries;
  w.t_entry = entry.t;
  w.v[0] = entry.a, w.v[1] = entry.b, w.v[2] = entry.c, w.v[3] = entry.a;
  w.ia = 0, w.ib = 1, w.ic = 2, w.ifree = 3;
  w.eab = entry.eab, w.ebc = entry.ebc, w.eca = entry.eca;
  w.tet = entry.tet;
  w.t = entry.t;
  w.f = entry.f;
  w.enter = false;
}

// The walk of `ray` from t = 0, before its first step.
OPTIVOL_HD inline void walk_begin(const TetMeshView& mesh, const Ray& ray, WalkState& w) {
  w.st = {};
  w.ray = ray;
  w.fr = ray_frame(ray);
  w.t_lo = -FLT_MAX;
  w.steps = 0;
  w.done = false;
  w.enter = true;
  // From inside the start tet: the face where the ray's line enters it (all
  // three products positive, behind the eye), so the walk begins as if the
  // ray had come from there; segments are clipped to t >= 0 by walk_step.
  if (mesh.start_tet >= 0) {
    WalkFace entry;
    bool have = false;
    for (int i = 0; i < 4 && !have; ++i) have = enters_face(mesh, mesh.start_faces[i], w.fr, entry);
    // A start on a face of its tet with the ray in that face's plane (a
    // sample on a Kuhn diagonal plane, a shadow ray along it): the exact
    // predicates decide for a perturbed line, which may pass beside the start
    // tet, through a neighbour. Then the walk starts at the line's first
    // boundary entry, behind the eye; segments before t = 0 are clipped.
    if (!have) have = first_entry(mesh, ray, w.fr, -FLT_MAX, entry, true);
    if (have) walk_enter(w, entry);
  }
}

// One tet of the walk: true with its segment in `seg` when the tet's part at
// t > 0 is nonempty; sets w.done where the walk ends (no further boundary
// entry, or the step guard fired).
OPTIVOL_HD OPTIVOL_INLINE bool walk_step(const TetMeshView& mesh, WalkState& w, WalkSegment& seg) {
  if (w.enter) {
    WalkFace entry;
    if (!first_entry(mesh, w.ray, w.fr, w.t_lo, entry)) {
      w.done = true;
      return false;
    }
    walk_enter(w, entry);
  }
  if (++w.steps > mesh.max_steps) {
    w.st.aborted = true;
    w.done = true;
    return false;
  }
  const RayFrame& fr = w.fr;
  const Vec3 d = fr.d;
  WalkVertex* v = w.v;
  const int ia = w.ia, ib = w.ib, ic = w.ic;
  const TetRecord& r = mesh.tets[w.tet];
#if !defined(__CUDA_ARCH__)
  // The next tet is one of these: start loading them while this one is
  // worked on (the walk is bound by memory latency on large meshes); on a
  // mesh whose records fit in cache (under 2^18 tets, 8 MB) the prefetches
  // only cost (2 % of disk_out_ref's frame).
  if (mesh.ntets >= (1 << 18))
    for (int k = 0; k < 4; ++k)
      if (r.nb[k] >= 0) __builtin_prefetch(&mesh.tets[r.nb[k]]);
#endif
  // Local slots of A, B, C in this tet; the apex D is the fourth point
  // (slots sum to 6). Branch-free: which slot matches is unpredictable.
  const int32_t ida = v[ia].id, idb = v[ib].id, idc = v[ic].id;
  const int la = (r.v[1] == ida) + 2 * (r.v[2] == ida) + 3 * (r.v[3] == ida);
  const int lb = (r.v[1] == idb) + 2 * (r.v[2] == idb) + 3 * (r.v[3] == idb);
  const int lc = (r.v[1] == idc) + 2 * (r.v[2] == idc) + 3 * (r.v[3] == idc);
  const int ld = 6 - la - lb - lc;
  WalkVertex& D = v[w.ifree];
  D = walk_vertex(mesh, r.v[ld], fr);
  const WalkVertex &A = v[ia], &B = v[ib], &C = v[ic];
  const float xa = edge_product(D, A, fr), xb = edge_product(D, B, fr), xc = edge_product(D, C, fr);
  // The exit face is ABD iff e(B,D) > 0 and e(D,A) > 0 (with e(A,B) > 0
  // from the entry), i.e. xa > 0 > xb; likewise BCD and CAD.
  int exit;
  if (xa > 0.0f && xb < 0.0f)
    exit = 0;
  else if (xb > 0.0f && xc < 0.0f)
    exit = 1;
  else if (xc > 0.0f && xa < 0.0f)
    exit = 2;
  else {
    // (+,+,+) or (-,-,-): no line gives these, so exact signs never do;
    // kept as a guard (a degenerate tet), taking the face whose
    // condition fails by the least.
    ++w.st.ties;
    if (xa > 0.0f)
      exit = (xa <= xb && xa <= xc) ? 2 : (xb <= xc ? 0 : 1);
    else
      exit = (-xa <= -xb && -xa <= -xc) ? 0 : (-xb <= -xc ? 1 : 2);
  }
  // Exit face (X, Y, D) with products e(X,Y), e(Y,D), e(D,X), opposite Z;
  // barycentric weights e(Y,D) for X, e(D,X) for Y, e(X,Y) for D.
  int sx, sy, sz, lz;
  float exy, eyd, edx;
  if (exit == 0) {  // ABD, opposite C
    sx = ia, sy = ib, sz = ic, lz = lc, exy = w.eab, eyd = -xb, edx = xa;
  } else if (exit == 1) {  // BCD, opposite A
    sx = ib, sy = ic, sz = ia, lz = la, exy = w.ebc, eyd = -xc, edx = xb;
  } else {  // CAD, opposite B
    sx = ic, sy = ia, sz = ib, lz = lb, exy = w.eca, eyd = -xa, edx = xc;
  }
  const float w0 = eyd > 0.0f ? eyd : 0.0f, w1 = edx > 0.0f ? edx : 0.0f, w2 = exy > 0.0f ? exy : 0.0f;
  const float sum = w0 + w1 + w2;
  const float t = w.t, f = w.f;
  float t_out = t, f_out = f;
  if (sum > 0.0f) {
    const float s = 1.0f / sum;
    const float u0 = w0 * s, u1 = w1 * s, u2 = w2 * s;
    t_out = dot(v[sx].p * u0 + v[sy].p * u1 + D.p * u2, d);
    f_out = v[sx].f * u0 + v[sy].f * u1 + D.f * u2;
  }
  t_out = t_out > t ? t_out : t;  // never backwards
  ++w.st.segments;
  bool emitted = false;
  if (t_out > 0.0f) {
    // Behind the eye (a start inside the mesh): clip at t = 0.
    float ta = t, fa = f;
    if (ta < 0.0f) {
      fa = f + (f_out - f) * (-ta / (t_out - ta));
      ta = 0.0f;
    }
    if (mesh.cell_scalar)
      seg = {ta, t_out, mesh.cell_scalar[w.tet], mesh.cell_scalar[w.tet], w.tet};
    else
      seg = {ta, t_out, fa, f_out, w.tet};
    emitted = true;
  }
  const int32_t nt = r.nb[lz];
  if (nt < 0 || (mesh.inactive && mesh.inactive[nt])) {
    // Left through a boundary face: the next step looks for the next entry
    // beyond here, but not at or before this component's entry (a sliver
    // thinner than the rounding must not be entered twice).
    float t_lo = t_out - 1e-6f * (t_out > 1.0f ? t_out : 1.0f);
    w.t_lo = t_lo > w.t_entry ? t_lo : w.t_entry;
    w.enter = true;
    return emitted;
  }
  // The new entry face is (X, Y, D): D takes Z's slot role, Z's slot is free.
  const int slot_d = w.ifree;
  w.ia = sx, w.ib = sy, w.ic = slot_d, w.ifree = sz;
  w.eab = exy, w.ebc = eyd, w.eca = edx;
  w.tet = nt;
  w.t = t_out;
  w.f = f_out;
  return emitted;
}

// Walks the ray through the mesh from t = 0, calling
// on_segment(t_front, t_back, f_front, f_back, tet) -> bool (false stops the
// walk: early ray termination). Segments come in order along the ray.
template <class OnSegment>
OPTIVOL_HD inline WalkStats walk_mesh(const TetMeshView& mesh, const Ray& ray, OnSegment&& on_segment) {
  WalkState w;
  walk_begin(mesh, ray, w);
  while (!w.done) {
    WalkSegment s{};
    if (walk_step(mesh, w, s) && !on_segment(s.ta, s.tb, s.fa, s.fb, s.tet)) w.done = true;
  }
  return w.st;
}

// The face of tet r opposite slot i, ordered to face into the tet (its
// normal (b - a) x (c - a) toward the fourth point); pos(id) gives a point.
template <class Pos>
inline BoundaryFace inward_face(const TetRecord& r, int32_t tet, int i, const Pos& pos) {
  BoundaryFace f;
  for (int j = 0, k = 0; j < 4; ++j)
    if (j != i) f.v[k++] = r.v[j];
  f.tet = tet;
  const Vec3 a = pos(f.v[0]), b = pos(f.v[1]), c = pos(f.v[2]), d = pos(r.v[i]);
  const double ux = double(b.x) - a.x, uy = double(b.y) - a.y, uz = double(b.z) - a.z;
  const double vx = double(c.x) - a.x, vy = double(c.y) - a.y, vz = double(c.z) - a.z;
  const double wx = double(d.x) - a.x, wy = double(d.y) - a.y, wz = double(d.z) - a.z;
  if ((uy * vz - uz * vy) * wx + (uz * vx - ux * vz) * wy + (ux * vy - uy * vx) * wz < 0) {
    const int32_t t = f.v[1];
    f.v[1] = f.v[2];
    f.v[2] = t;
  }
  return f;
}

// The mesh walked by traverse/tet_walk.h from inside tet (tet < 0: rays
// enter from outside through the boundary BVH).
inline TetMeshView walk_from(const TetMeshView& mesh, int32_t tet) {
  TetMeshView v = mesh;
  v.start_tet = tet;
  auto pos = [&](int32_t id) {
    const MeshPoint& m = mesh.points[id];
    return Vec3(m.x, m.y, m.z);
  };
  if (tet >= 0)
    for (int i = 0; i < 4; ++i) v.start_faces[i] = inward_face(mesh.tets[tet], tet, i, pos);
  return v;
}

}  // namespace optivol

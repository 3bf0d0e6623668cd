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

namespace optivol {

struct TetRecord {
  int32_t v[4];   // point ids
  int32_t nb[4];  // nb[i]: the tet across the face opposite v[i], or -1 (boundary)
};

struct MeshPoint {
  float x, y, z;
  float f;  // the rendered point field (unused for cell fields)
};

// A boundary face ordered so that its normal (b - a) x (c - a) points into its tet.
struct BoundaryFace {
  int32_t v[3];
  int32_t tet;
};

// BVH node: count > 0: leaf over faces [first, first + count); count == 0:
// inner node whose children are this + 1 and `first`.
struct BvhNode {
  float lo[3];
  int32_t first;
  float hi[3];
  int32_t count;
};

struct TetMeshView {
  const TetRecord* tets = nullptr;
  const MeshPoint* points = nullptr;
  const float* cell_scalar = nullptr;  // non-null: one value per tet (constant in the tet)
  const BoundaryFace* faces = nullptr;
  const BvhNode* nodes = nullptr;
  int32_t ntets = 0;
  int32_t max_steps = 0;  // walk guard: a ray visits each tet at most about once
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

// A point seen from the ray: p = P - o (float, the geometry all predicates
// are exact on), m = p x d and the bound of its terms, in double.
struct WalkVertex {
  int32_t id;
  Vec3 p;
  double m[3], ma[3];
  float f;
};

OPTIVOL_HD OPTIVOL_INLINE WalkVertex walk_vertex(const TetMeshView& mesh, int32_t id, const RayFrame& r) {
  const MeshPoint& q = mesh.points[id];
  WalkVertex w;
  w.id = id;
  w.p = Vec3(q.x - r.o.x, q.y - r.o.y, q.z - r.o.z);
  w.f = q.f;
  const double px = w.p.x, py = w.p.y, pz = w.p.z, dx = r.d.x, dy = r.d.y, dz = r.d.z;
  // Products of two floats are exact in double: one rounding per component.
  w.m[0] = py * dz - pz * dy;
  w.m[1] = pz * dx - px * dz;
  w.m[2] = px * dy - py * dx;
  w.ma[0] = std::fabs(py * dz) + std::fabs(pz * dy);
  w.ma[1] = std::fabs(pz * dx) + std::fabs(px * dz);
  w.ma[2] = std::fabs(px * dy) + std::fabs(py * dx);
  return w;
}

namespace detail {
OPTIVOL_HD OPTIVOL_INLINE void two_sum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bb = s - a;
  e = (a - (s - bb)) + (b - bb);
}

// Exact sign of p . (q x d) for float p, q, d: six products p_a q_b d_c, each
// exact as a double pair (p_a q_b is exact; the product with d_c splits by
// FMA), summed into a nonoverlapping expansion (Shewchuk 1997) whose largest
// nonzero component has the sign of the sum.
OPTIVOL_HD inline int exact_sign(Vec3 p, Vec3 q, Vec3 d) {
  const double a[6] = {double(p.x) * q.y,  -double(p.x) * q.z, double(p.y) * q.z,
                       -double(p.y) * q.x, double(p.z) * q.x,  -double(p.z) * q.y};
  const double c[6] = {d.z, d.y, d.x, d.z, d.y, d.x};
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
}  // namespace detail

// e(p, q) = d . (p x q) = p . (q x d), antisymmetric, evaluated from the
// smaller id so that an edge gets the same value wherever it is met. Its sign
// is exact: the double value when it exceeds its rounding bound (4 ulps of the
// sum of the terms' magnitudes; 1e-15 leaves a factor 2), else the expansion.
// An exact zero (ray meeting the edge's line) takes the sign it has for the
// ray moved by eps u + eps^2 v: e - eps (q - p).v + eps^2 (q - p).u. That is a
// real line, so all decisions stay those of one line in general position.
OPTIVOL_HD inline double edge_product(const WalkVertex& p, const WalkVertex& q, const RayFrame& r) {
  if (p.id > q.id) return -edge_product(q, p, r);
  const double e = double(p.p.x) * q.m[0] + double(p.p.y) * q.m[1] + double(p.p.z) * q.m[2];
  const double bound = 1e-15 * (std::fabs(double(p.p.x)) * q.ma[0] + std::fabs(double(p.p.y)) * q.ma[1] +
                                std::fabs(double(p.p.z)) * q.ma[2]);
  if (std::fabs(e) > bound) return e;
  int s = detail::exact_sign(p.p, q.p, r.d);
  if (s == 0) {
    const Vec3 dq = q.p - p.p;
    const float rv = dot(dq, r.v), ru = dot(dq, r.u);
    s = rv != 0.0f ? (rv > 0.0f ? -1 : 1) : (ru >= 0.0f ? 1 : -1);
  }
  return s > 0 ? (e > 1e-300 ? e : 1e-300) : (e < -1e-300 ? e : -1e-300);
}

// The face (A, B, C) through which the ray enters a tet: e(A,B), e(B,C),
// e(C,A) > 0, with the parameter and scalar of the crossing.
struct WalkFace {
  WalkVertex a, b, c;
  double eab, ebc, eca;
  int32_t tet;
  float t, f;
};

struct WalkStats {
  uint32_t segments = 0;
  uint32_t ties = 0;     // sign patterns no line gives: impossible with exact signs (counted as a check)
  uint32_t entries = 0;  // boundary entries (1 for convex meshes)
  bool aborted = false;  // the step guard fired
};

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

// The first boundary face the ray enters with t > t_lo (and t >= 0).
// Returns false when there is none.
OPTIVOL_HD inline bool first_entry(const TetMeshView& mesh, const Ray& ray, float t_lo, WalkFace& out) {
  if (!mesh.nodes) return false;
  const RayFrame fr = ray_frame(ray);
  const Vec3 o = ray.o, d = ray.d;
  const Vec3 inv(1.0f / d.x, 1.0f / d.y, 1.0f / d.z);
  float best = FLT_MAX;
  bool found = false;
  int32_t stack[64];
  int sp = 0;
  stack[sp++] = 0;
  const float lo = t_lo > 0.0f ? t_lo : 0.0f;
  while (sp > 0) {
    const BvhNode& n = mesh.nodes[stack[--sp]];
    float tn;
    // Boxes are padded at build time, so rounding here never drops a face.
    if (!detail::slab(n, o, inv, lo, best, tn)) continue;
    if (n.count == 0) {
      const int32_t self = int32_t(&n - mesh.nodes);
      stack[sp++] = n.first;
      stack[sp++] = self + 1;
      continue;
    }
    for (int32_t i = n.first; i < n.first + n.count; ++i) {
      const BoundaryFace& bf = mesh.faces[i];
      const WalkVertex a = walk_vertex(mesh, bf.v[0], fr);
      const WalkVertex b = walk_vertex(mesh, bf.v[1], fr);
      const double eab = edge_product(a, b, fr);
      if (!(eab > 0.0)) continue;
      const WalkVertex c = walk_vertex(mesh, bf.v[2], fr);
      const double ebc = edge_product(b, c, fr);
      if (!(ebc > 0.0)) continue;
      const double eca = edge_product(c, a, fr);
      if (!(eca > 0.0)) continue;
      // Barycentric weights of the crossing: e(B,C) for A, e(C,A) for B, e(A,B) for C.
      const double s = 1.0 / (ebc + eca + eab);
      const float wa = float(ebc * s), wb = float(eca * s), wc = float(eab * s);
      const Vec3 p = a.p * wa + b.p * wb + c.p * wc;
      const float t = dot(p, d);
      if (!(t > t_lo) || t < 0.0f || t >= best) continue;
      best = t;
      found = true;
      out = {a, b, c, eab, ebc, eca, bf.tet, t, a.f * wa + b.f * wb + c.f * wc};
    }
  }
  return found;
}

// Walks the ray through the mesh from t = 0, calling
// on_segment(t_front, t_back, f_front, f_back, tet) -> bool (false stops the
// walk: early ray termination). Segments come in order along the ray.
template <class OnSegment>
OPTIVOL_HD inline WalkStats walk_mesh(const TetMeshView& mesh, const Ray& ray, OnSegment&& on_segment) {
  WalkStats st;
  const RayFrame fr = ray_frame(ray);
  const Vec3 d = ray.d;
  WalkFace cur;
  float t_lo = -FLT_MAX;
  int32_t steps = 0;
  while (first_entry(mesh, ray, t_lo, cur)) {
    ++st.entries;
    const float t_entry = cur.t;
    for (;;) {
      if (++steps > mesh.max_steps) {
        st.aborted = true;
        return st;
      }
      const TetRecord& r = mesh.tets[cur.tet];
      // Local slots of A, B, C, and the apex D (the fourth point).
      int ia = 0, ib = 0, ic = 0, id = 0;
      for (int k = 0; k < 4; ++k) {
        const int32_t v = r.v[k];
        if (v == cur.a.id)
          ia = k;
        else if (v == cur.b.id)
          ib = k;
        else if (v == cur.c.id)
          ic = k;
        else
          id = k;
      }
      const WalkVertex D = walk_vertex(mesh, r.v[id], fr);
      const double xa = edge_product(D, cur.a, fr), xb = edge_product(D, cur.b, fr), xc = edge_product(D, cur.c, fr);
      // The exit face is ABD iff e(B,D) > 0 and e(D,A) > 0 (with e(A,B) > 0
      // from the entry), i.e. xa > 0 > xb; likewise BCD and CAD.
      int exit;
      if (xa > 0.0 && xb < 0.0)
        exit = 0;
      else if (xb > 0.0 && xc < 0.0)
        exit = 1;
      else if (xc > 0.0 && xa < 0.0)
        exit = 2;
      else {
        // (+,+,+) or (-,-,-): no line gives these, so exact signs never do;
        // kept as a guard (a degenerate tet), taking the face whose
        // condition fails by the least.
        ++st.ties;
        if (xa > 0.0)
          exit = (xa <= xb && xa <= xc) ? 2 : (xb <= xc ? 0 : 1);
        else
          exit = (-xa <= -xb && -xa <= -xc) ? 0 : (-xb <= -xc ? 1 : 2);
      }
      WalkFace next;
      double w0, w1, w2;
      int opposite;
      if (exit == 0) {  // ABD, opposite C
        w0 = -xb, w1 = xa, w2 = cur.eab;
        next = {cur.a, cur.b, D, cur.eab, -xb, xa, 0, 0, 0};
        opposite = ic;
      } else if (exit == 1) {  // BCD, opposite A
        w0 = -xc, w1 = xb, w2 = cur.ebc;
        next = {cur.b, cur.c, D, cur.ebc, -xc, xb, 0, 0, 0};
        opposite = ia;
      } else {  // CAD, opposite B
        w0 = -xa, w1 = xc, w2 = cur.eca;
        next = {cur.c, cur.a, D, cur.eca, -xa, xc, 0, 0, 0};
        opposite = ib;
      }
      w0 = w0 > 0.0 ? w0 : 0.0;
      w1 = w1 > 0.0 ? w1 : 0.0;
      w2 = w2 > 0.0 ? w2 : 0.0;
      const double sum = w0 + w1 + w2;
      float t_out = cur.t, f_out = cur.f;
      if (sum > 0.0) {
        const double s = 1.0 / sum;
        const float u0 = float(w0 * s), u1 = float(w1 * s), u2 = float(w2 * s);
        t_out = dot(next.a.p * u0 + next.b.p * u1 + D.p * u2, d);
        f_out = next.a.f * u0 + next.b.f * u1 + D.f * u2;
      }
      t_out = t_out > cur.t ? t_out : cur.t;  // never backwards
      ++st.segments;
      const bool go = mesh.cell_scalar
                          ? on_segment(cur.t, t_out, mesh.cell_scalar[cur.tet], mesh.cell_scalar[cur.tet], cur.tet)
                          : on_segment(cur.t, t_out, cur.f, f_out, cur.tet);
      if (!go) return st;
      const int32_t nt = r.nb[opposite];
      if (nt < 0) {
        // Left through a boundary face: look for the next entry beyond here,
        // but not at or before this component's entry (a sliver thinner than
        // the rounding must not be entered twice).
        t_lo = t_out - 1e-6f * (t_out > 1.0f ? t_out : 1.0f);
        t_lo = t_lo > t_entry ? t_lo : t_entry;
        break;
      }
      next.tet = nt;
      next.t = t_out;
      next.f = f_out;
      cur = next;
    }
  }
  return st;
}

}  // namespace optivol

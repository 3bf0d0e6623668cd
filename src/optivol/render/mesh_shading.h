// Local illumination on tetrahedral meshes (survey §3), shared by the ray
// caster and projected tetrahedra: one segment (tet t, ray parameters ta..tb,
// scalars fa..fb) shaded and composited.
//  - Closed forms (no 2D TF, presence, lighting TF or vicinity): the light a
//    segment's particles reflect, Gooch's two terms and the silhouette factor
//    from the gradient at the segment's midpoint, exact for cell gradients
//    under directional lights (n and L constant along the segment).
//  - Sampled: a 2D TF, surface presence, Lum & Ma's lighting TF or Stewart's
//    vicinity make the source term a function of more than the scalar, and
//    the segment is integrated by sampling it (gauss, riemann, exact or
//    constant), each sample classified by SurfaceTerms with this mesh's probe.
#pragma once

#include <cmath>
#include <cstdint>

#include "optivol/integrate/mesh_schemes.h"
#include "optivol/integrate/tracking.h"
#include "optivol/light/shade.h"
#include "optivol/medium/mesh_medium.h"
#include "optivol/traverse/tet_walk.h"

namespace optivol {

// Barycentric coordinates and point location in a tet mesh.
struct MeshLocator {
  const TetRecord* tets = nullptr;
  const MeshPoint* points = nullptr;
  int32_t max_steps = 1024;  // walk guard (a visibility walk may cycle on non-Delaunay meshes)

  OPTIVOL_HD OPTIVOL_INLINE Vec3 pos(int32_t v) const {
    const MeshPoint& m = points[v];
    return Vec3(m.x, m.y, m.z);
  }
  // l[i]: the weight of vertex slot i at p (sum 1; all >= 0 inside). False
  // for a degenerate tet.
  OPTIVOL_HD OPTIVOL_INLINE bool barycentric(int32_t t, Vec3 p, float l[4]) const {
    const TetRecord& r = tets[t];
    const Vec3 p0 = pos(r.v[0]);
    const Vec3 e1 = pos(r.v[1]) - p0, e2 = pos(r.v[2]) - p0, e3 = pos(r.v[3]) - p0, q = p - p0;
    const float det = dot(e1, cross(e2, e3));
    if (!(std::fabs(det) > 0.0f)) return false;
    l[1] = dot(q, cross(e2, e3)) / det;
    l[2] = dot(e1, cross(q, e3)) / det;
    l[3] = dot(e1, cross(e2, q)) / det;
    l[0] = 1.0f - l[1] - l[2] - l[3];
    return true;
  }
  // The point field at p by a visibility walk from tet t (Devillers, Pion &
  // Teillaud 2002): step across the face of the most negative weight until
  // all are >= 0 (within rounding). t becomes the tet reached. Returns false
  // when the walk leaves the mesh (p is outside it, or beyond a concavity);
  // f is then the last tet's value at p with its weights clamped to >= 0.
  OPTIVOL_HD inline bool value(Vec3 p, int32_t& t, float& f) const {
    float l[4] = {1, 0, 0, 0};
    bool inside = false;
    for (int32_t s = 0; s < max_steps; ++s) {
      if (!barycentric(t, p, l)) {
        l[0] = 1, l[1] = l[2] = l[3] = 0;
        break;
      }
      int32_t i = 0;
      for (int32_t k = 1; k < 4; ++k)
        if (l[k] < l[i]) i = k;
      if (l[i] >= -1e-6f) {
        inside = true;
        break;
      }
      const int32_t nb = tets[t].nb[i];
      if (nb < 0) break;
      t = nb;
    }
    float sum = 0.0f;
    for (float& w : l) sum += (w = w > 0.0f ? w : 0.0f);
    f = 0.0f;
    for (int32_t k = 0; k < 4; ++k) f += l[k] / sum * points[tets[t].v[k]].f;
    return inside;
  }
  // Per-point data a interpolated linearly at p in tet t.
  template <class T>
  OPTIVOL_HD OPTIVOL_INLINE T interpolate(const T* a, int32_t t, Vec3 p) const {
    float l[4];
    const TetRecord& r = tets[t];
    if (!barycentric(t, p, l)) return a[r.v[0]];
    return a[r.v[0]] * l[0] + a[r.v[1]] * l[1] + a[r.v[2]] * l[2] + a[r.v[3]] * l[3];
  }
};

struct MeshShading {
  // The shading setup (terms.shading) and whether it lights (terms.lit), for
  // both paths; the rest of terms for the sampled one.
  SurfaceTerms terms;
  // Sampled models: terms.tf2d/presence/ltf, or shading.model Vicinity.
  bool sampled = false;
  MeshLocator loc;
  const Vec3* grad = nullptr;  // per tet, or per point when vertex
  bool vertex = false;
  const float* vicinity = nullptr;  // per point: the unoccluded fraction
  TetMeshView mesh;                 // the whole mesh, for the exact walk to a point
  float half_dt = 0;                // presence contour: half a step (world)
  // --shadows: the mesh medium of the same field and TF (per-tet majorants
  // skip empty cells), marched at shadow_dt (world) from the sample's tet.
  MeshMedium shadow;
  float shadow_dt = 0;

  // The field at p + dist u (u unit), p in tet t. The visibility walk from
  // `hint` finds it when it can; where it stops at the boundary (the point
  // is outside, or beyond a concavity) the exact walk along the segment from
  // p decides: the value there if the segment reaches it without leaving
  // the mesh, else the value where the segment first leaves it. So the
  // result does not depend on where the walk started, except for a point
  // across a gap of a non-convex mesh, which a walk from one side may reach
  // around the gap and one from another may not. hint becomes the tet found.
  OPTIVOL_HD inline float value_toward(Vec3 p, int32_t t, Vec3 u, float dist, int32_t& hint) const {
    float f;
    if (loc.value(p + u * dist, hint, f)) return f;
    hint = t;
    f = 0.0f;
    bool any = false;
    TetMeshView v = walk_from(mesh, t);
    v.nodes = nullptr;  // no re-entry: the walk ends where the segment leaves the mesh
    walk_mesh(v, Ray{p, u}, [&](float ta, float tb, float fa, float fb, int32_t tet) {
      if (!any) f = fa;
      any = true;
      if (tb >= dist) {
        f = tb > ta ? fa + (fb - fa) * ((dist - ta) / (tb - ta)) : fb;
        hint = tet;
        return false;
      }
      f = fb;
      return true;
    });
    if (!any) loc.value(p, hint, f);  // p itself on the boundary, facing out: its own value
    return f;
  }

  OPTIVOL_HD OPTIVOL_INLINE Vec3 gradient_at(int32_t t, Vec3 p) const {
    if (!grad) return Vec3();
    if (!vertex) return grad[t];
    return loc.interpolate(grad, t, p);
  }

  // SurfaceTerms' probe at world point p of tet t: the gradient g and the
  // vicinity vis there (both linear along a segment: barycentric weights
  // are affine in p), f varying along the ray by slope per world unit (the
  // tet's linear interpolant).
  struct Probe {
    const MeshShading& s;
    int32_t t;
    Vec3 p, g;
    float f, slope, vis;
    OPTIVOL_HD OPTIVOL_INLINE Vec3 gradient() const { return g; }
    OPTIVOL_HD OPTIVOL_INLINE Vec3 position() const { return p; }
    OPTIVOL_HD OPTIVOL_INLINE float contour() const {
      const float h = slope * s.half_dt;
      return s.terms.presence.contour(f - h, f + h);
    }
    OPTIVOL_HD OPTIVOL_INLINE float vicinity() const { return vis; }
    // The medium's transmittance from world point q (in tet t) toward light li (unit l).
    OPTIVOL_HD OPTIVOL_INLINE Rgb transmittance(const Light& li, Vec3 q, Vec3 l) const {
      return to_rgb(march_transmittance(s.shadow, Ray{q, l}, li.distance(q), {t}, s.shadow_dt));
    }
    // The walks start where the previous sample's ended (hint[0], hint[1]:
    // the next point is near), at first from the sample's tet.
    int32_t* hint;
    OPTIVOL_HD OPTIVOL_INLINE void across(Vec3 gr, float gl, float d, float& fa, float& fb) const {
      const Vec3 u = gr / gl;
      fa = s.value_toward(p, t, u, d, hint[0]);
      fb = s.value_toward(p, t, -u, d, hint[1]);
    }
  };

  // Whether segment() composites the scheme's bare segments (no lighting,
  // no silhouettes, no sampled models).
  OPTIVOL_HD bool plain() const { return !sampled && !terms.lit && !(terms.shading.silhouette > 0.0f); }

  // The segment composited behind a. ray_hint: where the lighting TF's two
  // walks of the ray's previous sample ended ({-1, -1} at the ray's start;
  // null: each segment starts them from its tet).
  template <MeshScheme S>
  OPTIVOL_HD inline void segment(const MeshOptics& m, const Ray& ray, int32_t t, float ta, float tb, float fa, float fb,
                                 Accum& a, OpticalCache& oc, int32_t* ray_hint = nullptr) const {
    if constexpr (samples_source(S)) {  // decode pairs sampled models with these schemes only
      if (sampled) {
        const float D = tb - ta;
        if (!(D > 0.0f)) return;
        const float slope = (fb - fa) / D;
        const Vec3 view = -ray.d, pa = ray.o + ray.d * ta, pb = ray.o + ray.d * tb;
        // The gradient and vicinity at the ends, linear in between.
        const Vec3 ga = gradient_at(t, pa), dg = gradient_at(t, pb) - ga;
        const float va = vicinity ? loc.interpolate(vicinity, t, pa) : 0.0f;
        const float dv = vicinity ? loc.interpolate(vicinity, t, pb) - va : 0.0f;
        int32_t local[2] = {t, t};
        int32_t* hint = ray_hint ? ray_hint : local;
        if (hint[0] < 0) hint[0] = hint[1] = t;
        auto at = [&](float x) {
          const float f = fa + (fb - fa) * x;
          Optical o = m.tf(f);
          terms.apply(f, o, view, Probe{*this, t, pa + (pb - pa) * x, ga + dg * x, f, slope, va + dv * x, hint});
          return o;
        };
        sampled_segment<S>(m, D, at, a);
        return;
      }
    }
    const ShadingSetup& shading = terms.shading;
    const bool silhouette = shading.silhouette > 0.0f;
    if (!terms.lit && !silhouette) {
      mesh_segment_iso<S>(m, tb - ta, fa, fb, a, oc);
      return;
    }
    const Vec3 pm = ray.o + ray.d * (0.5f * (ta + tb)), view = -ray.d;
    const Vec3 g = gradient_at(t, pm);
    // Silhouettes scale tau and C by one k: the segment integrated over k ds
    // (the optical depth and the emission scale alike).
    const float ds = (tb - ta) * (silhouette ? silhouette_factor(shading, g, length(g), view) : 1.0f);
    Accum s;
    mesh_segment_iso<S>(m, ds, fa, fb, s, oc);
    if (shading.model == ShadingModel::Gooch) {
      // Gooch's colour is C' = A C + B tau. Along the segment, int C T = s.L
      // and int tau T = 1 - s.T, so its radiance is A s.L + B (1 - s.T).
      Rgb A, B;
      gooch_terms(shading, g, pm, view, A, B);
      s.L = A * s.L + B * (1.0f - s.T);
    } else if (terms.lit) {
      // The segment's emission times the light its particles reflect.
      s.L = s.L * reflected(shading, g, pm, view);
    }
    composite_behind(a, {s.L, s.T});
  }
};

}  // namespace optivol

// The tetrahedral-mesh medium (DESIGN.md §2, Medium): what the scattering
// estimators see of a mesh, through the same interface as the grid medium
// (medium/grid_medium.h). A ray's majorant intervals are its cell segments
// from the exact walk (traverse/tet_walk.h), each with its tet's majorant:
// the scalar is linear in a tet, so it stays within the range of the tet's
// four point values and sigma_maj = max tau over that range bounds sigma_t
// exactly. A point on a segment is queried by interpolating the segment's end
// values (exact: barycentric weights are affine along the ray). A ray that
// starts inside the mesh (a scattering or shadow ray) starts its walk in the
// tet where its origin was found, handed over as the Hint.
#pragma once

#include <cstdint>

#include "optivol/core/clip.h"
#include "optivol/optics/optical_properties.h"
#include "optivol/traverse/tet_walk.h"

namespace optivol {

struct MeshMedium {
  TetMeshView mesh;                 // for_each_majorant: start_tet unused (hints and eye_tet start walks inside)
  const float* majorant = nullptr;  // per tet, renderer order
  const float* minorant = nullptr;  // per tet: the least sigma_t there (null: 0, no control)
  int32_t eye_tet = -1;             // the tet holding a perspective eye (-1: outside)
  ScatteringTfView optics;
  ClipRegion clip;  // world coordinates (core/clip.h): no medium outside it, segments cut exactly

  // fn's segments of a walk, cut to the clip region's interval of the ray
  // (the scalar linear along each: the cut ends' values interpolated), the
  // walk stopped past it.
  template <class Fn>
  OPTIVOL_HD OPTIVOL_INLINE auto clipped(const Ray& ray, Fn& fn) const {
    float c0 = 0.0f, c1 = 3.0e38f;
    const bool any = clip_ray(clip, ray, c0, c1);
    return [&fn, c0, c1, any](float ta, float tb, float fa, float fb, int32_t tet) {
      if (!any || !(ta < c1)) return false;
      if (!(tb > c0)) return true;
      const float len = tb - ta;
      if (ta < c0) {
        fa = fa + (fb - fa) * ((c0 - ta) / len);
        ta = c0;
      }
      if (tb > c1) {
        fb = fa + (fb - fa) * ((c1 - ta) / (tb - ta));
        tb = c1;
      }
      return !(tb > ta) || fn(ta, tb, fa, fb, tet);
    };
  }

  struct Segment {
    float t0, t1, sigma_maj;
    float f0, f1;
    int32_t tet;
    float sigma_min = 0;  // a lower bound of sigma_t on the interval (residual ratio tracking's control)
  };
  struct Hint {
    int32_t tet = -1;  // the tet holding the ray's origin (-1: outside; enter through the boundary)
  };

  OPTIVOL_HD Hint hint(const Segment& s, float) const { return {s.tet}; }
  OPTIVOL_HD Hint camera_hint() const { return {eye_tet}; }

  OPTIVOL_HD OPTIVOL_INLINE OpticalProperties<RgbSpectrum> at(const Segment& s, float t) const {
    const float len = s.t1 - s.t0;
    const float w = len > 0.0f ? (t - s.t0) / len : 0.0f;
    return optics(s.f0 + (s.f1 - s.f0) * w);
  }

  // The cell segments along a camera ray for the deterministic schemes
  // (DESIGN.md §2: "the segments along a ray"): the exact walk through the
  // tets `mesh` walks (an empty-space view skips the tets the TF leaves
  // empty), from its start_tet (the eye's, set once per frame by walk_from)
  // or through the boundary. fn(ta, tb, fa, fb, tet) -> bool (false stops);
  // returns the walk's counters.
  template <class Fn>
  OPTIVOL_HD OPTIVOL_INLINE WalkStats for_each_segment(const Ray& ray, Fn&& fn) const {
    if (clip.active()) return walk_mesh(mesh, ray, clipped(ray, fn));
    return walk_mesh(mesh, ray, fn);
  }

  // The scalar along a camera ray as linear pieces fn(t0, t1, f0, f1) ->
  // bool: the exact segments of the walk through every tet (`mesh` must not
  // be an empty-space view), from the eye's tet (the projections:
  // render/projection.h; the step and jitter are a grid's).
  template <class Fn, class Skip>
  OPTIVOL_HD void for_each_value_piece(const Ray& ray, float dt, float jitter, Fn&& fn, Skip&&) const {
    for_each_value_piece(ray, dt, jitter, fn);  // every segment: a walk has no cheaper way past a tet
  }
  template <class Fn>
  OPTIVOL_HD void for_each_value_piece(const Ray& ray, float, float, Fn&& fn) const {
    auto piece = [&](float ta, float tb, float fa, float fb, int32_t) { return fn(ta, tb, fa, fb); };
    if (clip.active())
      walk_mesh(walk_from(mesh, eye_tet), ray, clipped(ray, piece));
    else
      walk_mesh(walk_from(mesh, eye_tet), ray, piece);
  }

  template <class Fn>
  OPTIVOL_HD void for_each_majorant(const Ray& ray, float tmax, Hint h, Fn&& fn) const {
    const TetMeshView v = walk_from(mesh, h.tet);
    auto seg = [&](float ta, float tb, float fa, float fb, int32_t tet) {
      if (!(ta < tmax)) return false;
      if (tb > tmax) {
        fb = fa + (fb - fa) * ((tmax - ta) / (tb - ta));
        tb = tmax;
      }
      if (!(tb > ta)) return true;
      return fn(Segment{ta, tb, majorant[tet], fa, fb, tet, minorant ? minorant[tet] : 0.0f});
    };
    if (clip.active())
      walk_mesh(v, ray, clipped(ray, seg));
    else
      walk_mesh(v, ray, seg);
  }
};

}  // namespace optivol

// Refraction on tetrahedral meshes (survey §3.4; Rodgman & Chen 2001, Li &
// Mueller 2005), the two models of render/grid_refraction.h on a mesh:
//  - continuous: n(x) = n(f(x)) through the index TF, grad n = n'(f) grad f
//    with the cell or vertex gradients; the path follows the ray equation
//    with the same leapfrog step in sigma (light/refraction.h). Each step's
//    chord is walked through the tets it crosses (traverse/tet_walk.h from
//    the tet the chord starts in) and integrated per tet segment by the
//    frame's scheme, so a straight path is the ray caster's integral exactly.
//  - snell: the isovalues are interfaces between regions of constant index.
//    Paths are straight within a region; f is linear in each tet, so the
//    crossing is exact on the segment. There the path splits into the
//    reflected and refracted branches, weighted by the Fresnel reflectance R
//    and 1 - R (all reflected under total internal reflection); the first
//    `depth` splits follow both, beyond it the likelier branch carries the
//    whole weight.
// A path leaving the mesh sees the environment map's radiance in its
// direction, or the background; the pixel's T is the weight of the paths
// that left. The mesh boundary is not an interface. A bent (continuous) path
// whose chord ends outside the mesh leaves there: gaps of a non-convex mesh
// are crossed by straight (snell) pieces only. A clip region (--crop,
// --clip-plane) keeps the medium inside it, the segments cut exactly (f
// linear along each), its faces no interfaces (as the mesh boundary): a
// path that leaves the convex region has left the medium.
#pragma once

#include <cfloat>
#include <cmath>
#include <cstdint>

#include "optivol/core/clip.h"
#include "optivol/light/environment.h"
#include "optivol/light/refraction.h"
#include "optivol/render/emission_absorption.h"
#include "optivol/render/grid_refraction.h"
#include "optivol/render/mesh_shading.h"

namespace optivol {

template <MeshScheme S>
struct MeshRefractionTracer {
  RefractionMode mode = RefractionMode::Snell;
  TetMeshView mesh;  // the whole mesh (interfaces may lie where the TF is zero)
  MeshOptics optics;
  MeshShading geo;  // the gradients and the point locator
  float dt = 1;     // continuous: arc length per step
  float diag = 1;   // the mesh's bounding diagonal (step guard)
  float ert_threshold = 0;
  IndexMapView index;
  const float* iso = nullptr;
  int32_t niso = 0;
  const float* region_n = nullptr;
  int32_t depth = 6;
  float eps = 1e-6f;  // a new piece starts past the interface it leaves
  ClipRegion clip;    // world (none: n = 0)

  // Where a straight piece ended.
  struct PieceEnd {
    bool inside = false;   // stopped inside the mesh (at t_max or an interface)
    bool hit = false;      // at an interface, into region `to`
    bool dropped = false;  // early termination: the path's weight ran out
    float t = 0;           // the last segment's back (the exit, when it left)
    int32_t tet = -1, to = 0;
  };

  TetMeshView from(int32_t tet) const { return walk_from(mesh, tet); }

  // The straight piece from o along unit d, from tet `tet` (or entering the
  // mesh when tet < 0), up to t_max, composited into acc. region >= 0: stop
  // at the first point past t_min where f leaves that region's bracket
  // (region -1: take the region of the first segment's front).
  PieceEnd piece(Vec3 o, Vec3 d, int32_t tet, float t_max, int32_t& region, float t_min, Accum& acc) const {
    PieceEnd end;
    OpticalCache oc;
    // The clip region's interval [c0, c1]: the piece ends inside the medium
    // at t_max, or leaves it at c1 before.
    float c0 = 0.0f, c1 = FLT_MAX;
    if (clip.active() && !clip_ray(clip, Ray{o, d}, c0, c1)) return end;
    const float lim = t_max < c1 ? t_max : c1;
    const bool stays = t_max <= c1;
    walk_mesh(from(tet), Ray{o, d}, [&](float ta, float tb, float fa, float fb, int32_t t) {
      if (tb <= c0) return true;  // before the region: no medium
      if (ta < c0) {
        fa = fa + (fb - fa) * ((c0 - ta) / (tb - ta));
        ta = c0;
      }
      if (ta >= lim) {
        end.inside = stays;
        return false;
      }
      const bool cut = tb >= lim;
      if (cut) {
        fb = tb > ta ? fa + (fb - fa) * ((lim - ta) / (tb - ta)) : fb;
        tb = lim;
      }
      if (mode == RefractionMode::Snell) {
        if (region < 0) {
          region = 0;
          while (region < niso && fa >= iso[region]) ++region;
        }
        // Leaving [lo, hi) upward through hi or downward through lo.
        float tc = FLT_MAX, vc = 0;
        int32_t to = region;
        auto cross = [&](float val, int32_t r) {
          const float s = (val - fa) / (fb - fa), t_x = ta + s * (tb - ta);
          if (s >= 0.0f && s <= 1.0f && t_x >= t_min && t_x < tc) tc = t_x, vc = val, to = r;
        };
        if (region < niso && fb >= iso[region] && fb > fa) cross(iso[region], region + 1);
        if (region > 0 && fb < iso[region - 1] && fb < fa) cross(iso[region - 1], region - 1);
        if (tc < FLT_MAX) {
          mesh_segment<S>(optics, tc - ta, fa, vc, acc, oc);
          end = {true, true, false, tc, t, to};
          return false;
        }
      }
      mesh_segment<S>(optics, tb - ta, fa, fb, acc, oc);
      end = {cut && stays, false, false, tb, t, region};
      if (cut) return false;
      end.dropped = acc.T < ert_threshold;
      return !end.dropped;
    });
    return end;
  }

  // The path integral of `ray`; leave(d, w) is the radiance of a path leaving
  // the mesh in direction d with weight w.
  template <class Leave>
  RayRadiance trace(const Ray& ray, int32_t start_tet, Leave&& leave) const {
    return mode == RefractionMode::Snell ? snell(ray, start_tet, leave) : continuous(ray, start_tet, leave);
  }

  template <class Leave>
  RayRadiance continuous(const Ray& ray, int32_t start_tet, Leave& leave) const {
    RayRadiance out;
    // The entry: the first segment along the straight ray (inside the clip
    // region: its front cut to the region's entry c0).
    bool entered = false;
    float t_in = 0, f_in = 0;
    int32_t tet = -1;
    float c0 = 0.0f, c1 = FLT_MAX;
    if (!clip.active() || clip_ray(clip, ray, c0, c1))
      walk_mesh(from(start_tet), ray, [&](float ta, float tb, float fa, float fb, int32_t t) {
        if (tb <= c0) return true;
        if (ta >= c1) return false;
        entered = true;
        t_in = ta < c0 ? c0 : ta;
        f_in = ta < c0 ? fa + (fb - fa) * ((c0 - ta) / (tb - ta)) : fa;
        tet = t;
        return false;
      });
    if (!entered) {
      out.L = leave(ray.d, 1.0f);
      return out;
    }
    auto field = [&](Vec3 x, float& n, Vec3& gn, int32_t& t) {
      float f;
      geo.loc.value(x, t, f);
      float dn;
      n = index.eval(f, dn);
      gn = dn != 0.0f ? geo.gradient_at(t, x) * dn : Vec3();
    };
    Vec3 x = ray.o + ray.d * t_in;
    Vec3 vel = ray.d * index(f_in);
    Accum acc;
    const float max_steps = 16.0f * (diag / dt) + 64.0f;
    bool left = false;
    for (float k = 0; k < max_steps; k += 1.0f) {
      const float n = length(vel);
      Vec3 x1 = x, v1 = vel;
      int32_t tm = tet;
      ray_equation_step(x1, v1, dt / n, [&](Vec3 p, float& nn, Vec3& gn) { field(p, nn, gn, tm); });
      const Vec3 chord = x1 - x;
      const float ds = length(chord);
      if (!(ds > 0.0f)) break;
      const Vec3 dir = chord / ds;
      int32_t none = 0;
      const PieceEnd e = piece(x, dir, tet, ds, none, 0.0f, acc);
      out.samples += 1;
      if (e.dropped) {
        left = true;
        break;
      }
      if (!e.inside) {
        // Left the mesh within the chord: v there by linear interpolation.
        vel = vel + (v1 - vel) * (e.tet >= 0 ? e.t / ds : 0.0f);
        left = true;
        break;
      }
      x = x1;
      vel = v1;
      tet = e.tet;
      if (acc.T < ert_threshold) {
        left = true;
        break;
      }
    }
    out.L = acc.L;
    if (left) out.L += leave(normalize(vel), acc.T) * acc.T;
    out.T = left ? acc.T : 0.0f;  // a trapped path sends nothing out
    return out;
  }

  template <class Leave>
  RayRadiance snell(const Ray& ray, int32_t start_tet, Leave& leave) const {
    RayRadiance out;
    struct Branch {
      Vec3 o, d;
      float w;
      int32_t tet, region, depth, events;
    };
    Branch stack[kMaxRefractionDepth + 2];
    int32_t sp = 0;
    stack[sp++] = {ray.o, ray.d, 1.0f, start_tet, -1, 0, 0};
    float T_out = 0;
    Rgb L;
    while (sp > 0) {
      const Branch b = stack[--sp];
      Accum acc;
      acc.T = b.w;
      int32_t region = b.region;
      const PieceEnd e = piece(b.o, b.d, b.tet, FLT_MAX, region, b.events > 0 ? eps : 0.0f, acc);
      L += acc.L;
      const float w = acc.T;
      if (e.dropped) continue;
      if (!e.hit) {
        L += leave(b.d, w) * w;
        T_out += w;
        continue;
      }
      const Vec3 x = b.o + b.d * e.t;
      const int32_t r_to = e.to;
      if (b.events >= 4 * kMaxRefractionDepth) continue;  // a trapped path (total reflection) sends nothing out
      interface_split(b.d, geo.gradient_at(e.tet, x), region_n[region], region_n[r_to], w, b.depth < depth,
                      [&](Vec3 dir, float wt, bool crossed, bool split) {
                        stack[sp++] = {x,           dir, wt, e.tet, crossed ? r_to : region, b.depth + (split ? 1 : 0),
                                       b.events + 1};
                      });
    }
    out.L = L;
    out.T = T_out;
    return out;
  }
};

}  // namespace optivol

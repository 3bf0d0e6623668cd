// Refraction on regular grids (survey §3.4; Rodgman & Chen 2001, Li &
// Mueller 2005): the emission–absorption integral (survey eq. 2) taken along
// bent paths. Two models of the refractive index:
//  - continuous: n(x) = n(f(x)) through an index transfer function
//    (light/refraction.h), grad n = n'(f) grad f with the frame's gradient
//    estimator. The path follows the ray equation d/ds(n dx/ds) = grad n,
//    stepped with the leapfrog scheme in sigma (ds = n dsigma), h = step / n,
//    so each step covers about `step` of arc length. Each step is a segment of
//    the scheme, the scalar sampled (trilinear) at its ends.
//  - snell: the isovalues are interfaces between regions of constant index
//    (n_0 below the first isovalue, ...). Paths are straight within a region;
//    at each crossing of the trilinear interpolant's isosurface (found
//    exactly, render/grid_iso.h) the path splits into the reflected and the
//    refracted one, weighted by the Fresnel reflectance R and 1 - R (all
//    reflected under total internal reflection). The first `depth` splits
//    follow both branches (Whitted); beyond, the likelier branch carries the
//    whole weight, which keeps the energy and approximates the later splits.
// A path leaving the volume sees the environment map's radiance in its
// direction, or the background B. The box faces are not interfaces: the
// index outside is taken to be the one at the face. A clip region (--crop,
// --clip-plane) narrows the medium to the box's part inside it, its faces
// not interfaces either (as the box's): a convex region, so a path that
// leaves it never comes back. The pixel's T is the
// weight of the paths that left the volume, so with a constant B the pixel is
// E + T B as without refraction; with n constant both models reduce to the
// straight-ray integral.
#pragma once

#include <cmath>
#include <cstdint>

#include "optivol/field/gradient.h"
#include "optivol/field/grid.h"
#include "optivol/light/environment.h"
#include "optivol/light/refraction.h"
#include "optivol/modes.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render/composite.h"
#include "optivol/render/emission_absorption.h"
#include "optivol/render/grid_iso.h"

namespace optivol {

// RefractionMode: optivol/modes.h (a RenderOptions mode).

constexpr int32_t kMaxRefractionDepth = 16;

template <class Scheme>
struct RefractionTracer {
  Scheme scheme{};  // (AnyScheme: the frame's)
  RefractionMode mode = RefractionMode::Continuous;
  GridView<float> grid;
  TransferFunctionView tf;
  GradientSource grad;
  float dt = 1;  // arc length per step (world units)
  float ert_threshold = 0;
  // continuous
  IndexMapView index;
  // snell: sorted isovalues, niso + 1 region indices, macrocells that hold an
  // isovalue.
  const float* iso = nullptr;
  int32_t niso = 0;
  const float* region_n = nullptr;
  MacrocellView mc;
  int32_t depth = 6;
  // snell: macrocells where the TF is zero, skipped by the straight pieces
  // (exact: they add nothing); none: every piece is sampled whole.
  MacrocellView mc_tf;
  // The sky: radiance of the paths that leave (off: the background).
  LatLongView sky;
  float sky_intensity = 1;
  // The rays' frame in voxels, the box and the clip region
  // (render/grid_iso.h): where the medium is.
  VoxelFrame frame;

  OPTIVOL_HD OPTIVOL_INLINE float scalar(Vec3 x) const { return grid.trilinear(frame.voxel(x)); }

  template <class Job>
  OPTIVOL_HD inline RayRadiance trace(const Job& job, const Ray& ray) const {
    const Rgb B = job.ea.background;
    return trace_with(ray, [&](Vec3, Vec3 d, float) { return sky.rgb ? sky(d) * sky_intensity : B; });
  }

  // The path integral of `ray` through the medium; leave(x, d, w) is the
  // radiance of a path leaving at x in direction d with weight w (tests
  // record them).
  template <class Leave>
  OPTIVOL_HD inline RayRadiance trace_with(const Ray& ray, Leave&& leave) const {
    float t_in, t_out;
    Vec3 u0, du;
    if (!frame.meets(ray, u0, du, t_in, t_out)) {
      RayRadiance out;
      out.L = leave(ray.o, ray.d, 1.0f);  // misses the volume
      return out;
    }
    return mode == RefractionMode::Snell ? trace_snell(ray, t_in, leave) : trace_continuous(ray, t_in, leave);
  }

  template <class Leave>
  OPTIVOL_HD inline RayRadiance trace_continuous(const Ray& ray, float t_in, Leave& leave) const {
    RayRadiance out;
    auto field = [&](Vec3 x, float& n, Vec3& gn) {
      const Vec3 u = frame.voxel(x);
      float dn;
      n = index.eval(grid.trilinear(u), dn);
      gn = dn != 0.0f ? frame.normal(grad.at(u)) * dn : Vec3();
    };
    Vec3 x = ray.o + ray.d * t_in;
    float f0 = scalar(x);
    Optical o0 = tf(f0);
    Vec3 v = ray.d * index(f0);
    Accum acc;
    // A guard against paths trapped in a waveguide: many times the straight
    // path's steps.
    const float max_steps = 16.0f * (frame.diagonal / dt) + 64.0f;
    bool left = false;
    for (float k = 0; k < max_steps; k += 1.0f) {
      const float n = length(v);
      Vec3 x1 = x, v1 = v;
      ray_equation_step(x1, v1, dt / n, field);
      const Vec3 chord = x1 - x;
      float ds = length(chord);
      if (!(ds > 0.0f)) break;
      const Vec3 dir = chord / ds;
      // Leaving the box within this step: cut the chord at the face, and
      // take v there by linear interpolation along the step (second order,
      // as the step; v1 itself belongs to the uncut end).
      float a, b;
      Vec3 us, dus;
      if (!frame.meets(Ray{x, dir}, us, dus, a, b) || b < ds) {
        const float cut = b > 0.0f ? b : 0.0f;
        v1 = v + (v1 - v) * (cut / ds);
        ds = cut;
        x1 = x + dir * ds;
        left = true;
      }
      const float f1 = scalar(x1);
      const Optical o1 = tf(f1);
      composite_behind(acc, scheme.integrate(Segment{ds, f0, f1, o0, o1}));
      ++out.samples;
      x = x1;
      v = v1;
      f0 = f1;
      o0 = o1;
      if (left || acc.T < ert_threshold) {
        left = true;
        break;
      }
    }
    out.L = acc.L;
    if (left) out.L += leave(x, normalize(v), acc.T) * acc.T;
    out.T = left ? acc.T : 0.0f;  // a trapped path sends nothing out
    return out;
  }

  template <class Leave>
  OPTIVOL_HD inline RayRadiance trace_snell(const Ray& ray, float t_in, Leave& leave) const {
    RayRadiance out;
    struct Branch {
      Vec3 o, d;
      float w;
      int32_t region, depth, events;
    };
    Branch stack[kMaxRefractionDepth + 2];
    int32_t sp = 0;
    const Vec3 x0 = ray.o + ray.d * t_in;
    const float f0 = scalar(x0);
    int32_t r0 = 0;
    while (r0 < niso && f0 >= iso[r0]) ++r0;
    stack[sp++] = {x0, ray.d, 1.0f, r0, 0, 0};
    const float eps = 1e-3f * frame.min_edge;  // a new piece starts past the interface it leaves
    float T_out = 0;
    Rgb L;
    while (sp > 0) {
      const Branch b = stack[--sp];
      float a, e;
      Vec3 u0, du;
      if (!frame.meets(Ray{b.o, b.d}, u0, du, a, e)) {
        L += leave(b.o, b.d, b.w) * b.w;
        T_out += b.w;
        continue;
      }
      // The first interface along the piece.
      double t_hit = -1;
      int32_t q_hit = -1;
      const float start = b.events > 0 ? (a > eps ? a : eps) : a;
      if (start < e)
        iso_crossings(grid, mc, iso, niso, u0, du, start, e, [&](double t, int32_t q, const int*) {
          t_hit = t;
          q_hit = q;
          return false;
        });
      const float t_end = q_hit >= 0 ? float(t_hit) : e;
      // Emission–absorption along the straight piece: over each run of
      // macrocells where the TF is not zero (all of it without a mask), in
      // equal steps of at most dt. Elsewhere tau = C = 0 exactly.
      float w = b.w;
      bool dropped = false;
      auto integrate = [&](float ra, float rb) {
        const float len = rb - ra;
        const int32_t nseg = len > 0.0f ? int32_t(std::ceil(len / dt)) : 0;
        if (nseg == 0) return true;
        const float ds = len / float(nseg);
        float fa = scalar(b.o + b.d * ra);
        Optical oa = tf(fa);
        for (int32_t s = 1; s <= nseg; ++s) {
          const float fb = scalar(b.o + b.d * (ra + ds * float(s)));
          const Optical ob = tf(fb);
          const SegmentResult r = scheme.integrate(Segment{ds, fa, fb, oa, ob});
          L += r.E * w;
          w *= r.T;
          ++out.samples;
          fa = fb;
          oa = ob;
          if (w < ert_threshold) {
            dropped = true;
            return false;
          }
        }
        return true;
      };
      if (t_end > a) {
        if (mc_tf.empty)
          walk_macrocells<true>(mc_tf, u0, du, a, t_end, integrate);
        else
          integrate(a, t_end);
      }
      if (dropped) continue;
      if (q_hit < 0) {
        const Vec3 x = b.o + b.d * e;
        L += leave(x, b.d, w) * w;
        T_out += w;
        continue;
      }
      // The interface: normal from the gradient, facing the incoming path.
      const Vec3 x = b.o + b.d * float(t_hit);
      const int32_t r_to = b.region <= q_hit ? q_hit + 1 : q_hit;
      if (b.events >= 4 * kMaxRefractionDepth) continue;  // a trapped path (total reflection) sends nothing out
      interface_split(b.d, frame.normal(grad.at(frame.voxel(x))), region_n[b.region], region_n[r_to], w,
                      b.depth < depth, [&](Vec3 dir, float wt, bool crossed, bool split) {
                        stack[sp++] = {x, dir, wt, crossed ? r_to : b.region, b.depth + (split ? 1 : 0), b.events + 1};
                      });
    }
    out.L = L;
    out.T = T_out;
    return out;
  }
};

}  // namespace optivol

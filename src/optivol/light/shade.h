// The shaded source term (survey §3): C = tau c becomes
//   C (glow + sum_i E_i pi f_r(n, l_i, v) max(0, n . l_i)),
// the glow keeping a fraction of the unlit emission (c_g) and each light
// adding the light the sample's particles reflect (c_r), with the TF colour c
// as their albedo. n is the normalized gradient, turned toward the eye
// (two-sided: a volume's isosurfaces are seen from both sides). Where the
// gradient vanishes there is no surface to reflect from and only the glow
// remains.
#pragma once

#include <vector>

#include "optivol/field/gradient.h"
#include "optivol/integrate/tracking.h"
#include "optivol/light/environment.h"
#include "optivol/light/lights.h"
#include "optivol/medium/grid_medium.h"
#include "optivol/modes.h"
#include "optivol/optics/brdf.h"
#include "optivol/optics/brdf_table.h"
#include "optivol/optics/optical.h"
#include "optivol/optics/phase.h"
#include "optivol/optics/transfer_function_2d.h"

namespace optivol {

struct ShadingSetup {
  ShadingModel model = ShadingModel::None;
  BrdfParams brdf;
  LightSet lights;
  float glow = 0.15f;
  // A phase function instead of a surface model (survey §3.3): no normal;
  // each light adds E 4 pi p(cos theta), theta between its travel direction
  // and the direction to the eye, so an isotropic medium reflects E.
  bool use_phase = false;
  PhaseFunction phase = PhaseFunction::Isotropic;
  float g = 0.0f;
  // ShadingModel::BrdfTable: the tabulated BRDF, and the BTDF for light from
  // behind the surface (data null: none).
  BrdfTableView table, btdf;
  // Silhouette enhancement of opacity (k_ss, 0: off) and its exponent k_se.
  float silhouette = 0.0f, silhouette_exponent = 4.0f;
  // Environment-map lighting (light/environment.h), prefiltered; off when
  // its maps are null.
  EnvironmentView env;
  // --shadows (survey §4.2): each light's term attenuated by the medium's
  // transmittance from the sample to the light, through the visibility
  // callable the caller passes to reflected() and gooch_terms().
  bool shadows = false;
};

// Unshadowed light: every light reaches every sample (survey §3).
struct NoShadow {
  OPTIVOL_HD OPTIVOL_INLINE Rgb operator()(const Light&, Vec3, Vec3) const { return Rgb(1.0f); }
};

// Stewart's vicinity shading (2003; survey §3.4): at each grid point the
// fraction of the 26 lattice directions along which no sample within
// `radius` steps is denser than the point itself (its neighbourhood does not
// occlude it from a uniform diffuse sky). Crevices and pits, surrounded by
// denser material, darken; flat surfaces keep 17/26, exposed ridges more.
template <class T>
float vicinity_at(const GridView<T>& g, int i, int j, int k, int radius) {
  const float v = g.at(i, j, k);
  int open = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy && !dz) continue;
        bool hit = false;
        for (int m = 1; m <= radius && !hit; ++m) {
          const int a = i + m * dx, b = j + m * dy, c = k + m * dz;
          if (a < 0 || b < 0 || c < 0 || a >= g.nx || b >= g.ny || c >= g.nz) break;
          hit = g.at(a, b, c) > v;
        }
        open += hit ? 0 : 1;
      }
  return float(open) / 26.0f;
}

// Gooch et al.'s tone shading (1998), non-photorealistic (survey §3.4): the
// colour runs from cool to warm with t = (1 + n . l) / 2 instead of darkening,
//   C' = glow C + sum_i E_i (t (tau y + beta C) + (1 - t) (tau b + alpha C)),
// y = (0.4, 0.4, 0) yellow, b = (0, 0, 0.4) blue, alpha = 0.2, beta = 0.6
// (their constants), C = tau c the unlit source term. A sample without a
// gradient keeps its glow. C' is linear in (tau, C): C' = A C + B tau, and
// gooch_terms gives A and B (meshes integrate each term over a segment).
// vis(light, p, l) is the light's transmittance from p toward l (NoShadow: 1).
template <class Vis = NoShadow>
OPTIVOL_HD inline void gooch_terms(const ShadingSetup& s, Vec3 grad, Vec3 p, Vec3 view, Rgb& A, Rgb& B,
                                   const Vis& vis = {}) {
  A = Rgb(s.glow);
  B = Rgb(0.0f);
  const float gl = length(grad);
  if (!(gl > 0.0f)) return;
  Vec3 n = grad / (-gl);
  if (dot(n, view) < 0.0f) n = -n;
  auto light = [&](const Light& li, float scale) {
    const Vec3 l = li.to_light(p, view);
    const float t = 0.5f * (1.0f + dot(n, l));
    const Rgb E = li.intensity * vis(li, p, l);
    A += E * ((0.6f * t + 0.2f * (1.0f - t)) * scale);
    B += E * (Rgb(0.4f, 0.4f, 0.0f) * t + Rgb(0.0f, 0.0f, 0.4f) * (1.0f - t)) * scale;
  };
  for (int32_t i = 0; i < s.lights.n; ++i) light(s.lights.light[i], 1.0f);
  // An environment map as its median-cut lights.
  for (int32_t i = 0; i < s.env.nlights; ++i) light(s.env.lights[i], s.env.intensity);
}

template <class Vis = NoShadow>
OPTIVOL_HD inline Rgb gooch(const ShadingSetup& s, Vec3 grad, Vec3 p, Vec3 view, const Optical& o,
                            const Vis& vis = {}) {
  Rgb A, B;
  gooch_terms(s, grad, p, view, A, B, vis);
  return A * o.C + B * o.tau;
}

// Silhouette enhancement (Ebert & Rheingans 2000): tau and C times
// 1 + k_ss (1 - |n . v|)^k_se, more opacity where the surface is seen edge-on
// (1 when off or without a gradient); gl = |grad|.
OPTIVOL_HD inline float silhouette_factor(const ShadingSetup& s, Vec3 grad, float gl, Vec3 view) {
  if (!(s.silhouette > 0.0f && gl > 0.0f)) return 1.0f;
  const float c = 1.0f - std::fabs(dot(grad, view)) / gl;
  return 1.0f + s.silhouette * std::pow(c > 0.0f ? c : 0.0f, s.silhouette_exponent);
}

// The light a sample's particles reflect toward the eye; vis as in gooch_terms.
template <class Vis = NoShadow>
OPTIVOL_HD inline Rgb reflected(const ShadingSetup& s, Vec3 grad, Vec3 p, Vec3 view, const Vis& vis = {}) {
  Rgb L(s.glow);
  constexpr float pi = 3.14159265358979f;
  // With --shadows the environment lights every model as its median-cut
  // lights, each shadowed like any light: a prefiltered lobe cannot be.
  // Light k stands for its region's radiance, int L dw = pi I_k (its
  // intensity I_k is set for surfaces: light/environment.h).
  const bool env_cut = s.env.on() && s.shadows;
  if (s.env.on() && s.use_phase && !env_cut) L += s.env.phase(view) * s.env.intensity;
  if (s.use_phase) {
    constexpr float four_pi = 12.5663706f;
    auto light = [&](const Light& li, float scale) {
      const Vec3 l = li.to_light(p, view);
      L += li.intensity * vis(li, p, l) * (scale * phase(s.phase, s.g, -dot(l, view)));
    };
    for (int32_t i = 0; i < s.lights.n; ++i) light(s.lights.light[i], four_pi);
    // int L p dw over the map: sum_k pi I_k p (the prefiltered P(v) of the map).
    if (env_cut)
      for (int32_t i = 0; i < s.env.nlights; ++i) light(s.env.lights[i], pi * s.env.intensity);
    return L;
  }
  const float gl = length(grad);
  if (!(gl > 0.0f)) return L;
  Vec3 n = grad / (-gl);  // toward decreasing values: out of a dense object
  if (dot(n, view) < 0.0f) n = -n;
  if (s.env.on() && s.model != ShadingModel::BrdfTable && !env_cut) {
    // Prefiltered diffuse about n, and the specular lobe about the mirror
    // direction of the eye (Lambert: diffuse only).
    Rgb e = s.env.diffuse(n) * s.brdf.kd;
    if (s.model != ShadingModel::Lambert) e += s.env.specular(n * (2.0f * dot(n, view)) - view) * s.brdf.ks;
    L += e * s.env.intensity;
  }
  if (s.model == ShadingModel::BrdfTable) {
    const Vec3 vl = to_local(n, view);
    auto light = [&](const Light& li, float scale) {
      const Vec3 l = li.to_light(p, view);
      const float c = dot(n, l);
      if (c > 0.0f) {
        L += li.intensity * vis(li, p, l) * s.table.lookup(to_local(n, l), vl) * (pi * c * scale);
      } else if (c < 0.0f && s.btdf.data) {
        // From behind: the BTDF, its incident direction mirrored to the front.
        const Vec3 m = to_local(n, l);
        L += li.intensity * vis(li, p, l) * s.btdf.lookup(Vec3(m.x, m.y, -m.z), vl) * (pi * -c * scale);
      }
    };
    for (int32_t i = 0; i < s.lights.n; ++i) light(s.lights.light[i], 1.0f);
    // An environment map as its median-cut lights (no prefiltered lobe fits a table).
    for (int32_t i = 0; i < s.env.nlights; ++i) light(s.env.lights[i], s.env.intensity);
    return L;
  }
  auto light = [&](const Light& li, float scale) {
    const Vec3 l = li.to_light(p, view);
    const float c = dot(n, l);
    if (c > 0.0f) L += li.intensity * vis(li, p, l) * (pi * brdf(s.model, s.brdf, n, l, view) * c * scale);
  };
  for (int32_t i = 0; i < s.lights.n; ++i) light(s.lights.light[i], 1.0f);
  if (env_cut)
    for (int32_t i = 0; i < s.env.nlights; ++i) light(s.env.lights[i], s.env.intensity);
  return L;
}

// Surface presence (survey §3.1; Levoy 1988): how much a sample looks like a
// surface, p in [0, 1], from the value f and the gradient magnitude |g|:
//  - iso (isovalue contour surfaces): p = 1 - |f_v - f| / (r |g|) where that
//    is positive, 0 elsewhere (p = 1 at f = f_v when g = 0): a shell of
//    world thickness about 2r around the isosurface f = f_v;
//  - boundary (region boundary surfaces): p = min(1, |g| / g_ref), Levoy's
//    opacity scaled by the gradient magnitude, normalized by g_ref.
// Shading applies in proportion to p: C becomes C ((1 - p) + p L), so
// surface-less regions keep their unlit emission; with `opacity` p also
// scales tau and C (Levoy's classification itself).
// PresenceKind: optivol/modes.h (a RenderOptions mode).

// Kraus' contour test (survey §3.1): whether a ray segment crosses the contour
// f = f_v depends only on its two end values, so an n x n table over value
// bins answers it with one lookup: T[i][j] = 1 when f_v lies within the
// values bins i and j span (conservative: a crossing is never missed; within
// one bin width of f_v it may report one that is not there). As presence,
// the segment is the sample's step: the values half a step before and after
// it along the ray.
struct ContourTable {
  const uint8_t* t = nullptr;
  int32_t n = 0;
  float lo = 0, inv_w = 0;
  OPTIVOL_HD OPTIVOL_INLINE int32_t bin(float f) const {
    const float x = (f - lo) * inv_w;
    const int32_t i = x > 0.0f ? int32_t(x) : 0;
    return i < n - 1 ? i : n - 1;
  }
  OPTIVOL_HD OPTIVOL_INLINE float operator()(float a, float b) const { return float(t[bin(a) * n + bin(b)]); }
};
// The table of isovalue f_v over [lo, hi] in n bins.
inline std::vector<uint8_t> contour_table(float f_v, float lo, float hi, int32_t n) {
  std::vector<uint8_t> t(size_t(n) * size_t(n));
  const double w = (double(hi) - lo) / n;
  for (int32_t i = 0; i < n; ++i)
    for (int32_t j = 0; j < n; ++j) {
      const double a = lo + w * (i < j ? i : j), b = lo + w * ((i < j ? j : i) + 1);
      t[size_t(i) * size_t(n) + size_t(j)] = f_v >= a && f_v <= b ? 1 : 0;
    }
  return t;
}
// Kraus' table over the data range [lo, hi] (a flat range widened to one
// unit) in 256 bins, filled into `storage`, and its view.
inline ContourTable make_contour_table(std::vector<uint8_t>& storage, float f_v, float lo, float hi) {
  storage = contour_table(f_v, lo, hi > lo ? hi : lo + 1, 256);
  return {storage.data(), 256, lo, 256.0f / (hi > lo ? hi - lo : 1.0f)};
}
struct Presence {
  PresenceKind kind = PresenceKind::None;
  float value = 0, width = 1, g_ref = 1;
  bool opacity = false;
  ContourTable contour;  // kind Contour
  OPTIVOL_HD OPTIVOL_INLINE float operator()(float f, float gl) const {
    if (kind == PresenceKind::Iso) {
      const float d = std::fabs(value - f);
      if (!(gl > 0.0f)) return d == 0.0f ? 1.0f : 0.0f;
      const float p = 1.0f - d / (width * gl);
      return p > 0.0f ? p : 0.0f;
    }
    if (kind == PresenceKind::Boundary) {
      const float p = gl / g_ref;
      return p < 1.0f ? p : 1.0f;
    }
    return 1.0f;
  }
};

// Everything after a sample's base classification that reads the gradient,
// shared by grids and meshes: a 2D transfer function in (value, |gradient|)
// replacing the base TF, surface presence, silhouettes and the shaded source
// term. The field-specific reads come from a probe, called only when needed:
//   gradient()          the world-unit gradient at the sample;
//   position()          the sample's world point;
//   contour()           Kraus' presence from the values half a step before
//                       and after the sample along the ray;
//   vicinity()          Stewart's unoccluded fraction at the sample;
//   across(g, gl, d, fa, fb)  the values at +-d along the gradient.
struct SurfaceTerms {
  ShadingSetup shading;
  bool lit = true;  // shading.model != None
  bool use_tf2d = false;
  TransferFunction2DView tf2d;
  Presence presence;
  // Lum & Ma's lighting transfer function (gradient-aligned sampling): the
  // values at +-distance along the gradient pick diffuse and specular
  // weights w from the (f_low, f_high) plane; outside every primitive (and
  // where the gradient vanishes) w = 1:
  //   w = sum_i w_i (d_i, s_i) + (1 - min(1, sum_i w_i)), kd' = w_d kd, ks' = w_s ks.
  bool use_ltf = false;
  TransferFunction2DView ltf;
  float ltf_distance = 1;

  // o: the base TF's optical properties at value f; view: unit, toward the
  // eye.
  template <class Probe>
  OPTIVOL_HD OPTIVOL_INLINE void apply(float f, Optical& o, Vec3 view, const Probe& probe) const {
    const bool scales_tau = presence.opacity || shading.silhouette > 0.0f;
    const bool need_grad = use_tf2d || presence.kind != PresenceKind::None || shading.silhouette > 0.0f ||
                           (lit && !shading.use_phase && shading.model != ShadingModel::Vicinity);
    Vec3 g;
    if (use_tf2d) {
      g = probe.gradient();
      o = tf2d(f, length(g));
    }
    const bool dark = o.C.x == 0.0f && o.C.y == 0.0f && o.C.z == 0.0f;
    if (dark && (!scales_tau || o.tau == 0.0f)) return;
    if (need_grad && !use_tf2d) g = probe.gradient();
    const float gl = length(g);
    const float p = presence.kind == PresenceKind::Contour ? probe.contour() : presence(f, gl);
    float k = presence.opacity ? p : 1.0f;
    k *= silhouette_factor(shading, g, gl, view);
    if (scales_tau) {
      o.tau *= k;
      o.C = o.C * k;
    }
    if (!lit || dark) return;
    if (shading.model == ShadingModel::Vicinity) {
      // Stewart's vicinity shading: uniform diffuse light of intensity 1
      // reaching the sample from its unoccluded directions.
      const float L = shading.glow + shading.brdf.kd * probe.vicinity();
      o.C = o.C * ((1.0f - p) + L * p);
      return;
    }
    const Vec3 x = probe.position();
    if (shading.shadows) {
      shade_shadowed(o, g, gl, p, x, view, probe);
      return;
    }
    shade(o, g, gl, p, x, view, probe, NoShadow{});
  }

 private:
  // survey §4.2: each light's term times the medium's transmittance to it.
  // Out of line, so that the unshadowed loop keeps the code it had without
  // shadows (inlining both copies measured about 2 % slower on ch2, hg).
  template <class Probe>
  OPTIVOL_HD OPTIVOL_NOINLINE void shade_shadowed(Optical& o, Vec3 g, float gl, float p, Vec3 x, Vec3 view,
                                                  const Probe& probe) const {
    const auto vis = [&](const Light& li, Vec3 px, Vec3 l) { return probe.transmittance(li, px, l); };
    shade(o, g, gl, p, x, view, probe, vis);
  }

  template <class Probe, class Vis>
  OPTIVOL_HD OPTIVOL_INLINE void shade(Optical& o, Vec3 g, float gl, float p, Vec3 x, Vec3 view, const Probe& probe,
                                       const Vis& vis) const {
    if (shading.model == ShadingModel::Gooch) {
      o.C = o.C * (1.0f - p) + gooch(shading, g, x, view, o, vis) * p;
      return;
    }
    if (use_ltf && gl > 0.0f) {
      float fa, fb;
      probe.across(g, gl, ltf_distance, fa, fb);
      const Optical w = ltf(fa < fb ? fa : fb, fa < fb ? fb : fa);
      const float rest = 1.0f - (w.tau < 1.0f ? w.tau : 1.0f);
      ShadingSetup s = shading;
      s.brdf.kd *= w.C.x + rest;
      s.brdf.ks *= w.C.y + rest;
      const Rgb L = reflected(s, g, x, view, vis);
      o.C = o.C * (Rgb(1.0f - p) + L * p);
      return;
    }
    const Rgb L = reflected(shading, g, x, view, vis);
    o.C = o.C * (Rgb(1.0f - p) + L * p);
  }
};

// --shadows on grids: the grid medium of the shaded samples and TF (its
// macrocell majorants skip empty space), marched at dt (world) toward each
// light; and, with --shadow-volume, directional lights' transmittance at the
// grid points (light/light_volume.h), matched to a light by its travel
// direction (the others march). Held by the renderer for the frame; the
// classifier keeps a pointer, so the per-ray copy in bind() stays small.
template <Interpolation I>
struct GridShadows {
  GridMedium<float, I> medium;
  float dt = 0;
  int32_t nvolumes = 0;
  Vec3 volume_dir[kMaxLights];
  const float* volume[kMaxLights] = {};
};

// A classifier (optics/classify.h) for everything that needs the gradient:
// the base classifier's sample followed by SurfaceTerms, probing the grid.
// Bound to a ray's eye direction per ray (trace_grid_ray calls bind).
template <class Base>
struct ShadedClassifier {
  Base base;
  GradientSource grad;
  SurfaceTerms terms;
  Vec3 origin, spacing;                                       // voxel -> world
  Vec3 view{0, 0, 1};                                         // unit, toward the eye
  const GridShadows<Base::interpolation>* shadows = nullptr;  // --shadows
  // ShadingModel::Vicinity: the unoccluded fraction at the grid points.
  GridView<float> vicinity;
  // Presence contour: half the marching step (world units), and that half
  // step along this ray in voxel units (set by bind).
  float half_dt = 0;
  Vec3 half_step;

  OPTIVOL_HD OPTIVOL_INLINE ShadedClassifier bind(const Ray& r) const {
    ShadedClassifier c = *this;
    c.view = -r.d;
    c.half_step = r.d * half_dt * grad.grid.inv_spacing;
    return c;
  }
  // Voxel coordinates clamped into the grid (for the extra samples).
  OPTIVOL_HD OPTIVOL_INLINE Vec3 inside(Vec3 q) const {
    const GridView<float>& gg = grad.grid;
    auto c = [](float a, int n) { return a < 0.0f ? 0.0f : (a > float(n - 1) ? float(n - 1) : a); };
    return Vec3(c(q.x, gg.nx), c(q.y, gg.ny), c(q.z, gg.nz));
  }
  OPTIVOL_HD OPTIVOL_INLINE float value(Vec3 u) const {
    float f;
    Optical unused;
    base.eval(inside(u), f, unused);
    return f;
  }
  struct Probe {
    const ShadedClassifier& c;
    Vec3 u;  // voxel coordinates
    OPTIVOL_HD OPTIVOL_INLINE Vec3 gradient() const { return c.grad.at(u); }
    OPTIVOL_HD OPTIVOL_INLINE Vec3 position() const { return c.origin + u * c.spacing; }
    OPTIVOL_HD OPTIVOL_INLINE float contour() const {
      return c.terms.presence.contour(c.value(u - c.half_step), c.value(u + c.half_step));
    }
    OPTIVOL_HD OPTIVOL_INLINE float vicinity() const { return c.vicinity.trilinear(u); }
    // The medium's transmittance from world point p toward light li (unit l).
    OPTIVOL_HD OPTIVOL_INLINE Rgb transmittance(const Light& li, Vec3 p, Vec3 l) const {
      const auto& sh = *c.shadows;
      if (li.kind == LightKind::Directional)
        for (int32_t i = 0; i < sh.nvolumes; ++i)
          if (sh.volume_dir[i] == li.v) {
            GridView<float> t = c.grad.grid;
            t.data = sh.volume[i];
            return Rgb(t.trilinear(c.inside(u)));
          }
      return to_rgb(march_transmittance(sh.medium, Ray{p, l}, li.distance(p), {}, sh.dt));
    }
    OPTIVOL_HD OPTIVOL_INLINE void across(Vec3 g, float gl, float d, float& fa, float& fb) const {
      const Vec3 step = g * (d / gl) * c.grad.grid.inv_spacing;  // voxel units
      fa = c.value(u + step);
      fb = c.value(u - step);
    }
  };
  OPTIVOL_HD OPTIVOL_INLINE void eval(Vec3 u, float& f, Optical& o) const {
    base.eval(u, f, o);
    terms.apply(f, o, view, Probe{*this, u});
  }
};

}  // namespace optivol

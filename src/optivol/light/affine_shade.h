// Local illumination where a grid is placed by any affine A (survey §3):
// the emission estimators' classifier over a base classifier that
// reconstructs in index space (a dense grid's PostClassifier, a sparse
// grid's VdbClassifier: medium/vdb_medium.h), with the surface models of
// light/shade.h (SurfaceTerms::apply, as ShadedClassifier applies them on
// axis-aligned and rotated grids). The normal is the gradient of the
// reconstruction by central differences one voxel apart, (s(u + e_a) -
// s(u - e_a)) / 2 per index axis a, which for the trilinear reconstruction
// is the trilinear interpolation of the voxels' central differences (each
// axis' lerp weights do not change under a shift by one voxel): the
// on-the-fly central gradient, away from the domain's faces (where a dense
// grid's samples clamp and a sparse grid reads its background). It maps to
// world units by A^-T (a gradient is a covector), so sheared placements
// shade as rotated ones do. Shadows (--shadows) march the medium toward
// each light (integrate/tracking.h).
#pragma once

#include "optivol/integrate/tracking.h"
#include "optivol/light/shade.h"

namespace optivol {

template <class Base, class ShadowMedium>
struct AffineShadedClassifier {
  static constexpr Interpolation interpolation = Base::interpolation;
  Base base;
  SurfaceTerms terms;
  Affine3 to_world;                      // index -> world
  Affine3 normal_map;                    // its linear part's inverse transpose (t unused)
  Affine3 dir_to_index;                  // world directions -> index (A^-1)
  Vec3 view{0, 0, 1};                    // unit, toward the eye
  const ShadowMedium* shadow = nullptr;  // --shadows: the medium marched toward the lights
  float shadow_dt = 0;

  OPTIVOL_HD AffineShadedClassifier bind(const Ray& r) const {
    AffineShadedClassifier c = *this;  // (a sparse sampler's cache becomes the ray's)
    c.view = -r.d;
    return c;
  }
  OPTIVOL_HD OPTIVOL_INLINE float value(Vec3 u) const { return base.grid.template sample<interpolation>(u); }

  struct Probe {
    const AffineShadedClassifier& c;
    Vec3 u;  // index coordinates
    OPTIVOL_HD OPTIVOL_INLINE Vec3 gradient() const {
      const Vec3 g(c.value(u + Vec3(1, 0, 0)) - c.value(u - Vec3(1, 0, 0)),
                   c.value(u + Vec3(0, 1, 0)) - c.value(u - Vec3(0, 1, 0)),
                   c.value(u + Vec3(0, 0, 1)) - c.value(u - Vec3(0, 0, 1)));
      return c.normal_map.linear(g * 0.5f);
    }
    OPTIVOL_HD OPTIVOL_INLINE Vec3 position() const { return c.to_world(u); }
    // Surface presence by contour tables and vicinity shading are refused
    // where this classifier renders (sheared and sparse grids): they need
    // tables over the whole volume.
    OPTIVOL_HD OPTIVOL_INLINE float contour() const { return 1.0f; }
    OPTIVOL_HD OPTIVOL_INLINE float vicinity() const { return 1.0f; }
    OPTIVOL_HD OPTIVOL_INLINE Rgb transmittance(const Light& li, Vec3 p, Vec3 l) const {
      return to_rgb(march_transmittance(*c.shadow, Ray{p, l}, li.distance(p), {}, c.shadow_dt));
    }
    // The values at +-d (world units) along the gradient g (|g| = gl).
    OPTIVOL_HD OPTIVOL_INLINE void across(Vec3 g, float gl, float d, float& fa, float& fb) const {
      const Vec3 step = c.dir_to_index.linear(g * (d / gl));
      fa = c.value(u + step);
      fb = c.value(u - step);
    }
  };
  OPTIVOL_HD OPTIVOL_INLINE void eval(Vec3 u, float& f, Optical& o) const {
    base.eval(u, f, o);
    terms.apply(f, o, view, Probe{*this, u});
  }
};

// The classifier for a grid placed by `a` (index to world; `inv` its
// inverse), lit by `shading`.
template <class ShadowMedium, class Base>
AffineShadedClassifier<Base, ShadowMedium> affine_shaded(const Base& base, const ShadingSetup& shading,
                                                         const Affine3& a, const Affine3& inv) {
  AffineShadedClassifier<Base, ShadowMedium> cls{base, SurfaceTerms{shading}, a, inv.linear_transpose(), inv};
  cls.terms.lit = shading.model != ShadingModel::None;
  return cls;
}

}  // namespace optivol

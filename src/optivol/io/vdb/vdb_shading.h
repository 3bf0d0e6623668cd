// Local illumination on a sparse grid (survey §3): the emission estimators'
// classifier over the tree with the surface models of light/shade.h
// (SurfaceTerms::apply, as ShadedClassifier applies them on dense grids).
// The normal is the gradient of the reconstruction by central differences
// one voxel apart, (s(u + e_a) - s(u - e_a)) / 2 per index axis a, which for
// the trilinear reconstruction is the trilinear interpolation of the voxels'
// central differences (each axis' lerp weights do not change under a shift
// by one voxel): the dense grids' on-the-fly central gradient, away from the
// domain's faces, where the dense grid's differences turn one-sided and the
// tree reads its background. It maps to world units by A^-T (the index-to-
// world affine's inverse transpose: a gradient is a covector), so rotated,
// flipped and sheared placements shade alike. Shadows (--shadows) march the
// sparse medium toward each light (integrate/tracking.h).
#pragma once

#include "optivol/integrate/tracking.h"
#include "optivol/light/shade.h"
#include "optivol/medium/vdb_medium.h"

namespace optivol {

template <Interpolation I>
struct VdbShadedClassifier {
  static constexpr Interpolation interpolation = I;
  VdbClassifier<I> base;
  SurfaceTerms terms;
  Affine3 to_world;                      // index -> world
  Affine3 normal_map;                    // its linear part's inverse transpose (t unused)
  Affine3 dir_to_index;                  // world directions -> index (A^-1)
  Vec3 view{0, 0, 1};                    // unit, toward the eye
  const VdbMedium<I>* shadow = nullptr;  // --shadows: the medium marched toward the lights
  float shadow_dt = 0;

  OPTIVOL_HD VdbShadedClassifier bind(const Ray& r) const {
    VdbShadedClassifier c = *this;  // (its sampler's cache becomes the ray's)
    c.view = -r.d;
    return c;
  }
  OPTIVOL_HD OPTIVOL_INLINE float value(Vec3 u) const { return base.grid.template sample<I>(u); }

  struct Probe {
    const VdbShadedClassifier& c;
    Vec3 u;  // index coordinates
    OPTIVOL_HD OPTIVOL_INLINE Vec3 gradient() const {
      const Vec3 g(c.value(u + Vec3(1, 0, 0)) - c.value(u - Vec3(1, 0, 0)),
                   c.value(u + Vec3(0, 1, 0)) - c.value(u - Vec3(0, 1, 0)),
                   c.value(u + Vec3(0, 0, 1)) - c.value(u - Vec3(0, 0, 1)));
      return c.normal_map.linear(g * 0.5f);
    }
    OPTIVOL_HD OPTIVOL_INLINE Vec3 position() const { return c.to_world(u); }
    // Surface presence by contour tables and vicinity shading are refused
    // on sparse grids (io/vdb/vdb_renderer.cpp): they need tables over the
    // whole volume.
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

// The classifier for a volume placed by `a` (index to world; `inv` its
// inverse), lit by `shading`.
template <Interpolation I>
VdbShadedClassifier<I> shaded_classifier(const VdbClassifier<I>& post, const ShadingSetup& shading, const Affine3& a,
                                         const Affine3& inv) {
  Affine3 nt;  // A^-T
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) nt.m[3 * r + c] = inv.m[3 * c + r];
  VdbShadedClassifier<I> cls{post, SurfaceTerms{shading}, a, nt, inv};
  cls.terms.lit = shading.model != ShadingModel::None;
  return cls;
}

}  // namespace optivol

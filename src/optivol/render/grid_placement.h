// A grid placed by a rotation or a flip renders in its own frame. Its
// index-to-world affine is p = o + D diag(spacing) index (field/volume.h);
// when the direction matrix D is orthonormal, the rigid map
//   local(p) = o + D^T (p - o)
// takes the world onto a frame in which the grid is axis-aligned at origin o
// with its spacing: the frame in which the emission estimators' lattice
// march, macrocells, packet kernel, gradients, light volumes and refraction
// were written. A rigid map keeps lengths and angles (a flip too: reflections
// are orthogonal), so a ray's distances, its steps and optical depths, and
// every shading angle are those of the world; the frame is entered once per
// frame by mapping what the world gives the renderer: the camera (its
// position and frame vectors, hence every pixel's ray exactly as the world
// ray mapped), the lights (directions by D^T, point positions by local()),
// and the environment, whose lookups turn local directions back by D
// (LatLongView::turn). What the renderer returns (radiance, T, depth along
// the ray) is frame-independent. A non-orthonormal D (shear, a direction
// matrix that is not a rotation) has no such frame: those grids render on
// their lattice in index space (IndexLattice, render/lattice_ea.h).
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include "optivol/core/affine.h"
#include "optivol/field/volume.h"
#include "optivol/light/shade.h"
#include "optivol/render/camera.h"

namespace optivol {

// D^T D = I within `tol` per entry (float direction cosines from a file are
// orthonormal to ~1e-7; 1e-5 leaves room and keeps the rigid map's error on
// lengths at that level).
inline bool orthonormal(const std::array<float, 9>& D, double tol = 1e-5) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += double(D[size_t(3 * k + r)]) * double(D[size_t(3 * k + c)]);
      if (std::fabs(s - (r == c ? 1.0 : 0.0)) > tol) return false;
    }
  return true;
}

struct GridPlacement {
  Affine3 to_local;   // world -> the grid's frame: o + D^T (p - o)
  float to_world[9];  // D: local directions -> world directions
  Vec3 origin;        // o

  explicit GridPlacement(const GridGeometry& g) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        to_world[3 * r + c] = g.direction[size_t(3 * r + c)];
        to_local.m[3 * r + c] = g.direction[size_t(3 * c + r)];
      }
    to_local.t = g.origin - to_local.linear(g.origin);
    origin = g.origin;
  }
  Vec3 direction(Vec3 d) const { return to_local.linear(d); }
  // The inverse map, local -> world: o + D (y - o).
  Affine3 local_to_world() const {
    Affine3 a;
    for (int k = 0; k < 9; ++k) a.m[k] = to_world[k];
    a.t = origin - a.linear(origin);
    return a;
  }
  Vec3 point(Vec3 p) const { return to_local(p); }

  // Every pixel's ray mapped: position as a point, the frame as directions.
  CameraView camera(CameraView c) const {
    c.position = point(c.position);
    c.forward = direction(c.forward);
    c.right = direction(c.right);
    c.up = direction(c.up);
    return c;
  }
  Light light(Light l) const {
    if (l.kind == LightKind::Directional) l.v = direction(l.v);
    if (l.kind == LightKind::Point) l.v = point(l.v);
    return l;  // a headlight follows the (mapped) view
  }
  LatLongView map(LatLongView m) const {
    m.turned = true;
    for (int k = 0; k < 9; ++k) m.turn[k] = to_world[k];
    return m;
  }
  // The shading's lights and environment in the grid's frame; the
  // environment's median-cut lights are copied, turned, into `env_lights`
  // (which must outlive the frame).
  void enter(ShadingSetup& s, std::vector<Light>& env_lights) const {
    for (int32_t i = 0; i < s.lights.n; ++i) s.lights.light[i] = light(s.lights.light[i]);
    EnvironmentView& e = s.env;
    if (e.diffuse.rgb) e.diffuse = map(e.diffuse);
    if (e.specular.rgb) e.specular = map(e.specular);
    if (e.phase.rgb) e.phase = map(e.phase);
    if (e.radiance.rgb) e.radiance = map(e.radiance);
    env_lights.assign(e.lights, e.lights + e.nlights);
    for (Light& l : env_lights) l = light(l);
    e.lights = env_lights.data();
  }
};

}  // namespace optivol

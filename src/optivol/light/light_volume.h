// A light volume (survey §4.2; Behrens & Ratering 1998, Kniss et al. 2003):
// the transmittance from every grid point toward a directional light, so that
// --shadows costs one trilinear lookup per sample and light instead of a march.
// It is propagated slice by slice along the grid axis the light direction is
// most aligned with, starting at the face the light enters through: grid point
// p's transmittance is that of q = p + l s, one slice nearer the light (s the
// world length to that slice), times exp(-(tau(p) + tau(q)) s / 2), T(q)
// interpolated bilinearly in q's slice (1 where q is outside the grid: no medium
// there). The trapezoid rule is second order along the ray; the bilinear
// interpolation of T blurs a shadow edge by about a voxel (first order there).
#pragma once

#include <vector>

#include "optivol/core/clip.h"
#include "optivol/core/vec.h"
#include "optivol/field/grid.h"
#include "optivol/optics/transfer_function.h"

namespace optivol {

// T toward the light at each grid point of g (x fastest), for the unit world
// direction `to_light` (opposite to the light's travel) and the TF's grey tau.
// g must be axis-aligned (origin and spacing place it). With a clip region
// (in g's coordinates; null: none) only each step's part inside it holds
// medium: exact where the cut falls on grid points (a step wholly inside or
// outside), first order in the step that crosses it.
std::vector<float> light_volume(const GridView<float>& g, const TransferFunctionView& tf, Vec3 to_light, int threads,
                                const ClipRegion* clip = nullptr);

}  // namespace optivol

// The compile-time choices of the grid-like renderers (dense, sheared and
// sparse grids: render/grid_renderer.cpp, render/grid_scattering.cpp,
// io/vdb/vdb_renderer.cpp): the segment scheme and the reconstruction as
// template arguments, and the scheme and the emission set-up from the
// options.
#pragma once

#include <string>
#include <type_traits>

#include "optivol/error.h"
#include "optivol/integrate/any_scheme.h"
#include "optivol/modes.h"
#include "optivol/render.h"
#include "optivol/render/emission_absorption.h"

namespace optivol {

// The grid scheme of `s` (auto: exact); an Error naming the key for a mesh scheme.
inline SchemeId grid_scheme(const Mode<SchemeChoice>& s) {
  switch (s) {
    case SchemeChoice::Auto:
    case SchemeChoice::Exact: return SchemeId::Exact;
    case SchemeChoice::Riemann: return SchemeId::Riemann;
    case SchemeChoice::Taylor: return SchemeId::Taylor;
    default: fail("scheme", std::string("'") + s.name() + "' is a mesh scheme; grids take riemann, exact or taylor");
  }
}

// The emission-absorption set-up of `o` for a grid whose smallest voxel edge
// is min_spacing and whose box diagonal is `diagonal` (world units): the
// step (o.step, else half the smallest edge; an Error naming the key past
// 1e7 steps per ray), empty-space skipping, early termination, the
// background and the order.
inline EmissionAbsorptionSetup decode_ea_setup(const RenderOptions& o, float min_spacing, float diagonal) {
  EmissionAbsorptionSetup ea;
  const float step = o.step > 0 ? o.step : 0.5f * min_spacing;
  if (diagonal / step > 1e7f)
    fail("step", "step " + std::to_string(step) + " is absurdly small for this volume (over 1e7 steps per ray)");
  ea.march.dt = step;
  ea.march.skip_empty = o.empty_space_skipping;
  ea.front_to_back = o.order == Order::FrontToBack;
  ea.ert_threshold = o.ert_threshold;
  ea.background = Rgb(o.background[0], o.background[1], o.background[2]);
  ea.scheme = grid_scheme(o.scheme);  // read per segment by the AnyScheme kernels
  return ea;
}

template <Interpolation I>
using InterpolationTag = std::integral_constant<Interpolation, I>;

// Trilinear and nearest (every dtype).
template <class Fn>
void with_interpolation(Interpolation i, Fn&& fn) {
  if (i == Interpolation::Trilinear)
    fn(InterpolationTag<Interpolation::Trilinear>{});
  else
    fn(InterpolationTag<Interpolation::Nearest>{});
}

}  // namespace optivol

// Decoding and checking of the render options the renderers share.
#pragma once

#include "optivol/core/clip.h"
#include "optivol/error.h"
#include "optivol/render.h"

namespace optivol {

class TransferFunction;

// Image size, early-termination threshold, step, background and threads:
// the checks every renderer makes; throws naming the option.
void check_common_options(const RenderOptions& o);

// The clip region of --crop and --clip-plane, in world coordinates (empty
// when neither is given); throws naming the option on a malformed box or
// plane. Every estimator on grids, meshes and sparse grids honours it.
ClipRegion decode_clip(const RenderOptions& o);
// Exact isosurfaces (o.isovalues not empty): at most 8 finite values, the
// opacity in [0, 1], the trilinear interpolant post-classified, colour from
// the 1D TF (not with a 2D TF or presence), shaded by the surface models
// (not vicinity shading or silhouettes); throws naming the option.
void check_isosurfaces(const RenderOptions& o);

}  // namespace optivol

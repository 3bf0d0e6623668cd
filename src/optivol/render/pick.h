// Decoding and checking of the render options the renderers share.
#pragma once

#include "optivol/error.h"
#include "optivol/render.h"

namespace optivol {

class TransferFunction;

// Image size, early-termination threshold, step, background and threads:
// the checks every renderer makes; throws naming the option.
void check_common_options(const RenderOptions& o);
// The emission estimator on meshes composites a grey tau: a TF with per-channel
// tau is refused (Error naming the TF), not silently reduced to its maximum.
void check_grey_extinction(const TransferFunction& tf);

}  // namespace optivol

// Decoding and checking of the render options the renderers share.
#pragma once

#include "optivol/error.h"
#include "optivol/render.h"

namespace optivol {

class TransferFunction;

// Image size, early-termination threshold, step, background and threads:
// the checks every renderer makes; throws naming the option.
void check_common_options(const RenderOptions& o);

}  // namespace optivol

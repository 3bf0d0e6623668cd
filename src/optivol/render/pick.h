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
// plane. The parts of a renderer that do not yet honour a clip region
// refuse it (check_clip_support).
ClipRegion decode_clip(const RenderOptions& o);
// With a clip region: an Error naming the first option given that ignores
// it (refraction, projected tetrahedra).
void check_clip_support(const RenderOptions& o, bool mesh);

}  // namespace optivol

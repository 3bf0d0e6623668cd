#include "optivol/render/pick.h"

#include <cmath>

#include "optivol/optics/transfer_function.h"

namespace optivol {

void check_common_options(const RenderOptions& o) {
  if (o.width < 1 || o.height < 1 || o.width > 65536 || o.height > 65536)
    fail("size", "image size must be between 1x1 and 65536x65536");
  if (!(o.ert_threshold >= 0 && o.ert_threshold < 1)) fail("ert_threshold", "must be in [0, 1)");
  if (!std::isfinite(o.step) || o.step < 0) fail("step", "step must be finite and >= 0");
  for (float c : o.background)
    if (!std::isfinite(c) || c < 0) fail("background", "background colour must be finite and >= 0");
  if (o.threads < 0) fail("threads", "threads must be >= 0");
}

}  // namespace optivol

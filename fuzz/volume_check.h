// A volume a fuzz target read: every sample touched (the value range), so
// that a payload shorter than its geometry shows as an ASan report.
#pragma once

#include <memory>

#include "optivol/field/volume.h"

namespace optivol::fuzz {
inline void touch(const std::shared_ptr<Volume>& v) {
  if (!v) return;
  volatile float sink = v->value_min() + v->value_max();
  (void)sink;
  (void)v->geometry().world_bounds();
}
}  // namespace optivol::fuzz

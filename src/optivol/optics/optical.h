// The optical properties at a point (survey §2.1): extinction coefficient tau
// per world unit and the premultiplied source term C = tau * c (eq. 3), where
// c is the particle colour of eq. 2. Keeping C rather than c lets a
// premultiplied transfer function emit where tau = 0.
#pragma once

#include "optivol/core/vec.h"

namespace optivol {

struct Optical {
  float tau = 0;
  Rgb C;
};

OPTIVOL_HD constexpr Optical lerp(const Optical& a, const Optical& b, float w) {
  return {a.tau + w * (b.tau - a.tau), a.C + (b.C - a.C) * w};
}

}  // namespace optivol

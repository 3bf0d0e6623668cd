// Compositing of (radiance, transmittance) pairs (survey §2.2). The operator
// (L1, T1) over (L2, T2) = (L1 + T1 L2, T1 T2) is associative, so the same code
// composites segments, tiles and bricks.
#pragma once

#include "optivol/integrate/segment.h"

namespace optivol {

struct Accum {
  Rgb L;
  float T = 1;
};

// Front to back: the new segment lies behind everything accumulated so far.
OPTIVOL_HD OPTIVOL_INLINE void composite_behind(Accum& a, const SegmentResult& s) {
  a.L += s.E * a.T;
  a.T *= s.T;
}

// Back to front: the new segment lies in front of everything accumulated.
OPTIVOL_HD OPTIVOL_INLINE void composite_in_front(Accum& a, const SegmentResult& s) {
  a.L = s.E + a.L * s.T;
  a.T *= s.T;
}

}  // namespace optivol

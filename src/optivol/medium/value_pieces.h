// The scalar along a ray as linear pieces, for the projections (MIP, MinIP,
// average: render/projection.h), written once for every medium that
// reconstructs a scalar (medium/grid_medium.h, medium/vdb_medium.h): the
// reconstruction's values at the entry t0, at the lattice t0 + (k + 1 -
// jitter) dt and at the exit t1, each consecutive pair a piece
// fn(ta, tb, fa, fb) -> bool (false stops); the first sample comes as a
// piece of its own, fn(t0, t0, f, f).
//
// With value ranges, regions(visit) calls visit(ta, tb, lo, hi) -> bool for
// the medium's cells along [t0, t1] in order, [lo, hi] bounding the
// reconstruction there; the samples of a cell for which skip(lo, hi) holds
// are not taken (a maximum projection skips cells whose largest value cannot
// raise the maximum so far): the piece then joins the samples on either
// side, whose extremes are what such a projection reads.
#pragma once

#include <cmath>
#include <cstdint>

#include "optivol/core/hd.h"

namespace optivol {

template <class Sample, class Fn>
struct ValuePieces {
  Sample& sample;  // sample(t) -> the reconstruction at t
  Fn& fn;
  float t0, t1, dt, u;
  bool have = false;
  float tp = 0, fp = 0;

  OPTIVOL_HD bool take(float t) {
    const float f = sample(t);
    const bool go = !have || fn(tp, t, fp, f);
    if (!have) fn(t, t, f, f);  // the first sample, as a piece of its own
    have = true;
    tp = t;
    fp = f;
    return go;
  }
  // Samples k with t0 + (k + u) dt in [ta, tb): from one below ceil((ta -
  // t0) / dt - u), each t compared as computed, so that rounding neither
  // drops nor repeats a sample at a cell's face.
  OPTIVOL_HD bool lattice(float ta, float tb) {
    const float k0 = std::ceil((ta - t0) / dt - u) - 1.0f;
    for (int64_t k = int64_t(k0 > 0.0f ? k0 : 0.0f);; ++k) {
      const float t = t0 + (float(k) + u) * dt;
      if (!(t < tb) || !(t < t1)) break;
      if (t < ta) continue;
      if (!take(t)) return false;
    }
    return true;
  }
};

template <class Sample, class Regions, class Fn, class Skip>
OPTIVOL_HD void value_pieces(float t0, float t1, float dt, float jitter, Sample&& sample, bool ranged,
                             Regions&& regions, Fn&& fn, Skip&& skip) {
  ValuePieces<Sample, Fn> p{sample, fn, t0, t1, dt, 1.0f - jitter};
  if (!ranged) {
    if (p.take(t0) && p.lattice(t0, t1)) p.take(t1);
    return;
  }
  bool entry = true, stopped = false;
  float reached = t0;  // where the cells walked so far end
  regions([&](float ta, float tb, float lo, float hi) {
    reached = tb;
    const bool skipped = p.have && skip(lo, hi);
    if (entry) {
      entry = false;
      if (!skipped && !p.take(t0)) return !(stopped = true);
    }
    if (skipped) return true;
    if (!p.lattice(ta, tb)) return !(stopped = true);
    if (!(tb < t1)) p.take(t1);
    return true;
  });
  // The cell walk can end a rounding short of the exit (a face of the last
  // cell row on the box's face): the rest of the lattice and the exit
  // sample, as without the walk.
  if (!stopped && reached < t1) {
    if (!p.have && !p.take(t0)) return;
    if (p.lattice(reached, t1)) p.take(t1);
  }
}

}  // namespace optivol

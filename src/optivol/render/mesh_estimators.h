// The emission frame's estimators on meshes, for the tile loop
// (backend/cpu/tiles.h): emission-absorption through the exact walk, and
// refraction's bent paths.
#pragma once

#include <cstdint>

#include "optivol/backend/cpu/simd.h"
#include "optivol/backend/cpu/tiles.h"
#include "optivol/medium/mesh_medium.h"
#include "optivol/render/emission_absorption.h"
#include "optivol/render/mesh_shading.h"
#include "optivol/traverse/tet_walk.h"

namespace optivol {

// Emission-absorption through the mesh medium's segments (the tile loop's
// estimator, backend/cpu/tiles.h): the exact walk, each segment by scheme S.
struct MeshTally {
  uint64_t samples = 0, ties = 0, aborted = 0;
  MeshTally& operator+=(const MeshTally& o) {
    samples += o.samples;
    ties += o.ties;
    aborted += o.aborted;
    return *this;
  }
};
struct MeshRay : RayRadiance {
  uint32_t ties = 0;
  bool aborted = false;
};
// A walked ray's value: its radiance over the background, and the walk's counters.
inline MeshRay mesh_ray(const Accum& a, Rgb background, const WalkStats& w) {
  MeshRay r;
  r.L = a.L + background * a.T;
  r.T = a.T;
  r.samples = w.segments;
  r.ties = w.ties;
  r.aborted = w.aborted;
  return r;
}
template <MeshScheme S>
struct MeshEaEstimator {
  const MeshMedium* medium;
  const MeshShading* sh;
  const MeshOptics* optics;
  float ert_threshold;
  Rgb background;
  using Tally = MeshTally;
  MeshRay operator()(const Ray& ray, Sampler&) const {
    Accum a;
    OpticalCache oc;
    int32_t hint[2] = {-1, -1};
    const WalkStats w = medium->for_each_segment(ray, [&](float ta, float tb, float fa, float fb, int32_t t) {
      sh->template segment<S>(*optics, ray, t, ta, tb, fa, fb, a, oc, hint);
      return !(a.T < ert_threshold);
    });
    return mesh_ray(a, background, w);
  }
  static void tally(MeshTally& t, const MeshRay& r) {
    t.samples += r.samples;
    t.ties += r.ties;
    t.aborted += r.aborted ? 1 : 0;
  }
};
// The linear scheme's pieces of one ray, integrated 16 at a time: the walk
// and the TF cut each segment into pieces (linear_pieces), which wait here;
// a full batch (or the ray's end) integrates them in lanes
// (thin_float_moments on V16f; the rare thick piece by the double form) and
// composites them in order, stopping where early termination falls, at a
// segment's end as the per-segment estimator does. Each lane computes what
// linear_piece computes, by the same operations, so the image is the same
// bit for bit (MeshWalk.BatchedLinearPiecesEqualTheSegmentLoop); the walk
// runs at most a batch beyond the terminating segment.
struct LinearPieceBatch {
  static constexpr int kMax = 16;
  // (Zeroed: lanes past the pieces are computed too, never from garbage.)
  alignas(64) float len[kMax] = {}, ta[kMax] = {}, tb[kMax] = {}, ca[3][kMax] = {}, cb[3][kMax] = {};
  uint32_t ends = 0;  // bit i: piece i is the last of its segment
  int n = 0;

  OPTIVOL_INLINE void push(float l, float a, float b, Rgb c0, Rgb c1) {
    len[n] = l;
    ta[n] = a;
    tb[n] = b;
    ca[0][n] = c0.x, ca[1][n] = c0.y, ca[2][n] = c0.z;
    cb[0][n] = c1.x, cb[1][n] = c1.y, cb[2][n] = c1.z;
    ++n;
  }
  // One ray's protocol: add each piece (a full batch is integrated first;
  // false once the ray has terminated, and the piece is dropped), then
  // end_segment after each segment's pieces.
  OPTIVOL_INLINE bool add(bool premultiplied, float threshold, Accum& acc, float l, float a, float b, Rgb c0, Rgb c1) {
    if (n == kMax && !flush(premultiplied, threshold, acc)) return false;
    push(l, a, b, c0, c1);
    return true;
  }
  OPTIVOL_INLINE void end_segment() {
    if (n > 0) ends |= 1u << (n - 1);
  }
  static OPTIVOL_INLINE uint32_t mask_of(V16i m) {
    uint32_t r = 0;
    for (int l = 0; l < kMax; ++l) r |= (m[l] != 0 ? 1u : 0u) << l;
    return r;
  }
  // The pieces composited behind acc; false where acc.T fell below
  // `threshold` at a segment's end (the rest is dropped).
  inline bool flush(bool premultiplied, float threshold, Accum& acc) {
    using L = Lanes<V16f>;
    auto load = [](const float* p) {
      V16f v;
      __builtin_memcpy(&v, p, sizeof v);
      return v;
    };
    const int m = n;
    n = 0;
    const uint32_t seg_ends = ends;
    ends = 0;
    if (m == 0) return true;
    // Lanes past m hold stale pieces: computed and ignored.
    const V16f D = load(len), a = load(ta) * D, b = load(tb) * D;
    V16f om0, J1, om_t;
    thin_float_moments(a, b, om0, J1, om_t);
    alignas(64) float E[3][kMax], T[kMax];
    for (int c = 0; c < 3; ++c) {
      const V16f f = load(ca[c]), g = load(cb[c]);
      const V16f e = premultiplied ? (f * (L::splat(1.0f) - om0) + (g - f) * J1) * D : f * om0 + g * (om_t - om0);
      __builtin_memcpy(E[c], &e, sizeof e);
    }
    const V16f t = L::splat(1.0f) - om_t;
    __builtin_memcpy(T, &t, sizeof t);
    // The thick pieces by the double form, in place.
    const uint32_t thick = mask_of(~((a <= L::splat(kThinFloat)) & (b <= L::splat(kThinFloat)))) & ((1u << m) - 1u);
    for (uint32_t k = thick; k != 0; k &= k - 1) {
      const int i = __builtin_ctz(k);
      const SegmentResult r = linear_piece(len[i], ta[i], tb[i], Rgb(ca[0][i], ca[1][i], ca[2][i]),
                                           Rgb(cb[0][i], cb[1][i], cb[2][i]), premultiplied);
      E[0][i] = r.E.x, E[1][i] = r.E.y, E[2][i] = r.E.z;
      T[i] = r.T;
    }
    // In order, on a local copy (acc may alias this batch).
    Accum c = acc;
    bool go = true;
    for (int i = 0; i < m; ++i) {
      composite_behind(c, {Rgb(E[0][i], E[1][i], E[2][i]), T[i]});
      if (((seg_ends >> i) & 1u) && c.T < threshold) {
        go = false;
        break;
      }
    }
    acc = c;
    return go;
  }
};

// Emission-absorption by the linear scheme without shading or isosurfaces,
// its pieces in batches (LinearPieceBatch): what MeshEaEstimator<Linear>
// gives, faster.
struct MeshLinearBatchEstimator {
  const MeshMedium* medium;
  const MeshOptics* optics;
  float ert_threshold;
  Rgb background;
  using Tally = MeshTally;

  // One ray's compositing: its pieces batched, stopped at termination.
  struct RayAcc {
    Accum acc;
    LinearPieceBatch batch;
    PieceHint hint;
    bool go = true;
    OPTIVOL_INLINE bool segment(const TransferFunctionView& tf, float thr, float ta, float tb, float fa, float fb) {
      linear_pieces(
          tf, tb - ta, fa, fb,
          [&](float len, float a, float b, Rgb c0, Rgb c1)
              OPTIVOL_LAMBDA_INLINE { go = go && batch.add(tf.premultiplied, thr, acc, len, a, b, c0, c1); },
          &hint);
      batch.end_segment();
      return go;
    }
    OPTIVOL_INLINE MeshRay finish(const TransferFunctionView& tf, float thr, Rgb bg, const WalkStats& w) {
      if (go) batch.flush(tf.premultiplied, thr, acc);
      return mesh_ray(acc, bg, w);
    }
  };

  MeshRay operator()(const Ray& ray, Sampler&) const {
    RayAcc ra;
    const TransferFunctionView& tf = optics->tf;
    const WalkStats w = medium->for_each_segment(ray, [&](float ta, float tb, float fa, float fb, int32_t) {
      return ra.segment(tf, ert_threshold, ta, tb, fa, fb);
    });
    return ra.finish(tf, ert_threshold, background, w);
  }
  static void tally(MeshTally& t, const MeshRay& r) { MeshEaEstimator<MeshScheme::Linear>::tally(t, r); }
};

// Per-channel extinction (the mesh form of render/chromatic_ea.h): each tet
// segment through scheme S once per channel, with that channel's grey TF
// (TransferFunction::channel: colour c_c, tau_c); termination when every
// channel's T is below the threshold; alpha 1 - the mean T.
template <MeshScheme S>
struct MeshChromaticEstimator {
  const MeshMedium* medium;
  const MeshOptics* optics[3];
  float ert_threshold;
  Rgb background;
  using Tally = MeshTally;
  MeshRay operator()(const Ray& ray, Sampler&) const {
    ChannelAccum a;
    OpticalCache oc[3];
    const WalkStats w = medium->for_each_segment(ray, [&](float ta, float tb, float fa, float fb, int32_t) {
      Rgb E, Ts;
      for (int c = 0; c < 3; ++c) {
        Accum s;
        mesh_segment<S>(*optics[c], tb - ta, fa, fb, s, oc[c]);
        E[c] = s.L[c];
        Ts[c] = s.T;
      }
      a.behind(E, Ts);
      return !a.terminated(ert_threshold);
    });
    MeshRay r;
    a.finish(r, background, true);
    r.samples = w.segments;
    r.ties = w.ties;
    r.aborted = w.aborted;
    return r;
  }
  static void tally(MeshTally& t, const MeshRay& r) { MeshEaEstimator<S>::tally(t, r); }
};

// Refraction's bent paths (render/mesh_refraction.h) as the estimator.
template <class Tracer, class Leave>
struct MeshPathEstimator {
  const Tracer* tr;
  int32_t eye;
  Leave leave;
  using Tally = SampleCount;
  RayRadiance operator()(const Ray& ray, Sampler&) const { return tr->trace(ray, eye, leave); }
  static void tally(SampleCount& t, const RayRadiance& r) { t.samples += r.samples; }
};
}  // namespace optivol

// The emission frame's estimators on meshes, for the tile loop
// (backend/cpu/tiles.h): emission-absorption through the exact walk, and
// refraction's bent paths.
#pragma once

#include <cstdint>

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
    MeshRay r;
    r.L = a.L + background * a.T;
    r.T = a.T;
    r.samples = w.segments;
    r.ties = w.ties;
    r.aborted = w.aborted;
    return r;
  }
  static void tally(MeshTally& t, const MeshRay& r) {
    t.samples += r.samples;
    t.ties += r.ties;
    t.aborted += r.aborted ? 1 : 0;
  }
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

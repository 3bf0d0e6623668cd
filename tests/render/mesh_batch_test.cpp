// The mesh walk's batched linear scheme (render/mesh_estimators.h,
// LinearPieceBatch) against the pieces one at a time. Compiled, as the mesh
// renderer's sources are, without contraction of multiply-adds
// (tests/CMakeLists.txt), so that both forms round alike and must agree bit
// for bit.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "optivol/render/mesh_estimators.h"

namespace optivol {
namespace {

// The batched linear scheme (LinearPieceBatch: pieces integrated 16 at a time
// in lanes) against the pieces one by one (linear_piece, composited in order,
// termination tested after each segment): random pieces, thin and thick
// (a = tau len up to 1/2, so a quarter exceed the float form's 1/8), random
// segment ends, both colour conventions, thresholds that fall mid-ray. The
// lanes run the scalar form's operations, so L and T must agree bit for bit,
// and the ray must stop after the same piece.
TEST(MeshWalk, BatchedLinearPiecesEqualTheSegmentLoop) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  int thick = 0, stopped = 0;
  for (int ray = 0; ray < 400; ++ray) {
    const bool pre = ray % 2 == 1;
    const float threshold = ray % 3 == 0 ? 0.0f : 0.05f + 0.3f * u(rng);
    const int n = 1 + int(u(rng) * 60);
    struct P {
      float len, ta, tb;
      Rgb ca, cb;
      bool end;
    };
    std::vector<P> ps(n);
    for (int i = 0; i < n; ++i) {
      const float len = 0.01f + 0.1f * u(rng);
      ps[i] = {len,
               5 * u(rng),
               5 * u(rng),
               Rgb(u(rng), u(rng), u(rng)),
               Rgb(u(rng), u(rng), u(rng)),
               i + 1 == n || u(rng) < 0.4f};
      if (ps[i].ta * len > kThinFloat || ps[i].tb * len > kThinFloat) ++thick;
    }
    // The reference: one piece at a time.
    Accum ref;
    int ref_last = n - 1;
    for (int i = 0; i < n; ++i) {
      composite_behind(ref, linear_piece(ps[i].len, ps[i].ta, ps[i].tb, ps[i].ca, ps[i].cb, pre));
      if (ps[i].end && ref.T < threshold) {
        ref_last = i;
        break;
      }
    }
    // The batch, through the estimator's protocol (add, end_segment).
    Accum acc;
    LinearPieceBatch batch;
    bool go = true;
    int pushed = 0;
    for (int i = 0; i < n && go; ++i) {
      go = batch.add(pre, threshold, acc, ps[i].len, ps[i].ta, ps[i].tb, ps[i].ca, ps[i].cb);
      if (!go) break;
      if (ps[i].end) batch.end_segment();
      ++pushed;
    }
    if (go) go = batch.flush(pre, threshold, acc);
    if (!go) ++stopped;
    EXPECT_EQ(go, ref_last == n - 1 && !(ref.T < threshold && ps[n - 1].end)) << ray;
    for (int c = 0; c < 3; ++c) EXPECT_EQ(acc.L[c], ref.L[c]) << ray << " channel " << c;
    EXPECT_EQ(acc.T, ref.T) << ray;
    EXPECT_GE(pushed, ref_last + 1) << ray;
  }
  // The draw covers what it claims: thick pieces and early stops.
  EXPECT_GT(thick, 2000);
  EXPECT_GT(stopped, 100);
}

}  // namespace
}  // namespace optivol

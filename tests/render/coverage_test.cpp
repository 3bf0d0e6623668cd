// Pixel culling by the empty mask's shell (traverse/macrocell.h,
// EmptyMask::shell; render/camera.h, cover_boxes): no pixel whose ray meets a
// non-empty macrocell is culled, and the shell culls what the occupied box
// alone would not. And the ray set-up in lanes (render/packet_grid.h): the
// same starts as march_start's, bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "optivol/integrate/exact.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render/camera.h"
#include "optivol/render/packet_grid.h"
#include "optivol/traverse/grid_march.h"
#include "optivol/traverse/macrocell.h"
#include "test_util.h"

namespace optivol {
namespace {

using Ranges = test::MaskRanges;
using test::mask_of;

struct Counts {
  size_t hit = 0;             // pixels whose ray gets a range (meets a non-empty macrocell)
  size_t culled_in_rect = 0;  // culled pixels inside the occupied box's projection
  size_t rect = 0;            // pixels inside it
  size_t spanned = 0;         // hit pixels whose span is shorter than the grid's diagonal
};

// Every pixel of a w x h view: the ray walked through the mask (march_ranges,
// voxel space = world space) must be active in the coverage if it gets any
// range, and walked over the coverage's span only it must get the same
// ranges (the same samples: the image is unchanged).
Counts check(const EmptyMask& mask, int32_t n, const Camera& cam, int w, int h, const char* what) {
  const MacrocellView mc = mask.view();
  const CameraView view = cam.view();
  const Bbox box{{0, 0, 0}, Vec3(float(n * kMacro))};
  const PixelCoverage cov =
      cover_boxes(view, mask.shell().data(), int(mask.shell().size()), mc.occupied, Vec3(0.0f), Vec3(1.0f), box, w, h);
  const PixelRect occ = project_box(view, mc.occupied, w, h);
  MarchSetup setup;
  setup.dt = 0.7f;
  Counts c;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      auto ranges = [&](RaySpan span) {
        std::vector<std::pair<int64_t, int64_t>> v;
        march_ranges<true>(
            mc, box, [](Vec3 p) { return p; }, view.ray(x, y, w, h), 0.5f, setup,
            [&](const RayLattice&, int64_t ka, int64_t kb) {
              v.push_back({ka, kb});
              return true;
            },
            span);
        return v;
      };
      const auto all = ranges({});
      const bool hit = !all.empty();
      c.hit += hit;
      if (hit) {
        EXPECT_TRUE(cov.active(x, y)) << what << ": pixel " << x << "," << y << " meets the medium";
        EXPECT_EQ(ranges(cov.span(x, y)), all) << what << ": pixel " << x << "," << y;
        const RaySpan s = cov.span(x, y);
        c.spanned += s.t1 - s.t0 < 0.9f * float(n * kMacro) * std::sqrt(3.0f);
      }
      if (occ.contains(x, y)) {
        ++c.rect;
        c.culled_in_rect += !cov.active(x, y);
      }
    }
  return c;
}

TEST(Coverage, ShellCoversEveryRayThatMeetsTheMedium) {
  // A solid ball of macrocells (interior bricks: only its boundary is shell)
  // and a few isolated cells, on grids whose brick side is 1 (n = 24) and 2
  // (n = 40: 64 000 cells, over the 32 768 bricks a side of 1 allows).
  std::mt19937 rng(5);
  for (int32_t n : {24, 40}) {
    Ranges r{n, std::vector<float>(size_t(n) * n * n, 0.0f), std::vector<float>(size_t(n) * n * n, 0.0f)};
    const float c = 0.5f * float(n), R = 0.3f * float(n);
    for (int32_t k = 0; k < n; ++k)
      for (int32_t j = 0; j < n; ++j)
        for (int32_t i = 0; i < n; ++i) {
          const float dx = float(i) + 0.5f - c, dy = float(j) + 0.5f - c, dz = float(k) + 0.5f - c;
          if (dx * dx + dy * dy + dz * dz < R * R) r.h[size_t(i) + size_t(n) * (size_t(j) + size_t(n) * k)] = 1;
        }
    for (int q = 0; q < 3; ++q) r.h[size_t(rng() % r.h.size())] = 1;
    const EmptyMask mask = mask_of(r);
    EXPECT_EQ(mask.shell_brick(), n == 24 ? 1 : 2);
    // The ball's centre brick is inside the ball: in no shell box.
    const Vec3 centre(c * kMacro);
    for (const Bbox& b : mask.shell())
      EXPECT_FALSE(centre.x > b.lo.x && centre.x < b.hi.x && centre.y > b.lo.y && centre.y < b.hi.y &&
                   centre.z > b.lo.z && centre.z < b.hi.z);
    const float side = float(n * kMacro);
    Camera outside;
    outside.position = Vec3(1.9f, 1.4f, 2.3f) * side;
    outside.focal_point = Vec3(0.5f * side);
    Camera above = outside;  // looking down at the ball's pole, where its boundary bricks lie side by side
    above.position = Vec3(0.53f, 1.7f, 0.58f) * side;
    above.view_up = Vec3(0, 0, 1);
    Camera inside = outside;  // at the ball's centre: every ray starts in the medium
    inside.position = centre + Vec3(0.3f, 0.2f, 0.1f);
    inside.view_angle = 90;
    Camera ortho = outside;
    ortho.parallel_scale = 0.8f * side;
    for (auto [cam, what] : {std::pair{outside, "outside"}, std::pair{above, "above"}, std::pair{inside, "inside"},
                             std::pair{ortho, "ortho"}}) {
      const Counts k = check(mask, n, cam, 160, 128, what);
      EXPECT_GT(k.hit, 500u) << what;
      if (std::string(what) != "inside") {
        EXPECT_GT(k.spanned, k.hit / 2) << what << ": spans that clip the walk";
      }
      if (std::string(what) == "outside" || std::string(what) == "ortho") {
        // The isolated cells make the occupied box the whole grid; the ball
        // (diameter 0.6 of the grid) covers well under half of its projection,
        // and the shell's blocks (8 pixels, one brick of rounding) cull at
        // least a quarter of it.
        EXPECT_GT(double(k.culled_in_rect), 0.25 * double(k.rect)) << what;
      }
    }
  }
}

TEST(Coverage, ShellCoarsensToItsBoxLimit) {
  // Scattered noise: every non-empty macrocell is a boundary cell, so at a
  // brick side of 1 the shell would have ~ 3 000 boxes; the side doubles
  // until kMaxShell bounds it, and the coarser shell still covers every ray.
  std::mt19937 rng(9);
  const int32_t n = 30;
  Ranges r{n, std::vector<float>(size_t(n) * n * n, 0.0f), std::vector<float>(size_t(n) * n * n, 0.0f)};
  for (float& v : r.h) v = (rng() % 1000) < 110 ? 1.0f : 0.0f;
  const EmptyMask mask = mask_of(r);
  EXPECT_GE(mask.shell_brick(), 2);
  EXPECT_LE(mask.shell().size(), EmptyMask::kMaxShell);
  Camera cam;
  cam.position = Vec3(-0.7f, 1.3f, 2.1f) * float(n * kMacro);
  cam.focal_point = Vec3(0.5f * float(n * kMacro));
  const Counts k = check(mask, n, cam, 64, 64, "noise");
  EXPECT_GT(k.hit, 1000u);
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// The packet kernel's first walk as the scalar walk takes it
// (first_macrocell from the start's entry or, where march_start left none,
// its own).
struct FirstCell {
  bool found = false;
  float a = 0;
};
FirstCell scalar_first_cell(const MacrocellView& mc, const MarchStart& s) {
  FirstCell f;
  f.found = first_macrocell(mc, s.lat.u0, s.lat.du, s.ta, s.tb, s.has_entry ? &s.entry : nullptr, f.a);
  return f;
}

TEST(GridMarch, LaneStartsEqualTheScalarOnes) {
  // Camera rays through pixel centres, the grid box and the occupied box
  // clips, the lattice, the walk's interval and its first macrocell (cell,
  // reciprocals, faces), for 16 rays at once: the
  // same operations as CameraView::ray and march_start, so every field must
  // be bit-identical (the packet frames' samples depend on them), for
  // perspective and orthographic views, with and without skipping, spans
  // and jitter, and rays that miss.
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> U(0, 1);
  GridLattice g;
  g.box = {Vec3(-0.3f, 0.1f, -0.5f), Vec3(0.9f, 1.2f, 0.4f)};
  g.origin = g.box.lo;
  g.inv_spacing = Vec3(40.0f, 25.0f, 33.0f);
  // The box's 48 x 27.5 x 29.7 voxels in 12 x 7 x 8 macrocells, a tenth of
  // them non-empty (empty-space leaps at distances up to 4); the occupied box
  // set by hand, narrower than the mask's.
  Ranges r{12, std::vector<float>(12 * 7 * 8, 0.0f), std::vector<float>(12 * 7 * 8, 0.0f), 7, 8};
  for (float& v : r.h) v = rng() % 10 == 0 ? 1.0f : 0.0f;
  const EmptyMask mask = mask_of(r);
  g.empty = mask.view();
  g.empty.occupied = {Vec3(6, 3, 5), Vec3(30, 22, 26)};  // voxel space
  size_t walks = 0, wholes = 0, misses = 0, found = 0;
  for (int trial = 0; trial < 24; ++trial) {
    Camera cam;
    cam.position = Vec3(U(rng) * 6 - 3, U(rng) * 6 - 3, U(rng) * 6 - 3);
    cam.focal_point = Vec3(0.3f, 0.6f, 0.0f) + Vec3(U(rng), U(rng), U(rng)) * 0.2f;
    cam.view_angle = 20 + 40 * U(rng);
    if (trial % 3 == 2) cam.parallel_scale = 0.4f + U(rng);
    const CameraView view = cam.view();
    const int w = 40 + int(rng() % 50), h = 30 + int(rng() % 40);
    MarchSetup setup;
    setup.dt = 0.002f + 0.03f * U(rng);
    setup.skip_empty = trial % 4 != 3;
    V16f px, py, jit, r0, r1;
    int x[16], y[16];
    for (int l = 0; l < 16; ++l) {
      x[l] = int(rng() % uint32_t(w)), y[l] = int(rng() % uint32_t(h));
      px[l] = float(x[l]) + 0.5f, py[l] = float(y[l]) + 0.5f;
      jit[l] = l % 5 == 0 ? 0.0f : U(rng);
      r0[l] = l % 3 == 0 ? 0.0f : U(rng) * 3;
      r1[l] = l % 3 == 0 ? 3.0e38f : r0[l] + U(rng) * 4;
    }
    const RayLanes rays = camera_rays_lanes(view, px, py, w, h);
    MarchStart st[16];
    march_start_lanes(g, rays, jit, setup, r0, r1, st);
    for (int l = 0; l < 16; ++l) {
      const Ray want = view.ray(x[l], y[l], w, h), got = rays.ray(l);
      for (int a = 0; a < 3; ++a) {
        ASSERT_TRUE(same_bits(got.o[a], want.o[a])) << trial << " lane " << l;
        ASSERT_TRUE(same_bits(got.d[a], want.d[a])) << trial << " lane " << l;
      }
      const MarchStart s = march_start(g.empty, g.box, g.to_voxel(), want, jit[l], setup, RaySpan{r0[l], r1[l]});
      ASSERT_EQ(st[l].mode, s.mode) << trial << " lane " << l;
      walks += s.mode == MarchStart::Walk;
      wholes += s.mode == MarchStart::Whole;
      misses += s.mode == MarchStart::None;
      if (s.mode == MarchStart::None) continue;
      const RayLattice &a = st[l].lat, &b = s.lat;
      EXPECT_EQ(a.K, b.K) << trial << " lane " << l;
      for (auto [p, q] :
           {std::pair{a.t_in, b.t_in}, std::pair{a.t_out, b.t_out}, std::pair{a.dt, b.dt}, std::pair{a.u, b.u},
            std::pair{a.u0.x, b.u0.x}, std::pair{a.u0.y, b.u0.y}, std::pair{a.u0.z, b.u0.z}, std::pair{a.du.x, b.du.x},
            std::pair{a.du.y, b.du.y}, std::pair{a.du.z, b.du.z}})
        EXPECT_TRUE(same_bits(p, q)) << trial << " lane " << l << ": " << p << " vs " << q;
      if (s.mode == MarchStart::Walk) {
        for (auto [p, q] : {std::pair{st[l].ta, s.ta}, std::pair{st[l].tb, s.tb}, std::pair{st[l].margin, s.margin}})
          EXPECT_TRUE(same_bits(p, q)) << trial << " lane " << l << ": " << p << " vs " << q;
        // The walk's first macrocell, as walk_macrocells sets it up front to back.
        ASSERT_TRUE(st[l].has_entry) << trial << " lane " << l;
        const MacroEntry want_e = macro_entry(g.empty, s.lat.u0 + s.lat.du * s.ta, s.lat.du);
        const MacroEntry& got_e = st[l].entry;
        for (int a = 0; a < 3; ++a) {
          EXPECT_EQ(got_e.c[a], want_e.c[a]) << trial << " lane " << l << " axis " << a;
          for (auto [p, q] :
               {std::pair{got_e.o[a], want_e.o[a]}, std::pair{got_e.iv[a], want_e.iv[a]},
                std::pair{got_e.t_max[a], want_e.t_max[a]}, std::pair{got_e.t_delta[a], want_e.t_delta[a]}})
            EXPECT_TRUE(same_bits(p, q)) << trial << " lane " << l << " axis " << a << ": " << p << " vs " << q;
        }
        // The walk's first non-empty macrocell (first_cells_lanes): found
        // where the scalar walk finds it, at the same parameter.
        ASSERT_TRUE(st[l].has_first) << trial << " lane " << l;
        const FirstCell want_f = scalar_first_cell(g.empty, s);
        EXPECT_EQ(st[l].first_found, want_f.found) << trial << " lane " << l;
        if (want_f.found) {
          EXPECT_TRUE(same_bits(st[l].first_a, want_f.a))
              << trial << " lane " << l << ": " << st[l].first_a << " vs " << want_f.a;
          ++found;
        }
      }
    }
  }
  // Every kind of start met (of the 384 rays, seed 21: 37 walks, 52 whole
  // lattices, 295 misses; FOUND of the walks meet a non-empty macrocell).
  EXPECT_GT(walks, 30u);
  EXPECT_GT(found, 10u);
  EXPECT_LT(found, walks);
  EXPECT_GT(wholes, 30u);
  EXPECT_GT(misses, 30u);
}

// Rays in turn (render/packet_grid.h, integrate_rays_packets: two rays'
// packets prepared, then computed) and the first walk in lanes
// (first_cells_lanes) change no ray's arithmetic: each ray's radiance,
// transmittance and samples equal integrate_walk_packets' one ray at a time
// with the scalar walk, bit for bit. Scattered balls in a 49^3 grid (float
// and uint8 samples), a third of its macrocells empty at distance >= 3, so
// that rays leap, leave the packets for the walk and come back, miss, or
// stop early; groups of fewer than 16 rays too.
template <class T>
void check_rays_in_turn(const std::vector<T>& data, int32_t n, float scale) {
  GridView<T> grid;
  grid.data = data.data();
  grid.nx = grid.ny = grid.nz = n;
  const int32_t m = (n - 1) / kMacro;
  // Each macrocell's range over its cells' vertices (4m .. 4m + 4 per axis).
  Ranges r{m, std::vector<float>(size_t(m) * m * m, 1e30f), std::vector<float>(size_t(m) * m * m, -1e30f)};
  for (int32_t c = 0; c < m; ++c)
    for (int32_t b = 0; b < m; ++b)
      for (int32_t a = 0; a < m; ++a) {
        const size_t i = size_t(a) + size_t(m) * (size_t(b) + size_t(m) * c);
        for (int32_t z = 4 * c; z <= 4 * c + 4; ++z)
          for (int32_t y = 4 * b; y <= 4 * b + 4; ++y)
            for (int32_t x = 4 * a; x <= 4 * a + 4; ++x) {
              const float v = float(data[size_t(x) + size_t(n) * (size_t(y) + size_t(n) * z)]);
              r.l[i] = v < r.l[i] ? v : r.l[i];
              r.h[i] = v > r.h[i] ? v : r.h[i];
            }
      }
  // tau = C = 0 up to 0.1 (in units of `scale`).
  const TransferFunction tf(
      {{0.1f * scale, 0, 0, 0, 0}, {0.5f * scale, 1, 0.5f, 0.2f, 1.0f}, {scale, 0.2f, 0.6f, 1, 3.0f}}, false);
  const TransferFunctionView tfv = tf.view();
  const EmptyMask mask = mask_of(r);  // is_zero: hi == 0 (below 0.1: the data are 0 there)
  size_t far = 0;
  const MacrocellView mc = mask.view();
  for (size_t i = 0; i < r.size(); ++i) far += mc.empty[i] >= 3;
  EXPECT_GT(far, r.size() / 10);
  GridLattice g;
  g.box = {Vec3(0.0f), Vec3(float(n - 1))};
  g.origin = Vec3(0.0f);
  g.inv_spacing = Vec3(1.0f);
  g.empty = mc;
  std::mt19937 rng(33);
  std::uniform_real_distribution<float> U(0, 1);
  size_t lit = 0, stopped = 0, misses = 0, rays = 0;
  for (int trial = 0; trial < 24; ++trial) {
    Camera cam;
    cam.position = Vec3(U(rng) * 2 - 0.5f, U(rng) * 2 - 0.5f, U(rng) * 2 - 0.5f) * float(n) * 2.0f;
    cam.focal_point = Vec3(float(n) * 0.5f);
    cam.view_angle = 25 + 20 * U(rng);
    const CameraView view = cam.view();
    const int w = 32, h = 32;
    MarchSetup setup;
    setup.dt = trial % 2 ? 0.5f : 1.7f;
    setup.skip_empty = true;
    const float ert = trial % 3 == 0 ? 0.0f : 0.02f;
    const int count = trial % 4 == 3 ? 5 + trial % 7 : 16;
    V16f px, py, jit, r0 = PL::splat(0.0f), r1 = PL::splat(3.0e38f);
    for (int l = 0; l < 16; ++l) {
      px[l] = float(rng() % uint32_t(w)) + 0.5f, py[l] = float(rng() % uint32_t(h)) + 0.5f;
      jit[l] = U(rng);
    }
    const RayLanes lanes = camera_rays_lanes(view, px, py, w, h);
    MarchStart st[16];
    march_start_lanes(g, lanes, jit, setup, r0, r1, st);
    Accum acc[16];
    uint64_t taken[16];
    const NoPacketShading none[16];
    integrate_rays_packets(grid, tfv, mc, st, count, Exact{}, ert, acc, taken, none);
    for (int l = 0; l < count; ++l) {
      MarchStart own = st[l];
      own.has_first = false;  // the walk taken by the ray itself, scalar
      Accum a;
      uint64_t samples = 0;
      integrate_walk_packets(grid, tfv, mc, own, Exact{}, ert, a, samples);
      EXPECT_EQ(taken[l], samples) << trial << " ray " << l;
      for (auto [p, q] : {std::pair{acc[l].L.x, a.L.x}, std::pair{acc[l].L.y, a.L.y}, std::pair{acc[l].L.z, a.L.z},
                          std::pair{acc[l].T, a.T}})
        EXPECT_TRUE(same_bits(p, q)) << trial << " ray " << l << ": " << p << " vs " << q;
      ++rays;
      misses += st[l].mode == MarchStart::None || samples == 0;
      lit += a.L.x > 0.0f;
      stopped += ert > 0.0f && a.T < ert;
    }
  }
  // Every kind of ray met (seeds 7 and 33: of 333 rays, 91 lit, 39 stopped
  // early, 169 without a sample; of the 1728 macrocells 197 at distance >= 3).
  EXPECT_GT(lit, rays / 5);
  EXPECT_GT(stopped, 20u);
  EXPECT_GT(misses, 50u);
}

TEST(PacketKernel, RaysInTurnEqualOneRayAtATime) {
  const int32_t n = 49;
  std::vector<float> f(size_t(n) * n * n, 0.0f);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> U(0, 1);
  for (int b = 0; b < 14; ++b) {
    const Vec3 c(U(rng) * float(n - 1), U(rng) * float(n - 1), U(rng) * float(n - 1));
    const float R = 3.0f + 4.0f * U(rng);
    for (int32_t z = 0; z < n; ++z)
      for (int32_t y = 0; y < n; ++y)
        for (int32_t x = 0; x < n; ++x) {
          const Vec3 d = Vec3(float(x), float(y), float(z)) - c;
          const float q = 1.0f - (d.x * d.x + d.y * d.y + d.z * d.z) / (R * R);
          float& v = f[size_t(x) + size_t(n) * (size_t(y) + size_t(n) * z)];
          v = q > v ? q : v;
        }
  }
  check_rays_in_turn(f, n, 1.0f);
  std::vector<uint8_t> u8(f.size());
  for (size_t i = 0; i < f.size(); ++i) u8[i] = uint8_t(std::lround(f[i] * 255.0f));
  check_rays_in_turn(u8, n, 255.0f);
}

}  // namespace
}  // namespace optivol

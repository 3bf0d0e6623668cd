// The ray lattice and the macrocell walk (traverse/grid_march.h).
#include "optivol/traverse/grid_march.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include "optivol/optics/classify.h"
#include "optivol/traverse/macrocell.h"
#include "test_util.h"

namespace optivol {
namespace {

// A classifier that reports the sample position only (tau = 1 everywhere).
struct PositionClassifier {
  OPTIVOL_HD void eval(Vec3 u, float& f, Optical& o) const {
    f = u.z;
    o.tau = 1;
    o.C = Rgb(0, 0, 0);
  }
};

TEST(GridMarch, SegmentsTileTheRayInsideTheBoxExactly) {
  // Without skipping, the segments run from t_in to t_out without gap or
  // overlap, so their lengths add up to the chord (float rounding only), and
  // there are ceil(chord/dt - u) + 1 of them.
  const Bbox box{{0, 0, 0}, {1, 1, 1}};
  auto to_voxel = [](Vec3 p) { return p * 4.0f; };
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> U(0, 1);
  MacrocellView none;
  for (int trial = 0; trial < 200; ++trial) {
    const Vec3 target(U(rng), U(rng), U(rng));
    const Vec3 origin(U(rng) * 4 - 2, U(rng) * 4 - 2, -2);
    const Ray ray{origin, normalize(target - origin)};
    float t0, t1;
    ASSERT_TRUE(intersect(box, ray, t0, t1));
    MarchSetup setup;
    setup.dt = 0.01f + 0.2f * U(rng);
    setup.skip_empty = false;
    const float jitter = U(rng);
    double total = 0;
    int count = 0;
    float last_back = -1;
    march_grid<true>(PositionClassifier{}, none, box, to_voxel, ray, jitter, setup, [&](const Segment& s) {
      EXPECT_GE(s.ds, 0.0f);
      if (last_back >= 0) {  // consecutive: back of one = front of next
        EXPECT_FLOAT_EQ(s.f_front, last_back);
      }
      last_back = s.f_back;
      total += s.ds;
      ++count;
      return true;
    });
    EXPECT_NEAR(total, t1 - t0, 1e-5 * (1 + t1)) << trial;
    const double expected = std::ceil((t1 - t0) / setup.dt - (1 - jitter));
    EXPECT_NEAR(count, std::max(0.0, expected) + 1, 1.0) << trial;  // +-1 for rounding at the far end
  }
}

TEST(GridMarch, MacrocellWalkVisitsEveryNonEmptyCellTheRayCrosses) {
  // One non-empty macrocell in a 4^3 grid of them: a ray through it must get a
  // run covering its whole chord through that cell, whatever its direction.
  const int m = 4;
  std::vector<uint8_t> empty(m * m * m, 1);
  const int cx = 2, cy = 1, cz = 2;
  empty[cx + m * (cy + m * cz)] = 0;
  MacrocellView mc{empty.data(), m, m, m};
  const Bbox cell{Vec3(cx * kMacro, cy * kMacro, cz * kMacro),
                  Vec3((cx + 1) * kMacro, (cy + 1) * kMacro, (cz + 1) * kMacro)};
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> U(0, 1);
  for (int trial = 0; trial < 500; ++trial) {
    const Vec3 target = cell.lo + Vec3(U(rng), U(rng), U(rng)) * float(kMacro);
    const Vec3 origin(U(rng) * 40 - 12, U(rng) * 40 - 12, U(rng) * 40 - 12);
    const Ray ray{origin, normalize(target - origin)};
    float a, b, ca, cb;
    const Bbox grid{{0, 0, 0}, Vec3(float(m * kMacro))};
    if (!intersect(grid, ray, a, b)) continue;
    ASSERT_TRUE(intersect(cell, ray, ca, cb));
    for (bool forward : {true, false}) {
      float lo = 1e30f, hi = -1e30f;
      auto run = [&](float ra, float rb) {
        lo = std::fmin(lo, ra);
        hi = std::fmax(hi, rb);
        return true;
      };
      if (forward)
        walk_macrocells<true>(mc, ray.o, ray.d, a, b, run);
      else
        walk_macrocells<false>(mc, ray.o, ray.d, a, b, run);
      EXPECT_LE(lo, ca + 1e-4f) << trial << " forward " << forward;
      EXPECT_GE(hi, cb - 1e-4f) << trial << " forward " << forward;
    }
  }
}

// An n^3 grid of macrocells, each non-empty (its maximum 1) with probability
// `density`, and one at least.
test::MaskRanges random_ranges(std::mt19937& rng, int32_t n, float density) {
  std::uniform_real_distribution<float> U(0, 1);
  test::MaskRanges r{n, std::vector<float>(size_t(n) * n * n, 0.0f), std::vector<float>(size_t(n) * n * n, 0.0f)};
  for (size_t i = 0; i < r.h.size(); ++i) r.h[i] = U(rng) < density ? 1.0f : 0.0f;
  r.h[size_t(rng() % r.h.size())] = 1.0f;
  return r;
}

// The empty mask's bytes are chessboard distances to the nearest non-empty
// macrocell, capped at kLeapCap (traverse/macrocell.h), checked against brute force on random
// masks; and walk_macrocells, which leaps by them, returns the same runs as
// the plain cell-by-cell walk of the 0/1 mask, for random rays both ways:
// the same number of runs, their ends within 1e-4 of the ray's length
// (leaping recomputes a cell's face parameters instead of accumulating them).
TEST(GridMarch, MacrocellLeapsSkipOnlyEmptyCells) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> U(0, 1);
  using Ranges = test::MaskRanges;
  int leaps_possible = 0;
  size_t runs = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const int32_t n = 6 + trial * 3;
    const Ranges r = random_ranges(rng, n, trial % 2 ? 0.002f : 0.02f);
    const EmptyMask mask = test::mask_of(r);
    const MacrocellView leap = mask.view();
    std::vector<uint8_t> plain(r.h.size());
    for (size_t i = 0; i < plain.size(); ++i) plain[i] = leap.empty[i] ? 1 : 0;
    // Brute force distances (on the smaller grids: it is O(n^6)).
    for (int32_t c = 0; c < (n <= 18 ? n : 0); ++c)
      for (int32_t b = 0; b < n; ++b)
        for (int32_t a = 0; a < n; ++a) {
          int32_t best = kLeapCap;  // distances are capped
          for (int32_t z = 0; z < n; ++z)
            for (int32_t y = 0; y < n; ++y)
              for (int32_t x = 0; x < n; ++x)
                if (r.h[size_t(x) + size_t(n) * (size_t(y) + size_t(n) * z)] > 0)
                  best = std::min(best, std::max({std::abs(x - a), std::abs(y - b), std::abs(z - c)}));
          const size_t i = size_t(a) + size_t(n) * (size_t(b) + size_t(n) * c);
          ASSERT_EQ(int(leap.empty[i]), best) << "cell " << a << "," << b << "," << c;
          leaps_possible += best >= 3;
        }
    MacrocellView flat = leap;
    flat.empty = plain.data();
    const Bbox grid{{0, 0, 0}, Vec3(float(n * kMacro))};
    for (int q = 0; q < 300; ++q) {
      const Vec3 o(U(rng) * 1.6f - 0.3f, U(rng) * 1.6f - 0.3f, U(rng) * 1.6f - 0.3f);
      const Vec3 t(U(rng), U(rng), U(rng));
      Vec3 d = t - o;
      if (q % 5 == 0) d.y = 0;  // rays in an axis plane
      const Ray ray{o * float(n * kMacro), normalize(d)};
      float a, b;
      if (!intersect(grid, ray, a, b)) continue;
      for (bool forward : {true, false}) {
        std::vector<std::pair<float, float>> want, got;
        auto collect = [](std::vector<std::pair<float, float>>& v) {
          return [&v](float ra, float rb) {
            v.push_back({ra, rb});
            return true;
          };
        };
        if (forward) {
          walk_macrocells<true>(flat, ray.o, ray.d, a, b, collect(want));
          walk_macrocells<true>(leap, ray.o, ray.d, a, b, collect(got));
        } else {
          walk_macrocells<false>(flat, ray.o, ray.d, a, b, collect(want));
          walk_macrocells<false>(leap, ray.o, ray.d, a, b, collect(got));
        }
        ASSERT_EQ(got.size(), want.size()) << "trial " << trial << " ray " << q << " forward " << forward;
        for (size_t i = 0; i < got.size(); ++i) {
          EXPECT_NEAR(got[i].first, want[i].first, 1e-4f * (b - a)) << trial << " " << q << " run " << i;
          EXPECT_NEAR(got[i].second, want[i].second, 1e-4f * (b - a)) << trial << " " << q << " run " << i;
        }
        runs += got.size();
      }
    }
  }
  EXPECT_GT(leaps_possible, 300) << "masks with room to leap";
  EXPECT_GT(runs, 1000u) << "rays that met non-empty cells";
}

// The packet kernel's walk (first_macrocell: walk_macrocells stopped in its
// first non-empty macrocell): on random sparse masks with their leap
// distances (EmptyMask), for random rays from the box entry and from random
// parameters inside the box, with and without an entry set up beforehand, it
// finds a cell exactly when the whole walk from the same start has a run,
// and enters it where that walk's first run starts, bit for bit (the same
// loop up to that cell).
TEST(GridMarch, FirstMacrocellIsTheFirstRunsStart) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<float> U(0, 1);
  int found = 0, none = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const int32_t n = 8 + trial * 4;
    const EmptyMask mask = test::mask_of(random_ranges(rng, n, trial % 2 ? 0.003f : 0.03f));
    const MacrocellView mc = mask.view();
    const Bbox box{Vec3(0.0f), Vec3(float(n * kMacro))};
    for (int q = 0; q < 200; ++q) {
      const Vec3 o(U(rng) * 1.6f - 0.3f, U(rng) * 1.6f - 0.3f, U(rng) * 1.6f - 0.3f);
      const Ray ray{o * float(n * kMacro), normalize(Vec3(U(rng), U(rng), U(rng)) - o)};
      float t0, t1;
      if (!intersect(box, ray, t0, t1)) continue;
      // Odd rays start part way along (a walk resumed after a range).
      const float ta = q % 2 ? t0 + (t1 - t0) * U(rng) : t0;
      std::vector<std::pair<float, float>> whole;
      walk_macrocells<true>(mc, ray.o, ray.d, ta, t1, [&](float a, float b) {
        whole.push_back({a, b});
        return true;
      });
      float a = -1, ae = -1;
      const bool got = first_macrocell(mc, ray.o, ray.d, ta, t1, nullptr, a);
      ASSERT_EQ(got, !whole.empty()) << "trial " << trial << " ray " << q;
      const MacroEntry entry = macro_entry(mc, ray.o + ray.d * ta, ray.d);
      ASSERT_EQ(first_macrocell(mc, ray.o, ray.d, ta, t1, &entry, ae), got) << "trial " << trial << " ray " << q;
      if (!got) {
        ++none;
        continue;
      }
      ++found;
      EXPECT_EQ(a, whole[0].first) << "trial " << trial << " ray " << q;
      EXPECT_EQ(ae, a) << "trial " << trial << " ray " << q;
    }
  }
  // Both outcomes, often enough to mean something.
  EXPECT_GT(found, 200);
  EXPECT_GT(none, 100);
}

}  // namespace
}  // namespace optivol

namespace optivol {
namespace {

// Each macrocell's value range is the minimum and maximum over exactly its
// vertices (kMacro + 1 per axis, clamped at the faces; widened by the halo
// and the overshoot for the cubic filters), by brute force over those
// vertices, on random samples whose dims are not multiples of kMacro (partial
// macrocells at the far faces), and one cell thick in x. Integer samples
// (int16 over its whole range, uint8) keep their ranges as 16-bit offsets
// (4 bytes per macrocell, not 8) that give the same floats exactly; with a
// halo or an overshoot, or for float samples, the ranges stay floats.
TEST(GridMarch, MacrocellRangesAreTheirVerticesExtremes) {
  std::mt19937 rng(5);
  struct Case {
    float lo, hi;  // the samples: uniform in [lo, hi], integers where compact is set
    std::optional<float> compact;
    int halo;
    float over;
  };
  const Case cases[] = {{-3, 7, std::nullopt, 0, 0.0f},
                        {-3, 7, std::nullopt, 1, 0.25f},
                        {-32768, 32767, compact_range_offset<int16_t>(), 0, 0.0f},
                        {0, 255, compact_range_offset<uint8_t>(), 0, 0.0f},
                        {0, 255, compact_range_offset<uint8_t>(), 1, 0.25f}};
  ASSERT_EQ(*compact_range_offset<int16_t>(), -32768.0f);
  ASSERT_EQ(*compact_range_offset<uint16_t>(), 0.0f);
  ASSERT_FALSE(compact_range_offset<float>().has_value());
  for (const std::array<int, 3> dims : {std::array<int, 3>{19, 11, 14}, std::array<int, 3>{2, 9, 5}}) {
    const int nx = dims[0], ny = dims[1], nz = dims[2];
    for (const Case& k : cases) {
      std::vector<float> v(size_t(nx) * ny * nz);
      std::uniform_real_distribution<float> u(k.lo, k.hi);
      for (float& x : v) x = k.compact ? std::round(u(rng)) : u(rng);
      const int halo = k.halo;
      const float over = k.over;
      const Macrocells mc(
          nx, ny, nz, [&](size_t i) { return v[i]; },
          [](size_t n, auto&& fn) {
            for (size_t c = 0; c < n; ++c) fn(c);
          },
          halo, over, k.compact);
      ASSERT_EQ(mc.mx(), (nx - 1 + kMacro - 1) / kMacro);
      const bool compact = k.compact && halo == 0;
      EXPECT_EQ(mc.compact(), compact);
      EXPECT_EQ(mc.range_bytes(), mc.size() * (compact ? 4 : 8));
      const RangeView r = mc.ranges();
      for (int c = 0; c < mc.mz(); ++c)
        for (int b = 0; b < mc.my(); ++b)
          for (int a = 0; a < mc.mx(); ++a) {
            float lo = 1e30f, hi = -1e30f;
            for (int kk = std::max(0, c * kMacro - halo); kk <= std::min(nz - 1, c * kMacro + kMacro + halo); ++kk)
              for (int j = std::max(0, b * kMacro - halo); j <= std::min(ny - 1, b * kMacro + kMacro + halo); ++j)
                for (int i = std::max(0, a * kMacro - halo); i <= std::min(nx - 1, a * kMacro + kMacro + halo); ++i) {
                  lo = std::min(lo, v[size_t(i) + size_t(nx) * (size_t(j) + size_t(ny) * size_t(kk))]);
                  hi = std::max(hi, v[size_t(i) + size_t(nx) * (size_t(j) + size_t(ny) * size_t(kk))]);
                }
            const size_t m = size_t(a) + size_t(mc.mx()) * (size_t(b) + size_t(mc.my()) * size_t(c));
            ASSERT_EQ(mc.lo(m), lo - over * (hi - lo)) << a << " " << b << " " << c;
            ASSERT_EQ(mc.hi(m), hi + over * (hi - lo)) << a << " " << b << " " << c;
            // The device view reads the same values.
            ASSERT_EQ(r.lo(m), mc.lo(m));
            ASSERT_EQ(r.hi(m), mc.hi(m));
          }
    }
  }
}

}  // namespace
}  // namespace optivol

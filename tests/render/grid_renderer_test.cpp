// Properties of the grid renderer as a whole: classification, early ray
// termination, empty-space skipping, determinism, step-size independence.
#include "optivol/render/grid_renderer.h"

#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <utility>
#include <vector>

#include "optivol/backend/cpu/simd.h"
#include "optivol/error.h"
#include "optivol/render/packet_grid.h"
#include "test_util.h"

namespace optivol {
namespace {

using test::blob_tf;
using test::exact_options;
using test::max_abs_diff;
using test::unit_volume;

// Writes round(f * scale + offset) of every sample of `f` as dtype t into
// `out` (dtype_size(t) bytes per sample): integer test volumes of a field.
void quantize(const Volume& f, DType t, float scale, float offset, uint8_t* out) {
  for (size_t i = 0; i < f.sample_count(); ++i) {
    const long q = std::lround(f.value_at(i) * scale + offset);
    if (t == DType::U8) out[i] = uint8_t(q);
    if (t == DType::I16) {
      const int16_t v = int16_t(q);
      std::memcpy(out + 2 * i, &v, 2);
    }
    if (t == DType::U16) {
      const uint16_t v = uint16_t(q);
      std::memcpy(out + 2 * i, &v, 2);
    }
  }
}

RenderOptions blob_options(int n = 24) {
  RenderOptions o = exact_options(n, n);
  o.threads = 0;
  o.background = {0.05f, 0.1f, 0.15f};
  return o;
}

TEST(Classification, PostClassificationResolvesASharpTransferFunctionPreDoesNot) {
  // f = z, sampled on a 3-point grid (z = 0, 0.5, 1); the TF is a narrow spike
  // of tau = 50 for f in [0.2, 0.3] and zero at every grid value. Along the ray
  // the optical depth is 50 * (0.1 + 0.05) = 7.5 (plateau 0.2..0.3 plus ramps
  // 0.15..0.2 and 0.3..0.35 at half weight), so alpha = 1 - e^-7.5.
  auto v = unit_volume(3, [](float, float, float z) { return z; });
  TransferFunction tf({{0.15f, 1, 1, 1, 0}, {0.2f, 1, 1, 1, 50}, {0.3f, 1, 1, 1, 50}, {0.35f, 1, 1, 1, 0}}, false);
  RenderOptions o = exact_options();
  o.step = 0.001f;
  const double truth = 1 - std::exp(-7.5);
  o.classify = "post";
  const Image post = render(*v, tf, test::axis_camera(), o);
  o.classify = "pre";
  const Image pre = render(*v, tf, test::axis_camera(), o);
  // Post: exact optical depth up to the step (second order, ds = 1e-3).
  EXPECT_NEAR(post.rgba[3], truth, 1e-4);
  // Pre: tau = 0 at all grid points, so the spike vanishes entirely.
  EXPECT_NEAR(pre.rgba[3], 0.0, 1e-7);
}

TEST(EarlyRayTermination, ErrorBoundedByThreshold) {
  // Stopping at T < eps drops ∫_rest T tau c + T(D) B and adds T_stop B instead;
  // the difference is at most T_stop * max(c_max, B) < eps * max(c_max, B),
  // with c_max = 1 here. tau is 5x the bench TF so that most rays terminate.
  auto v = unit_volume(33, test::blobs);
  std::vector<TfPoint> pts = blob_tf().points();
  for (TfPoint& p : pts) p.tau *= 5;
  const TransferFunction dense(pts, false);
  RenderOptions o = blob_options();
  RenderStats off_stats, on_stats;
  o.ert_threshold = 0;
  const Image ref = render(*v, dense, test::oblique_camera(), o, &off_stats);
  for (float eps : {1e-3f, 1e-2f, 0.1f}) {
    o.ert_threshold = eps;
    const Image img = render(*v, dense, test::oblique_camera(), o, &on_stats);
    EXPECT_LE(max_abs_diff(img, ref), eps * 1.0 + 1e-6) << "eps " << eps;
    EXPECT_LT(on_stats.samples, off_stats.samples) << "ERT should save samples";
  }
}

TEST(EmptySpaceSkipping, LeavesTheImageUnchangedAndSavesSamples) {
  // Skipped macrocells have tau = C = 0 everywhere, so each skipped segment
  // is exactly E = 0, T = 1: with the scalar kernel the image is bit-identical.
  // The SIMD kernel integrates the same segments but sums them in packets of
  // 16 that start where each run of macrocells starts, so there the images
  // agree to float rounding of the sums (a few ulps of values <= 1).
  auto v = unit_volume(40, test::blobs);
  for (bool simd : {false, true})
    for (const char* classify : {"post", "pre"})
      for (const char* order : {"front-to-back", "back-to-front"}) {
        RenderOptions o = blob_options();
        o.classify = classify;
        o.order = order;
        o.jitter = true;
        o.simd = simd;
        RenderStats with, without;
        o.empty_space_skipping = false;
        const Image a = render(*v, blob_tf(), test::oblique_camera(), o, &without);
        o.empty_space_skipping = true;
        const Image b = render(*v, blob_tf(), test::oblique_camera(), o, &with);
        EXPECT_LE(max_abs_diff(a, b), simd ? 1e-6 : 0.0) << classify << " " << order << " simd " << simd;
        EXPECT_LT(with.samples, without.samples) << classify << " " << order;
      }
}

// The packet kernel's walk (render/packet_grid.h, integrate_walk_packets):
// from the first non-empty macrocell its packets go straight on, each
// passed over where its samples all lie in empty macrocells, and hand the
// ray back to the macrocell walk's leaps in empty space at chessboard
// distance >= kPacketLeave. Two slabs along z with a gap of 10 macrocells
// between them (distances up to 5), in a column narrower than the image,
// so that rays leave and re-enter the walk, pass the column's side, or miss
// it; on float and uint8 samples, with and without early termination. The
// slabs and the column end at macrocell faces (voxel indices 4m), so that a
// sample with tau > 0 lies one step before an empty macrocell, and a packet
// there may start in empty space right after it (its front segment is not
// zero: the packet must not be passed over). The
// segments it adds lie in empty macrocells (E = 0, T = 1 exactly), so the
// image equals the one without skipping to the float rounding of the
// packets' sums (1e-6, as above), and the scalar kernel's to 1e-5
// (Simd.PacketKernelMatchesTheScalarKernel's bound).
TEST(EmptySpaceSkipping, ThePacketWalkLeavesAndReentersEmptySpaceExactly) {
  auto slabs = unit_volume(97, [](float x, float y, float z) {
    // Voxel indices: the column 36..59 in x and y, the slabs 20..31 and
    // 60..75 in z (the macrocells past 59, 31 and 75 empty).
    auto in = [](float u, int a, int b) { return std::lround(u * 96) >= a && std::lround(u * 96) <= b; };
    const bool column = in(x, 36, 59) && in(y, 36, 59);
    const bool slab = in(z, 20, 31) || in(z, 60, 75);
    return column && slab ? 0.5f + 0.5f * x : 0.0f;
  });
  GridGeometry g = slabs->geometry();
  auto bytes = std::make_shared<std::vector<uint8_t>>(slabs->sample_count());
  quantize(*slabs, DType::U8, 255, 0, bytes->data());
  const Volume u8(DType::U8, g, bytes->data(), bytes, "u8 slabs");
  const TransferFunction tf({{0.1f, 0, 0, 0, 0}, {0.5f, 1, 0.5f, 0.2f, 3}, {1, 0.2f, 0.6f, 1, 8}}, false);
  const TransferFunction tf8({{25.5f, 0, 0, 0, 0}, {127.5f, 1, 0.5f, 0.2f, 3}, {255, 0.2f, 0.6f, 1, 8}}, false);
  Camera along = test::axis_camera();
  along.parallel_scale = 0.3f;  // the column and the empty space around it
  // Steps of half a voxel (the default) and of 5 voxels, longer than a
  // macrocell (consecutive samples then skip macrocells, and a packet spans
  // both slabs).
  for (const Volume* v : {static_cast<const Volume*>(slabs.get()), &u8})
    for (const Camera& cam : {along, test::oblique_camera()})
      for (float ert : {0.0f, 1e-3f})
        for (float step : {0.0f, 5.0f / 96}) {
          RenderOptions o = blob_options(32);
          o.ert_threshold = ert;
          o.step = step;
          o.jitter = true;
          o.simd = true;
          const TransferFunction& t = v == &u8 ? tf8 : tf;
          RenderStats with, without;
          const Image walked = render(*v, t, cam, o, &with);
          o.empty_space_skipping = false;
          const Image all = render(*v, t, cam, o, &without);
          o.simd = false;
          const Image scalar = render(*v, t, cam, o);
          EXPECT_LE(max_abs_diff(walked, all), 1e-6) << v->source() << " ert " << ert;
          EXPECT_LE(max_abs_diff(walked, scalar), 1e-5) << v->source() << " ert " << ert;
          EXPECT_LT(with.samples, without.samples / 2) << v->source();
          // Light came through both slabs: the image is not the background.
          EXPECT_GT(max_abs_diff(walked, render(*unit_volume(2, [](float, float, float) { return 0.0f; }), t, cam, o)),
                    0.05);
        }
}

TEST(Determinism, SameImageForAnyThreadCountAndSeed) {
  auto v = unit_volume(33, test::blobs);
  RenderOptions o = blob_options(40);
  o.jitter = true;
  o.samples = 2;
  o.seed = 42;
  o.threads = 1;
  const Image one = render(*v, blob_tf(), test::oblique_camera(), o);
  for (int t : {2, 3, 8}) {
    o.threads = t;
    EXPECT_EQ(render(*v, blob_tf(), test::oblique_camera(), o).rgba, one.rgba) << t << " threads";
  }
  o.seed = 43;
  EXPECT_NE(render(*v, blob_tf(), test::oblique_camera(), o).rgba, one.rgba) << "the seed must matter";
}

TEST(StepSize, ImagesConvergeToTheSameLimit) {
  // exact is second order in ds for smooth media: successive differences of
  // the image at ds, ds/2, ds/4 shrink ~4x. riemann is first order but must
  // approach the same limit: its distance to exact at ds/8 is about
  // (tau ds / 2) * c ~ 20 * 0.0016 / 2 ~ 0.02 at most.
  auto v = unit_volume(33, test::blobs);
  RenderOptions o = blob_options(16);
  auto at = [&](const char* scheme, float step) {
    o.scheme = scheme;
    o.step = step;
    return render(*v, blob_tf(), test::oblique_camera(), o);
  };
  const float h = 0.0125f;
  const Image e1 = at("exact", h), e2 = at("exact", h / 2), e4 = at("exact", h / 4), e8 = at("exact", h / 8);
  const double d12 = max_abs_diff(e1, e2), d24 = max_abs_diff(e2, e4), d48 = max_abs_diff(e4, e8);
  EXPECT_LT(d24, d12 / 2.5);
  EXPECT_LT(d48, d24 / 2.5);
  const Image r8 = at("riemann", h / 8), r16 = at("riemann", h / 16);
  const double dr8 = max_abs_diff(r8, e8), dr16 = max_abs_diff(r16, e8);
  EXPECT_LT(dr8, 0.02);
  EXPECT_LT(dr16, 0.65 * dr8);  // first order: the gap to the limit halves
}

TEST(StepSize, PhysicalUnitsMakeTheImageIndependentOfGridResolution) {
  // The same field sampled on 33^3 and 65^3 grids renders the same image up to
  // the trilinear reconstruction error (~h^2 f''/8 ~ 1e-3 in value) because tau
  // is per world unit, not per sample.
  auto a = unit_volume(33, test::blobs), b = unit_volume(65, test::blobs);
  RenderOptions o = blob_options(16);
  o.step = 0.002f;
  EXPECT_LT(
      max_abs_diff(render(*a, blob_tf(), test::oblique_camera(), o), render(*b, blob_tf(), test::oblique_camera(), o)),
      0.03);
}

TEST(Simd, LaneReductions) {
  // sum, hmin and hmax reduce every lane, whatever its position: values are
  // small integers (exact in float), so the pairwise sum must equal the
  // serial one exactly.
  using PL = Lanes<V16f>;
  for (int hot = 0; hot < 16; ++hot) {
    V16f a;
    float serial = 0;
    for (int l = 0; l < 16; ++l) {
      a[l] = float((l * 5) % 16) - 4.0f;
      serial += a[l];
    }
    a[hot] = 1000.0f + float(hot);
    serial += a[hot] - (float((hot * 5) % 16) - 4.0f);
    EXPECT_EQ(PL::sum(a), serial);
    EXPECT_EQ(PL::hmax(a), 1000.0f + float(hot));
    a[hot] = -1000.0f - float(hot);
    EXPECT_EQ(PL::hmin(a), -1000.0f - float(hot));
  }
  // first_set: the lowest set lane of a mask (the packet where early
  // termination stops a ray), whatever the lanes above it; 16 for none.
  for (int first = 0; first < 16; ++first) {
    V16i m = PL::splat_i(0);
    m[first] = -1;
    for (int l = first + 1; l < 16; ++l) m[l] = (l * 7) % 3 == 0 ? -1 : 0;
    EXPECT_EQ(PL::first_set(m), first);
  }
  EXPECT_EQ(PL::first_set(PL::splat_i(0)), 16);
  // -inf (the kernel's stand-in for NaN and values below the TF) is a lane like any other.
  V16f b = PL::splat(0.5f);
  b[3] = -INFINITY;
  EXPECT_EQ(PL::hmin(b), -INFINITY);
  EXPECT_EQ(PL::hmax(b), 0.5f);
}

TEST(Simd, PacketKernelMatchesTheScalarKernel) {
  // The packet kernel evaluates the same formulas (the schemes' lanes
  // functions, the same exponentials, the transfer function's own pieces);
  // only the order of the compositing sums (per lane, then pairwise) and the
  // compiler's FMA contraction differ, ~1 ulp per operation, so images agree
  // to 1e-5 absolute over ~100 segments.
  auto f32 = unit_volume(37, test::blobs);
  GridGeometry g = f32->geometry();
  auto bytes = std::make_shared<std::vector<uint8_t>>(f32->sample_count());
  quantize(*f32, DType::U8, 255, 0, bytes->data());
  Volume u8(DType::U8, g, bytes->data(), bytes, "u8 blobs");
  // A TF with a step and narrow pieces, so that lanes fall in different pieces.
  TransferFunction steppy({{20, 0, 0, 0, 0}, {60, 1, 0, 0, 6}, {60, 0, 1, 0, 2}, {61, 0, 0, 1, 12}, {200, 1, 1, 1, 20}},
                          false);
  TransferFunction premul({{0.1f, 0, 0, 0, 0}, {0.5f, 0.5f, 2, 1, 0}, {1, 1, 1, 1, 10}}, true);
  // For float32 (the packet kernel's own type): 14 narrow pieces and a step
  // (each lane's piece picked from registers), and 25 pieces, so that a
  // packet's lanes span from one piece (broadcast) through a few (chosen by
  // comparisons) to more than 5 (gathered from the table).
  std::vector<TfPoint> narrow;
  for (int i = 0; i < 12; ++i) {
    const float x = 0.1f + 0.06f * float(i);
    narrow.push_back({x, float(i % 3) * 0.4f, float(i % 2), 0.5f, float((i * 7) % 11)});
    if (i == 5) narrow.push_back({x, 1, 1, 1, 18});  // a step at x
  }
  TransferFunction narrow_tf(narrow, false);
  // More than 16 pieces: the lanes' pieces found by comparisons or gathered
  // from the table instead of picked from registers (classify_lanes).
  std::vector<TfPoint> many;
  for (int i = 0; i < 24; ++i)
    many.push_back({0.1f + 0.035f * float(i), float(i % 4) * 0.3f, float(i % 2), 0.5f, float((i * 5) % 13)});
  TransferFunction many_tf(many, false);
  ASSERT_EQ(narrow_tf.view().piece_lanes != nullptr, true);
  ASSERT_EQ(many_tf.view().piece_lanes, nullptr);
  // 16-bit samples, converted in registers: int16 with negative values (the
  // sign extension) and uint16 above 32767 (no sign extension), each with the
  // steppy TF on its value axis.
  auto ints = [&](DType t, float scale, float offset) {
    auto bytes = std::make_shared<std::vector<uint8_t>>(2 * f32->sample_count());
    quantize(*f32, t, scale, offset, bytes->data());
    return Volume(t, g, bytes->data(), bytes, t == DType::I16 ? "i16 blobs" : "u16 blobs");
  };
  const Volume i16 = ints(DType::I16, 20000, -10000), u16 = ints(DType::U16, 25000, 40000);
  auto scaled = [](const TransferFunction& tf, float scale, float offset) {
    std::vector<TfPoint> pts = tf.points();
    for (TfPoint& q : pts) q.value = q.value * scale + offset;
    return TransferFunction(pts, tf.premultiplied());
  };
  // steppy is on u8's 0..255 axis: value/255 of the field, mapped as the samples are.
  const TransferFunction steppy_i16 = scaled(steppy, 20000.0f / 255, -10000);
  const TransferFunction steppy_u16 = scaled(steppy, 25000.0f / 255, 40000);
  struct Case {
    const Volume* v;
    const TransferFunction* tf;
    const char* scheme;
    float ert;
  };
  const TransferFunction bt = blob_tf();
  for (const Case& c : {Case{f32.get(), &bt, "exact", 1e-3f}, Case{f32.get(), &bt, "riemann", 0.0f},
                        Case{f32.get(), &premul, "taylor", 1e-2f}, Case{f32.get(), &narrow_tf, "exact", 0.0f},
                        Case{f32.get(), &narrow_tf, "riemann", 1e-3f}, Case{f32.get(), &many_tf, "exact", 0.0f},
                        Case{f32.get(), &many_tf, "exact", 1e-3f}, Case{&u8, &steppy, "exact", 1e-3f},
                        Case{&u8, &steppy, "taylor", 0.0f}, Case{&i16, &steppy_i16, "exact", 1e-3f},
                        Case{&i16, &steppy_i16, "riemann", 0.0f}, Case{&u16, &steppy_u16, "taylor", 1e-3f},
                        Case{&u16, &steppy_u16, "exact", 0.0f}}) {
    RenderOptions o = blob_options(32);
    o.scheme = c.scheme;
    o.ert_threshold = c.ert;
    o.jitter = true;
    o.samples = 2;
    o.simd = false;
    RenderStats s1, s2;
    const Image scalar = render(*c.v, *c.tf, test::oblique_camera(), o, &s1);
    o.simd = true;
    const Image packet = render(*c.v, *c.tf, test::oblique_camera(), o, &s2);
    EXPECT_LE(max_abs_diff(scalar, packet), 1e-5) << c.scheme << " " << c.v->source();
    EXPECT_GT(s2.samples, 0u);
    if (c.ert == 0) {
      // The same lattice: without skipping, both kernels take every sample.
      // (With skipping they take different ones: the packet kernel's walk
      // also reconstructs the samples of a packet that reaches into empty
      // macrocells, and passes over whole packets there: integrate_walk_packets.)
      o.empty_space_skipping = false;
      o.simd = false;
      const Image scalar_all = render(*c.v, *c.tf, test::oblique_camera(), o, &s1);
      o.simd = true;
      const Image packet_all = render(*c.v, *c.tf, test::oblique_camera(), o, &s2);
      EXPECT_LE(max_abs_diff(scalar_all, packet_all), 1e-5) << c.scheme << " " << c.v->source();
      EXPECT_EQ(s1.samples, s2.samples) << "same lattice, same samples";
    }
  }
}

TEST(Simd, ClassifyLanesEqualsTheTransferFunction) {
  // classify_lanes takes a TF of at most 16 pieces from registers (each lane's
  // piece counted from the breakpoints) and larger ones by comparisons or
  // gathers; both must pick piece_index's piece for every value, NaN, values
  // below, at and above each breakpoint and both sides of a step included,
  // and so equal the scalar evaluation: the same piece and the same
  // operations give the same bits (the register path against the other one
  // on the same TF, and each against TransferFunctionView::operator()).
  using PL = Lanes<V16f>;
  std::vector<TfPoint> pts = {
      {-2, 0.1f, 0.2f, 0.3f, 0},   {0, 1, 0, 0, 4},     {0, 0, 1, 0, 2},          {0.5f, 0, 0, 1, 8},
      {0.5f, 0.5f, 0.5f, 0.5f, 1}, {0.75f, 1, 1, 1, 3}, {3, 0.2f, 0.4f, 0.6f, 10}};
  // (Infinities are left out: data are finite, and inf times a constant
  // piece's zero slope is NaN or not as the compiler contracts the product.)
  std::vector<float> values = {NAN, -1e30f, 1e30f, -3e38f, 3e38f, -2.5f, 7};
  for (const TfPoint& q : pts)
    for (float v : {q.value, std::nextafter(q.value, -INFINITY), std::nextafter(q.value, INFINITY)})
      values.push_back(v);
  for (int i = 0; i < 400; ++i) values.push_back(-3 + 7 * float((i * 37) % 400) / 400);
  while (values.size() % 16) values.push_back(0.25f);
  for (bool premultiplied : {false, true}) {
    const TransferFunction tf(pts, premultiplied);
    const TransferFunctionView reg = tf.view();
    ASSERT_NE(reg.piece_lanes, nullptr);
    TransferFunctionView other = reg;
    other.piece_lanes = nullptr;
    for (size_t i = 0; i < values.size(); i += 16) {
      V16f v;
      for (int l = 0; l < 16; ++l) v[l] = values[i + size_t(l)];
      V16f tau_r, tau_o;
      Rgb3<V16f> C_r, C_o;
      classify_lanes(reg, v, tau_r, C_r);
      classify_lanes(other, v, tau_o, C_o);
      for (int l = 0; l < PL::width; ++l) {
        const Optical s = reg(v[l]);
        const float got[2][4] = {{tau_r[l], C_r.r[l], C_r.g[l], C_r.b[l]}, {tau_o[l], C_o.r[l], C_o.g[l], C_o.b[l]}};
        const float want[4] = {s.tau, s.C.x, s.C.y, s.C.z};
        for (const auto& g : got)
          for (int c = 0; c < 4; ++c) {
            if (std::isnan(want[c])) {
              EXPECT_TRUE(std::isnan(g[c])) << v[l];
            } else {
              EXPECT_EQ(g[c], want[c]) << "value " << v[l] << " channel " << c;
            }
          }
      }
    }
  }
}

// central_gradient_lanes (the packet kernel's on-the-fly central
// differences, read from the samples as stored) against GradientSource::at
// on the samples' float copy, at points spread over the whole grid and
// beyond its faces (cells clamped as GridView::cell clamps them), on grids
// down to 2 samples per axis (every corner on a face), and at packets wholly
// a sample or more inside every face (the interior form), for every sample type
// (int16 below zero, uint16 above 32767). The differences of integer
// samples are exact in both; what remains is the trilinear blend's roundings
// (~3 levels of a float ulp of the largest gradient), so 1e-5 of the largest
// gradient component bounds it. The samples lie between two pages without
// access: a read before the first or past the last sample would fault.
template <class T>
void central_lanes_case(int nx, int ny, int nz, int32_t lo, int32_t hi) {
  using PL = Lanes<V16f>;
  const long page = sysconf(_SC_PAGESIZE);
  const size_t n = size_t(nx) * size_t(ny) * size_t(nz), bytes = n * sizeof(T);
  const size_t span = (bytes + size_t(page) - 1) / size_t(page) * size_t(page);
  for (bool at_end : {true, false}) {
    void* base = mmap(nullptr, span + 2 * size_t(page), PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    ASSERT_NE(base, MAP_FAILED);
    uint8_t* first = static_cast<uint8_t*>(base) + page;
    ASSERT_EQ(mprotect(base, size_t(page), PROT_NONE), 0);
    ASSERT_EQ(mprotect(first + span, size_t(page), PROT_NONE), 0);
    T* data = reinterpret_cast<T*>(at_end ? first + span - bytes : first);
    std::vector<float> copy(n);
    uint32_t h = 12345;
    for (size_t i = 0; i < n; ++i) {
      h = h * 1664525u + 1013904223u;
      data[i] = T(lo + int32_t((h >> 8) % uint32_t(hi - lo + 1)));
      copy[i] = float(data[i]);
    }
    GridView<T> g;
    g.data = data;
    g.nx = nx, g.ny = ny, g.nz = nz;
    g.spacing = Vec3(0.5f, 1.25f, 2.0f);
    g.inv_spacing = Vec3(1 / 0.5f, 1 / 1.25f, 1 / 2.0f);
    GradientSource src;
    src.mode = GradientSource::Mode::OnTheFly;
    src.estimator = GradientEstimator::Central;
    src.grid.data = copy.data();
    src.grid.nx = nx, src.grid.ny = ny, src.grid.nz = nz;
    src.grid.spacing = g.spacing;
    src.grid.inv_spacing = g.inv_spacing;
    const float gmax = float(hi - lo) * 2.0f;  // the largest difference times the largest inverse spacing
    int checked = 0, inside = 0;
    for (int p = 0; p < 64; ++p) {
      V16f ux, uy, uz;
      for (int l = 0; l < 16; ++l) {
        h = h * 1664525u + 1013904223u;
        const float r[3] = {float((h >> 4) & 1023) / 1023, float((h >> 14) & 1023) / 1023,
                            float((h >> 22) & 1023) / 1023};
        // From half a sample before the first face to half past the last;
        // every fourth point exactly on a grid point. Where the grid has
        // room, the second half of the packets lie inside, every cell a
        // sample or more from each face (the interior form, without the
        // one-sided selects).
        if (p >= 32 && nx >= 4 && ny >= 4 && nz >= 4) {
          ux[l] = 1.0f + r[0] * float(nx - 4), uy[l] = 1.0f + r[1] * float(ny - 4), uz[l] = 1.0f + r[2] * float(nz - 4);
          ++inside;
        } else {
          ux[l] = -0.5f + r[0] * float(nx), uy[l] = -0.5f + r[1] * float(ny), uz[l] = -0.5f + r[2] * float(nz);
        }
        if (l % 4 == 0) ux[l] = std::round(ux[l]), uy[l] = std::round(uy[l]), uz[l] = std::round(uz[l]);
      }
      const CellLanes cells = cell_lanes(nx, ny, nz, ux, uy, uz);
      V16i m = PL::splat_i(-1);
      m[5] = 0;  // a lane off gives 0
      V16f gx, gy, gz;
      central_gradient_lanes(g, cells, m, g.inv_spacing, gx, gy, gz);
      for (int l = 0; l < 16; ++l) {
        const Vec3 want = l == 5 ? Vec3() : src.at(Vec3(ux[l], uy[l], uz[l]));
        EXPECT_NEAR(gx[l], want.x, 1e-5f * gmax)
            << nx << "x" << ny << "x" << nz << " at " << ux[l] << "," << uy[l] << "," << uz[l];
        EXPECT_NEAR(gy[l], want.y, 1e-5f * gmax);
        EXPECT_NEAR(gz[l], want.z, 1e-5f * gmax);
        ++checked;
      }
    }
    EXPECT_EQ(checked, 64 * 16);
    if (nx >= 4 && ny >= 4 && nz >= 4) {
      EXPECT_EQ(inside, 32 * 16);
    }
    munmap(base, span + 2 * size_t(page));
  }
}

TEST(Simd, CentralGradientLanesEqualOnTheFlyGradients) {
  for (auto d : {std::array<int, 3>{2, 2, 2}, {3, 2, 4}, {2, 5, 3}, {7, 6, 5}, {16, 3, 9}, {9, 12, 5}}) {
    central_lanes_case<uint8_t>(d[0], d[1], d[2], 0, 255);
    central_lanes_case<int16_t>(d[0], d[1], d[2], -20000, 20000);
    central_lanes_case<uint16_t>(d[0], d[1], d[2], 30000, 65535);
    central_lanes_case<float>(d[0], d[1], d[2], -1000, 1000);
  }
}

TEST(GridRenderer, AutoShadesLargeIntegerVolumesWithCentralDifferencesInLanes) {
  // Above the halves' limit (16 Mi samples) auto shades an integer volume
  // with central differences computed in lanes from the samples
  // (central_gradient_lanes) instead of building 4-byte codes: no gradient
  // memory, and the image is the scalar kernel's on-the-fly one (1e-5, as
  // Simd.PacketKernelMatchesTheScalarKernel). A float volume of that size
  // would keep the codes; below the limit the halves stay (the shaded
  // references).
  const int64_t nx = 256, ny = 256, nz = 257;
  ASSERT_GT(size_t(nx * ny * nz), kHalfGradientMaxSamples);
  auto bytes = std::make_shared<std::vector<uint8_t>>(size_t(nx * ny * nz));
  for (int64_t k = 0; k < nz; ++k)
    for (int64_t j = 0; j < ny; ++j)
      for (int64_t i = 0; i < nx; ++i) {
        const double x = double(i) / double(nx - 1) - 0.5, y = double(j) / double(ny - 1) - 0.45,
                     z = double(k) / double(nz - 1) - 0.55;
        const double r = std::sqrt(x * x + y * y + z * z);
        (*bytes)[size_t((k * ny + j) * nx + i)] = uint8_t(std::clamp(255.0 * (1 - 2.5 * r), 0.0, 255.0));
      }
  GridGeometry g;
  g.dims = {nx, ny, nz};
  g.spacing = Vec3(1.0f / 255, 1.0f / 255, 1.0f / 256);
  const Volume v(DType::U8, g, bytes->data(), bytes, "sphere u8");
  const TransferFunction tf({{40, 0, 0, 0, 0}, {90, 1, 0.7f, 0.4f, 20}, {255, 1, 1, 1, 40}}, false);
  RenderOptions o = blob_options(24);
  o.shading = "blinn-phong";
  o.lights = {"headlight"};
  RenderStats auto_stats, fly_stats;
  const Image lanes = render(v, tf, test::oblique_camera(), o, &auto_stats);
  EXPECT_EQ(auto_stats.gradient_bytes, 0u) << "no gradient volume";
  o.simd = false;
  o.gradient_storage = GradientStorage::OnTheFly;
  const Image scalar = render(v, tf, test::oblique_camera(), o, &fly_stats);
  EXPECT_LE(max_abs_diff(lanes, scalar), 1e-5);
  float peak = 0;
  for (float c : lanes.rgba) peak = std::max(peak, c);
  EXPECT_GT(peak, 0.3f) << "the sphere is in the image";
  o.simd = true;
  o.gradient_storage = GradientStorage::Compact;
  RenderStats compact_stats;
  render(v, tf, test::oblique_camera(), o, &compact_stats);
  EXPECT_EQ(compact_stats.gradient_bytes, 4u * size_t(nx * ny * nz)) << "asked for, the codes are built";
}

TEST(GridRenderer, CellGradientShadesOnThePacketKernelAsOnTheScalarOne) {
  // --gradient cell: the derivative of the trilinear reconstruction
  // (field/gradient.h, cell_gradient), which the packet kernel takes from the
  // corners it loads for the value (cell_gradient_lanes: no gradient memory,
  // no load of its own). For every sample type, with a headlight and a point
  // light (whose direction varies per sample), the image equals the scalar
  // kernel's within Simd.PacketKernelMatchesTheScalarKernel's 1e-5; it is
  // not the central-difference image (the estimator changed, by more than
  // 1e-3 somewhere), and no gradient volume is built. With empty-space
  // skipping the two kernels take different samples (the packet kernel
  // reconstructs whole packets that reach into empty macrocells), which
  // shows that the packet kernel ran.
  auto f32 = unit_volume(37, test::blobs);
  const GridGeometry g = f32->geometry();
  auto ints = [&](DType t, float scale, float offset) {
    auto bytes = std::make_shared<std::vector<uint8_t>>(dtype_size(t) * f32->sample_count());
    quantize(*f32, t, scale, offset, bytes->data());
    return Volume(t, g, bytes->data(), bytes, std::string(dtype_name(t)) + " blobs");
  };
  const Volume u8 = ints(DType::U8, 255, 0), i16 = ints(DType::I16, 20000, -10000),
               u16 = ints(DType::U16, 25000, 40000);
  auto tf_for = [](float scale, float offset) {
    return TransferFunction({{0.2f * scale + offset, 0, 0, 0, 0},
                             {0.45f * scale + offset, 1, 0.6f, 0.3f, 8},
                             {0.9f * scale + offset, 1, 1, 1, 30}},
                            false);
  };
  struct Case {
    const Volume* v;
    TransferFunction tf;
  };
  for (const Case& c : {Case{f32.get(), tf_for(1, 0)}, Case{&u8, tf_for(255, 0)}, Case{&i16, tf_for(20000, -10000)},
                        Case{&u16, tf_for(25000, 40000)}}) {
    RenderOptions o = blob_options(32);
    o.shading = "blinn-phong";
    o.lights = {"headlight", "point:1.5,2,0.5:0.7"};
    o.gradient = "cell";
    o.simd = false;
    RenderStats scalar_stats, packet_stats;
    const Image scalar = render(*c.v, c.tf, test::oblique_camera(), o, &scalar_stats);
    o.simd = true;
    const Image packet = render(*c.v, c.tf, test::oblique_camera(), o, &packet_stats);
    EXPECT_LE(max_abs_diff(scalar, packet), 1e-5) << c.v->source();
    EXPECT_EQ(packet_stats.gradient_bytes, 0u) << c.v->source();
    EXPECT_NE(packet_stats.samples, scalar_stats.samples) << "the packet kernel ran: " << c.v->source();
    o.gradient = "central";
    const Image central = render(*c.v, c.tf, test::oblique_camera(), o);
    EXPECT_GT(max_abs_diff(central, packet), 1e-3) << c.v->source();
  }
}

// The packet kernel's integer loads are wider than a sample (a 32-bit word
// per x-pair), and 8-bit volumes are clamped so that none reads past the
// samples' last byte. Checked by placing each volume's samples so that they
// end where a page without access begins: a load past the end would fault.
// The camera looks into the last corner cell, where the clamp applies; the
// images equal the scalar kernel's (1e-5, as above), unshaded and shaded.
TEST(Simd, IntegerLoadsStopAtTheSamplesEnd) {
  const long page = sysconf(_SC_PAGESIZE);
  auto f32 = unit_volume(21, test::blobs);
  const GridGeometry g = f32->geometry();
  Camera cam;
  cam.position = Vec3(2.2f, 2.0f, 2.4f);
  cam.focal_point = Vec3(1, 1, 1);  // the last corner in the image centre
  cam.view_up = Vec3(0, 1, 0);
  cam.view_angle = 40;
  for (DType t : {DType::U8, DType::I16, DType::U16}) {
    const size_t n = f32->sample_count(), bytes = n * dtype_size(t);
    const size_t span = (bytes + size_t(page) - 1) / size_t(page) * size_t(page);
    void* base = mmap(nullptr, span + size_t(page), PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    ASSERT_NE(base, MAP_FAILED);
    std::shared_ptr<void> keep(base, [span, page](void* p) { munmap(p, span + size_t(page)); });
    uint8_t* end = static_cast<uint8_t*>(base) + span;
    ASSERT_EQ(mprotect(end, size_t(page), PROT_NONE), 0);
    uint8_t* data = end - bytes;
    quantize(*f32, t, 255, 0, data);
    const Volume v(t, g, data, keep, "guarded");
    // Every value visible (no empty space), so rays sample the corner cell.
    const TransferFunction tf({{0, 0.2f, 0.5f, 1, 1}, {255, 1, 0.8f, 0.2f, 30}}, false);
    for (const char* shading : {"none", "blinn-phong", "compact", "on-the-fly"}) {
      RenderOptions o = blob_options(33);
      o.shading = std::string(shading) == "none" ? "none" : "blinn-phong";
      if (std::string(shading) == "compact") o.gradient_storage = GradientStorage::Compact;
      if (std::string(shading) == "on-the-fly") o.gradient_storage = GradientStorage::OnTheFly;
      o.lights = {"headlight"};
      o.ert_threshold = 0;
      o.simd = false;
      const Image scalar = render(v, tf, cam, o);
      o.simd = true;
      const Image packet = render(v, tf, cam, o);
      EXPECT_LE(max_abs_diff(scalar, packet), 1e-5) << dtype_name(t) << " " << shading;
      EXPECT_GT(packet.rgba[4 * size_t(16 * 33 + 16) + 3], 0.5f) << "the corner is opaque in the image centre";
    }
  }
}

// A rescaled volume (values a s + b of stored uint8 s) renders as the float
// volume of its values: the TF and isovalues fold onto the stored axis for
// a > 0 (a = 2, b = 10: the mapped breakpoints are exact, and the gradients
// are exactly 1/a of the data's, the same directions), and the other frames
// (a 2D TF... here boundary presence, and a negative slope) render the float
// copy. Bound 1e-5: float rounding of sample values a s + b against s.
TEST(GridRenderer, RescaledVolumesRenderAsTheirValues) {
  auto f32 = unit_volume(29, test::blobs);
  auto bytes = std::make_shared<std::vector<uint8_t>>(f32->sample_count());
  quantize(*f32, DType::U8, 255, 0, bytes->data());
  for (const auto& [a, b] : {std::pair<double, double>{2, 10}, {-0.5, 200}}) {
    auto stored = std::make_shared<Volume>(DType::U8, f32->geometry(), bytes->data(), bytes, "rescaled");
    stored->set_rescale(a, b);
    auto values = std::make_shared<std::vector<float>>(bytes->size());
    for (size_t i = 0; i < bytes->size(); ++i) (*values)[i] = float(a * (*bytes)[i] + b);
    auto data = make_float_volume(f32->geometry(), values, "values");
    EXPECT_EQ(stored->value_at(1234), (*values)[1234]);
    const float lo = float(a > 0 ? b + a * 60 : b + a * 200), hi = float(a > 0 ? b + a * 200 : b + a * 60);
    const TransferFunction tf({{lo, 0.2f, 0.5f, 1, 0}, {0.5f * (lo + hi), 1, 0.4f, 0.2f, 8}, {hi, 1, 1, 1, 30}}, false);
    struct Frame {
      const char* name;
      std::function<void(RenderOptions&)> set;
    };
    const std::vector<Frame> frames = {{"unshaded", [](RenderOptions&) {}},
                                       {"blinn-phong", [](RenderOptions& o) { o.shading = "blinn-phong"; }},
                                       {"isosurface", [&](RenderOptions& o) { o.isovalues = {float(b + a * 120)}; }},
                                       {"presence", [](RenderOptions& o) {
                                          o.shading = "blinn-phong";
                                          o.presence = "boundary";
                                        }}};
    for (const Frame& fr : frames) {
      RenderOptions o = blob_options(24);
      o.lights = {"headlight"};
      fr.set(o);
      const Image want = render(*data, tf, test::oblique_camera(), o);
      const Image got = render(*stored, tf, test::oblique_camera(), o);
      EXPECT_LE(max_abs_diff(want, got), 1e-5) << fr.name << " slope " << a;
      EXPECT_GT(max_abs_diff(want, Image(24, 24)), 0.05) << "something is visible";
    }
  }
}

TEST(Camera, PixelCentresAndOrientation) {
  Camera c;
  c.position = Vec3(0, 0, 5);
  c.focal_point = Vec3(0, 0, 0);
  c.view_up = Vec3(0, 1, 0);
  c.view_angle = 90;  // tan(45°) = 1: NDC maps to unit slopes
  const CameraView v = c.view();
  const Ray top_left = v.ray(0, 0, 2, 2);
  // Pixel (0,0) centre at NDC (-1/2, +1/2): left and up (row 0 is the top).
  EXPECT_NEAR(top_left.d.x / -top_left.d.z, -0.5, 1e-6);
  EXPECT_NEAR(top_left.d.y / -top_left.d.z, 0.5, 1e-6);
  c.parallel_scale = 2;
  const Ray o = c.view().ray(3, 0, 4, 2);  // aspect 2: x spans [-4, 4]
  EXPECT_NEAR(o.o.x, 4 * (2 * 3.5 / 4 - 1), 1e-5);
  EXPECT_NEAR(o.o.y, 2 * 0.5, 1e-5);
  EXPECT_NEAR(o.d.z, -1, 1e-6);
}

TEST(Options, InvalidValuesAreErrorsNamingTheOption) {
  auto v = unit_volume(3, [](float, float, float) { return 0.f; });
  RenderOptions o = exact_options();
  // Decoded where it is set (optivol/modes.h), naming the key and the value.
  try {
    o.scheme = "simpson";
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("simpson"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("scheme"), std::string::npos);
  }
  // A mesh scheme on a grid: refused by the grid renderer.
  o = exact_options();
  o.scheme = "gauss";
  EXPECT_THROW(render(*v, blob_tf(), test::axis_camera(), o), Error);
  o = exact_options();
  o.step = 1e-12f;
  EXPECT_THROW(render(*v, blob_tf(), test::axis_camera(), o), Error);
}

}  // namespace
}  // namespace optivol

namespace optivol {
namespace {

// The empty-space mask is a per-TF product: built on the first frame with a
// TF (in parallel), reused while the TF's content is unchanged (another
// TransferFunction object with the same points included), rebuilt when it
// changes, and the image is the same either way. So a frame with an
// unchanged TF does nothing that grows with the volume (issue 13); the
// isosurface mask is keyed by the isovalues the same way.
TEST(GridRenderer, EmptySpaceMaskIsBuiltOncePerTf) {
  const GridRenderer r(test::unit_volume(33, [](float x, float y, float z) { return test::blobs(x, y, z); }));
  RenderOptions o;
  o.width = o.height = 16;
  o.threads = 2;
  RenderStats st;
  const TransferFunction tf = test::blob_tf();
  const Image first = r.render(tf, test::oblique_camera(), o, &st);
  EXPECT_EQ(st.empty_space_builds, 1u);
  const Image again = r.render(TransferFunction(tf.points(), false), test::oblique_camera(), o, &st);
  EXPECT_EQ(st.empty_space_builds, 0u);
  EXPECT_EQ(test::max_abs_diff(first, again), 0.0);
  // A TF that empties more of the volume: a new mask, and the new image.
  const TransferFunction sparse({{0, 0, 0, 0, 0}, {0.7f, 0, 0, 0, 0}, {1, 1, 1, 1, 20}}, false);
  const Image other = r.render(sparse, test::oblique_camera(), o, &st);
  EXPECT_EQ(st.empty_space_builds, 1u);
  o.empty_space_skipping = false;
  EXPECT_LT(test::max_abs_diff(r.render(sparse, test::oblique_camera(), o), other), 1e-6);  // skipping is exact
  o.empty_space_skipping = true;
  EXPECT_GT(test::max_abs_diff(other, first), 0.01);
  // Back to the first TF: still cached.
  r.render(tf, test::oblique_camera(), o, &st);
  EXPECT_EQ(st.empty_space_builds, 0u);
  o.isovalues = {0.5f};
  r.render(tf, test::oblique_camera(), o, &st);
  EXPECT_EQ(st.empty_space_builds, 1u);
  r.render(tf, test::oblique_camera(), o, &st);
  EXPECT_EQ(st.empty_space_builds, 0u);
}

}  // namespace
}  // namespace optivol

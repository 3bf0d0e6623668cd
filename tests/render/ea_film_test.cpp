// Emission-absorption on the film's tile loop (backend/cpu/tiles.h,
// render/film.h, render/passes.h): the jitter stream kept, the progressive
// film's mean and standard error, the stopping rules, and several samples per
// pixel on meshes (a box filter over the pixel).
#include <gtest/gtest.h>

#include <cmath>
#include <csignal>

#include "optivol/core/rng.h"
#include "optivol/core/sampler.h"
#include "optivol/error.h"
#include "optivol/field/tetrahedralize.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/render/mesh_renderer.h"
#include "optivol/render/passes.h"
#include "optivol/util/interrupt.h"
#include "test_util.h"

namespace optivol {
namespace {

using test::top_camera;
// Orthographic, oblique: the cube's silhouette crosses pixels at slants.
Camera oblique_camera() {
  Camera c;
  c.position = Vec3(2.6f, 1.9f, 3.1f);
  c.focal_point = Vec3(0.5f, 0.5f, 0.5f);
  c.view_up = Vec3(0, 1, 0);
  c.parallel_scale = 0.95f;
  return c;
}
std::shared_ptr<Volume> blob_volume(int n) {
  return test::unit_volume(n, [](float x, float y, float z) { return 0.4f + 0.6f * test::blobs(x, y, z); });
}
const TransferFunction& blob_tf() {
  static const TransferFunction tf({{0, 0.2f, 0.4f, 0.9f, 1}, {0.5f, 0.9f, 0.6f, 0.2f, 4}, {1, 1, 1, 1, 12}}, false);
  return tf;
}

struct Rendered {
  Image mean, se;
  RenderStats st;
};
template <class R>
Rendered render(const R& r, const Camera& cam, const RenderOptions& o) {
  Rendered out;
  r.render_into(out.mean, blob_tf(), cam, o, &out.st);
  if (out.st.error_image) out.se = *out.st.error_image;
  return out;
}

// The emission-absorption stream's first draw is the ray-start jitter that
// grid images have always used (so their regression references hold), and
// the stream goes on as a sampler: its later draws are not that value again.
TEST(Sampler, JitterStreamStartsWithTheEmissionJitter) {
  for (uint64_t pixel : {0ull, 7ull, 123456789ull})
    for (uint64_t s : {0ull, 1ull, 65535ull})
      for (uint64_t seed : {0ull, 42ull}) {
        Sampler smp = Sampler::jitter_stream(pixel, s, seed);
        const float first = smp.next();
        EXPECT_EQ(first, uniform01(pixel, s, seed));
        EXPECT_NE(smp.next(), first);
      }
}

// A fixed sample count is one pass into the image; the progressive film
// (asked for by the error image) takes the same samples pass by pass, so
// the two means agree to float rounding of the running mean (a few ulps of
// values below 2: 1e-5).
TEST(EaFilm, ProgressiveFilmTakesTheSameSamples) {
  const auto v = blob_volume(16);
  RenderOptions o;
  o.width = o.height = 24;
  o.samples = 6;
  o.step = 0.04f;  // coarse: the jitter changes each sample
  o.threads = 2;
  const Rendered fixed = render(GridRenderer(v), top_camera(), o);
  o.error_image = true;
  const Rendered prog = render(GridRenderer(v), top_camera(), o);
  EXPECT_EQ(fixed.st.samples_per_pixel, 6);
  EXPECT_EQ(prog.st.samples_per_pixel, 6);
  EXPECT_EQ(prog.mean.samples_per_pixel, 6);
  double worst = 0, se_sum = 0;
  for (size_t i = 0; i < fixed.mean.rgba.size(); ++i)
    worst = std::fmax(worst, std::fabs(fixed.mean.rgba[i] - prog.mean.rgba[i]));
  for (size_t i = 0; i < prog.se.rgba.size(); i += 4) se_sum += prog.se.rgba[i];
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(se_sum, 0.0);  // the jitter is sampled: some pixel varies
}

// The emission-absorption error image matches the spread of independent
// runs: over K seeds, the empirical variance of each pixel's mean, summed
// over pixels, against the sum of the predicted se^2. E[ratio] = 1; with
// ~600 varying pixels x (K - 1) = 7 degrees of freedom the ratio's relative
// spread is about sqrt(2 / 4200) = 2.2% for these bounded samples (jittered
// Riemann sums); 10% is 4.5 of those.
TEST(EaFilm, StandardErrorMatchesSpread) {
  const auto v = blob_volume(16);
  test::SpreadRatio spread;
  for (int k = 0; k < 8; ++k) {
    RenderOptions o;
    o.width = o.height = 32;
    o.samples = 8;
    o.step = 0.05f;
    o.scheme = "riemann";
    o.error_image = true;
    o.seed = uint64_t(500 + k);
    o.threads = 2;
    const Rendered r = render(GridRenderer(v), top_camera(), o);
    spread.add(r.mean, r.se, 0);
  }
  ASSERT_GT(spread.predicted(), 0.0);
  EXPECT_NEAR(spread.ratio(), 1.0, 0.10);
}

// --target-error stops at whole passes once the film's error is reached (from
// 8 samples per pixel on), a tighter target later. The targets are set from
// the error e8 of 8 samples per pixel: e8 itself stops at 8; e8 / 2 needs
// about 4x the samples (the error falls as 1/sqrt(n)).
TEST(EaFilm, TargetErrorStops) {
  const auto v = blob_volume(16);
  RenderOptions o;
  o.width = o.height = 24;
  o.step = 0.05f;
  o.threads = 2;
  o.samples = 8;
  o.error_image = true;
  const double e8 = render(GridRenderer(v), top_camera(), o).st.std_error;
  ASSERT_GT(e8, 0.0);
  o.samples = 1;
  o.error_image = false;
  o.target_error = float(e8 * 1.001);
  const Rendered loose = render(GridRenderer(v), top_camera(), o);
  EXPECT_EQ(loose.st.samples_per_pixel, 8);
  o.target_error = float(e8 / 2);
  const Rendered tight = render(GridRenderer(v), top_camera(), o);
  EXPECT_LE(tight.st.std_error, e8 / 2);
  EXPECT_GE(tight.st.samples_per_pixel, 20);
  EXPECT_LE(tight.st.samples_per_pixel, 64);
  EXPECT_EQ(tight.mean.samples_per_pixel, tight.st.samples_per_pixel);
}

// Meshes with several samples per pixel: points jittered uniformly in the
// pixel, so the film's mean estimates the pixel's box-filtered image. The
// reference is the same mesh rendered at 8x the resolution through pixel
// centres (one sample each) and averaged over 8 x 8 sub-pixels: a midpoint
// rule of the same box integral, whose error is far below the 64-sample
// film's at the silhouette's pixels. Tested as a chi^2 over 4 x 4 blocks of
// pixels (their means near normal by the CLT) with the film's own standard
// errors; E = k, sd = sqrt(2k), bound k + 5 sqrt(2k). Through pixel centres
// only (no jitter) the film would report no error and fail the chi^2; the
// antialiased image also differs from the one-sample image by more than
// 5 standard errors somewhere (the silhouette; 256 pixels of noise alone
// stay below 4), so the jitter is real.
TEST(MeshEa, SamplesAreABoxFilterOverThePixel) {
  const auto v = blob_volume(6);
  const auto mesh = tetrahedralize(*v, GridSplit::Kuhn6);
  const MeshRenderer r(mesh);
  const int size = 16, ss = 8;
  RenderOptions o;
  o.width = o.height = size;
  o.samples = 64;
  o.error_image = true;
  o.threads = 2;
  const Rendered film = render(r, oblique_camera(), o);
  EXPECT_EQ(film.st.samples_per_pixel, 64);
  RenderOptions fine;
  fine.width = fine.height = size * ss;
  fine.threads = 2;
  const Rendered ref = render(r, oblique_camera(), fine);
  RenderOptions one = fine;
  one.width = one.height = size;
  const Rendered centre = render(r, oblique_camera(), one);
  for (int c = 0; c < 4; ++c) {
    double x2 = 0, worst_z = 0;
    int k = 0;
    for (int by = 0; by < size; by += 4)
      for (int bx = 0; bx < size; bx += 4) {
        double m = 0, var = 0, ref_m = 0;
        for (int y = by; y < by + 4; ++y)
          for (int x = bx; x < bx + 4; ++x) {
            m += film.mean.pixel(x, y)[c] / 16.0;
            const double se = c < 3 ? film.se.pixel(x, y)[c] : film.se.pixel(x, y)[3];
            var += se * se / 256.0;
            for (int j = 0; j < ss; ++j)
              for (int i = 0; i < ss; ++i) ref_m += ref.mean.pixel(x * ss + i, y * ss + j)[c] / (16.0 * ss * ss);
          }
        if (var == 0 && m == ref_m) continue;  // empty blocks: background both ways
        x2 += (m - ref_m) * (m - ref_m) / var;
        ++k;
      }
    ASSERT_GT(k, 4) << "channel " << c;
    EXPECT_LT(x2, double(k) + 5.0 * std::sqrt(2.0 * k)) << "channel " << c << ", " << k << " blocks";
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const double se = film.se.pixel(x, y)[c < 3 ? c : 3];
        if (se > 0) worst_z = std::fmax(worst_z, std::fabs(film.mean.pixel(x, y)[c] - centre.mean.pixel(x, y)[c]) / se);
      }
    EXPECT_GT(worst_z, 5.0) << "channel " << c;
  }
}

// Deterministic per (pixel, sample, seed) on meshes too: the same image on 1
// and 2 threads; one sample per pixel stays the pixel centre (no error).
TEST(MeshEa, SameImageOnAnyThreadCount) {
  const auto v = blob_volume(6);
  const auto mesh = tetrahedralize(*v, GridSplit::Kuhn6);
  const MeshRenderer r(mesh);
  RenderOptions o;
  o.width = o.height = 20;
  o.samples = 5;
  o.threads = 1;
  const Rendered a = render(r, oblique_camera(), o);
  o.threads = 2;
  const Rendered b = render(r, oblique_camera(), o);
  EXPECT_EQ(a.mean.rgba, b.mean.rgba);
  o.samples = 1;
  o.error_image = true;
  const Rendered c = render(r, oblique_camera(), o);
  for (size_t i = 0; i < c.se.rgba.size(); i += 4) EXPECT_EQ(c.se.rgba[i], 0.0f);
  RenderOptions proj = o;
  proj.method = "projected";
  proj.error_image = false;
  proj.samples = 4;
  EXPECT_THROW(r.render(blob_tf(), oblique_camera(), proj), Error);
}

// Interruption (util/interrupt.h; the CLI end to end:
// Cli.InterruptedRendersKeepTheLastWholePassOrNothing). The passes stop at
// the last whole one: a pass during which the signal comes leaves the film
// as it was, so after a signal in pass 3 the film holds exactly passes 0-2
// (three samples of 1 per pixel, mean 1, r.spp 3). A frame begun after the
// signal renders no tile: a non-progressive one comes back with 0 samples
// per pixel (nothing to keep), a progressive one (the path tracer) with 0
// passes; with the flag cleared the same renderers give whole images.
TEST(Interrupt, PassesKeepTheLastWholePassAndCutFramesAreMarked) {
  Film film(4, 3);
  StopRules rules;
  rules.max_samples = 10;
  const PassResult r = run_passes(film, rules, [&](uint32_t s) {
    if (s == 3) set_interrupt(SIGINT);
    if (interrupted()) return;  // a cut pass adds nothing (StagedPass)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 4; ++x) film.add(x, y, Film::Value(1.0f));
  });
  set_interrupt(0);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.spp, 3u);
  EXPECT_EQ(film.count(2, 1), 3u);
  EXPECT_EQ(film.mean(2, 1)[0], 1.0f);

  const auto v = test::unit_volume(9, test::blobs);
  const GridRenderer grid(v);
  RenderOptions ea = test::exact_options(16, 16);
  RenderOptions path = ea;
  path.estimator = "path";
  path.samples = 4;
  path.lights = {"directional:0,0,-1:1"};
  for (const RenderOptions* o : {&ea, &path}) {
    set_interrupt(SIGTERM);
    Image img;
    grid.render_into(img, test::blob_tf(), test::oblique_camera(), *o, nullptr);
    set_interrupt(0);
    EXPECT_EQ(img.samples_per_pixel, 0) << o->estimator.name();
    grid.render_into(img, test::blob_tf(), test::oblique_camera(), *o, nullptr);
    EXPECT_EQ(img.samples_per_pixel, o == &ea ? 1 : 4) << o->estimator.name();
  }
}

}  // namespace
}  // namespace optivol

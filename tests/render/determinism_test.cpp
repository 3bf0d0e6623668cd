// Determinism (issue 15, part 4): a render depends on its seed, never on the
// threads. Every sample's stream is keyed by (pixel, sample, seed) and every
// pixel's sum is taken in sample order by one thread (backend/cpu/tiles.h),
// the per-frame tables (masks, gradients, majorants, pre-integration) are
// built by disjoint writes, so each estimator's image must be the same bytes
// on 1, 2 and 8 threads: compared here by a hash of the RGBA floats (and
// byte for byte on a mismatch's first pixel).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "optivol/field/tetrahedralize.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/render/mesh_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

uint64_t fnv1a(const Image& img) {
  uint64_t h = 1469598103934665603ull;
  const auto* p = reinterpret_cast<const unsigned char*>(img.rgba.data());
  for (size_t i = 0; i < img.rgba.size() * sizeof(float); ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

TEST(Determinism, EveryEstimatorGivesTheSameBytesOnAnyThreadCount) {
  const auto v = test::unit_volume(33, test::blobs);
  const auto mesh = tetrahedralize(*test::unit_volume(9, test::blobs), GridSplit::Kuhn6);
  const GridRenderer grid(v);
  const MeshRenderer tets(mesh);
  const TransferFunction tf = test::blob_tf();
  const Camera cam = test::oblique_camera();
  struct Case {
    std::string name;
    bool mesh;
    std::function<void(RenderOptions&)> set;
  };
  const std::vector<Case> cases = {
      {"grid emission", false, [](RenderOptions&) {}},
      {"grid emission, 4 jittered samples", false, [](RenderOptions& o) { o.samples = 4; }},
      {"grid shaded with shadows", false,
       [](RenderOptions& o) {
         o.shading = "blinn-phong";
         o.shadows = true;
       }},
      {"grid isosurfaces", false,
       [](RenderOptions& o) {
         o.isovalues = {0.3f, 0.6f};
         o.iso_opacity = 0.5f;
         o.shading = "lambert";
       }},
      {"grid refraction", false,
       [](RenderOptions& o) {
         o.refraction = "snell";
         o.isovalues = {0.3f};
         o.refraction_indices = {1.0f, 1.4f};
       }},
      {"grid mip", false, [](RenderOptions& o) { o.estimator = "mip"; }},
      {"grid average", false, [](RenderOptions& o) { o.estimator = "average"; }},
      {"grid single scattering", false,
       [](RenderOptions& o) {
         o.estimator = "single";
         o.samples = 4;
         o.lights = {"directional:0.5,0.3,1:12"};  // toward the camera's side (radiance ~ I / 4 pi)
       }},
      {"grid path", false,
       [](RenderOptions& o) {
         o.estimator = "path";
         o.samples = 4;
         o.lights = {"directional:0,0,-1:1"};
       }},
      {"grid time-limited film", false,
       [](RenderOptions& o) {
         o.samples = 3;
         o.error_image = true;
       }},
      {"mesh raycast", true, [](RenderOptions&) {}},
      {"mesh projected", true, [](RenderOptions& o) { o.method = "projected"; }},
      {"mesh shaded preintegrated", true,
       [](RenderOptions& o) {
         o.scheme = "preintegrated";
         o.shading = "lambert";
       }},
      {"mesh single scattering", true,
       [](RenderOptions& o) {
         o.estimator = "single";
         o.samples = 4;
         o.lights = {"directional:0.5,0.3,1:12"};
       }},
      {"mesh phase shading with shadows", true,
       [](RenderOptions& o) {
         o.shading = "hg";
         o.g = 0.4f;
         o.shadows = true;
         o.lights = {"directional:1,-0.4,-0.5:2"};
       }},
      {"mesh path", true,
       [](RenderOptions& o) {
         o.estimator = "path";
         o.samples = 4;
         o.lights = {"directional:0,0,-1:1"};
       }},
  };
  for (const Case& c : cases) {
    uint64_t first = 0;
    Image ref;
    for (int threads : {1, 2, 8}) {
      RenderOptions o;
      o.width = 40;
      o.height = 32;
      o.seed = 11;
      o.threads = threads;
      c.set(o);
      const Image img = c.mesh ? tets.render(tf, cam, o) : grid.render(tf, cam, o);
      const uint64_t h = fnv1a(img);
      if (threads == 1) {
        first = h;
        ref = img;
        float lit = 0;
        for (size_t i = 0; i < img.rgba.size(); ++i) lit = std::fmax(lit, img.rgba[i] * float(i % 4 != 3));
        EXPECT_GT(lit, 0.05f) << c.name << ": the medium is seen (not a blank image, trivially the same)";
        continue;
      }
      EXPECT_EQ(h, first) << c.name << " on " << threads << " threads";
      if (h != first)
        for (size_t i = 0; i < img.rgba.size(); ++i)
          if (std::memcmp(&img.rgba[i], &ref.rgba[i], sizeof(float)) != 0) {
            ADD_FAILURE() << c.name << ": first difference at float " << i << ": " << img.rgba[i] << " vs "
                          << ref.rgba[i];
            break;
          }
    }
  }
}

}  // namespace
}  // namespace optivol

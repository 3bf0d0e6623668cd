// Crop boxes and clip planes (core/clip.h, --crop, --clip-plane): the data
// outside the region is not there, for the emission estimators on grids
// (packet and scalar kernels, any placement) and meshes (cut exactly), and
// for the projections, projected tetrahedra and refraction; against the
// closed form of a homogeneous slab and against the ray caster.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

#include "optivol/error.h"
#include "optivol/field/tetrahedralize.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/render/mesh_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

// A homogeneous medium (tau 2, colour 0.5) over the grid: along a chord of
// length D inside the clip region, Iteration B (exact for constant tau)
// and the linear mesh scheme give L = c (1 - e^{-tau D}) + e^{-tau D} B.
double slab(double D, double B) { return 0.5 * (1 - std::exp(-2 * D)) + std::exp(-2 * D) * B; }

RenderOptions slab_options() {
  RenderOptions o = test::exact_options();
  o.background = {0.2f, 0.2f, 0.2f};
  return o;
}

// One ray along +z through (0.4, 0.6): the crop box z in [0.3, 0.85] leaves
// a chord of 0.55; a clip plane z <= 0.7 (n = (0, 0, -1), D = 0.7) inside it
// leaves 0.4; an oblique plane through the ray's path leaves the part with
// x + z <= 1.2, z in [0, 0.8]; a crop box beside the ray leaves nothing
// (background, T = 1). Grid (packet and scalar kernels, and the step not
// dividing the chords) and its tetrahedralization (the cut at z = 0.3 and
// 0.85 falls inside tets: the segments are cut and their ends
// interpolated), ray cast and projected (each fragment cut to its pixel's
// interval of the region). Bound 1e-5: float rounding of the chord ends.
TEST(Clip, CropBoxAndPlanesCutTheSlabExactly) {
  const auto v = test::unit_volume(5, [](float, float, float) { return 0.5f; });
  const auto mesh = tetrahedralize(*v, GridSplit::Kuhn6);
  const TransferFunction tf = test::grey_slab_tf();
  const Camera cam = test::axis_camera(0.4f, 0.6f);
  struct Case {
    const char* name;
    std::vector<float> crop;
    std::vector<std::string> planes;
    double chord;
  };
  const std::vector<Case> cases = {
      {"crop", {0, 1, 0, 1, 0.3f, 0.85f}, {}, 0.55},
      {"crop and plane", {0, 1, 0, 1, 0.3f, 0.85f}, {"0,0,-1,0.7"}, 0.4},
      {"oblique plane", {}, {"-1,0,-1,1.2"}, 0.8},
      {"crop beside the ray", {0.5f, 1, 0, 1, 0, 1}, {}, 0.0},
  };
  for (const Case& c : cases)
    for (int kind = 0; kind < 4; ++kind) {
      RenderOptions o = slab_options();
      o.crop = c.crop;
      o.clip_planes = c.planes;
      o.step = 0.07f;  // no chord is a whole number of steps
      o.simd = kind != 1;
      if (kind == 3) o.method = "projected";
      const Image img = kind < 2 ? GridRenderer(v).render(tf, cam, o) : MeshRenderer(mesh).render(tf, cam, o);
      const char* what = kind == 0 ? "grid packets" : kind == 1 ? "grid scalar" : kind == 2 ? "mesh" : "projected";
      EXPECT_NEAR(img.pixel(0, 0)[0], slab(c.chord, 0.2), 1e-5) << c.name << ", " << what;
      EXPECT_NEAR(img.pixel(0, 0)[3], 1 - std::exp(-2 * c.chord), 1e-5) << c.name << ", " << what;
    }
}

// A rotated grid (test::rotated_z_volume contains the unit cube; its
// constant-TF image depends only on the chord): the crop box is in world
// coordinates and cuts the same chord as on an axis-aligned grid, on every
// pixel of an oblique view (the box inside the grid, so the chord is the
// box's own, computed here in double).
TEST(Clip, CropIsInWorldCoordinatesOnRotatedGrids) {
  const auto v = test::rotated_z_volume(9);
  const TransferFunction tf({{-10.0f, 0.5f, 0.5f, 0.5f, 2}, {10.0f, 0.5f, 0.5f, 0.5f, 2}}, false);
  const float box[6] = {0.2f, 0.7f, 0.3f, 0.9f, 0.25f, 0.8f};
  RenderOptions o = slab_options();
  o.width = o.height = 16;
  o.crop.assign(box, box + 6);
  const Camera cam = test::oblique_camera();
  const Image img = GridRenderer(v).render(tf, cam, o);
  const CameraView view = cam.view();
  int hit = 0;
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      const Ray r = view.ray(x, y, 16, 16);
      double t0 = 0, t1 = 1e30;
      const double ro[3] = {r.o.x, r.o.y, r.o.z}, rd[3] = {r.d.x, r.d.y, r.d.z};
      for (int a = 0; a < 3; ++a) {
        double ta = (box[2 * a] - ro[a]) / rd[a], tb = (box[2 * a + 1] - ro[a]) / rd[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::fmax(t0, ta);
        t1 = std::fmin(t1, tb);
      }
      const double D = t1 > t0 ? t1 - t0 : 0;
      hit += D > 0;
      EXPECT_NEAR(img.pixel(x, y)[0], slab(D, 0.2), 2e-5) << x << "," << y;
    }
  EXPECT_GT(hit, 30);
}

// MIP of the ramp f = 0.2 + 0.6 z along +z with the crop z in [0.25, 0.75]:
// the maximum is f(0.75) = 0.65, the minimum f(0.25) = 0.35, on the grid and
// exactly on the mesh (the cut ends interpolated).
TEST(Clip, ProjectionsSeeOnlyTheClippedRegion) {
  const auto v = test::unit_volume(9, [](float, float, float z) { return 0.2f + 0.6f * z; });
  const auto mesh = tetrahedralize(*v, GridSplit::Kuhn6);
  TransferFunction tf({{0.0f, 0, 0, 0, 0}, {1.0f, 1, 1, 1, 10}}, false);  // colour and tau grow with v
  for (const char* est : {"mip", "minip"}) {
    const double want = std::string(est) == "mip" ? 0.65 : 0.35;
    RenderOptions o = slab_options();
    o.estimator = est;
    o.crop = {0, 1, 0, 1, 0.25f, 0.75f};
    for (int m = 0; m < 2; ++m) {
      const Image img = m == 0 ? GridRenderer(v).render(tf, test::axis_camera(0.4f, 0.6f), o)
                               : MeshRenderer(mesh).render(tf, test::axis_camera(0.4f, 0.6f), o);
      const double a = 1 - std::exp(-10 * want);
      EXPECT_NEAR(img.pixel(0, 0)[3], a, 1e-5) << est << (m ? " mesh" : " grid");
      EXPECT_NEAR(img.pixel(0, 0)[0], a * want + (1 - a) * 0.2, 1e-5) << est << (m ? " mesh" : " grid");
    }
  }
}

// Shadows see only the clipped medium: a homogeneous cube cropped to z <=
// 0.5, lit from +z and seen from the side, renders like a grid that holds
// only the lower half (its box z in [0, 0.5], the same lattice points, the
// same field), grid and mesh alike: the same segments and shadow rays, so
// float rounding only (1e-5). Without the clip on the shadow rays the cut
// upper half would darken the image (checked: the uncropped render).
TEST(Clip, ShadowsSeeOnlyTheClippedMedium) {
  const auto full = test::unit_volume(9, [](float, float, float) { return 0.5f; });
  GridGeometry g;
  g.dims = {9, 9, 5};
  g.spacing = Vec3(0.125f, 0.125f, 0.125f);
  const auto half = make_float_volume(g, std::make_shared<std::vector<float>>(size_t(9 * 9 * 5), 0.5f), "half");
  Camera cam;
  cam.position = Vec3(-2, 0.45f, 0.3f);
  cam.focal_point = Vec3(0.5f, 0.5f, 0.25f);
  cam.view_up = Vec3(0, 0, 1);
  cam.view_angle = 20;
  const TransferFunction tf({{0.0f, 0.8f, 0.8f, 0.8f, 3}, {1.0f, 0.8f, 0.8f, 0.8f, 3}}, false);
  RenderOptions o = test::exact_options(12, 12);
  o.shading = "lambert";
  o.lights = {"directional:0,0,-1"};
  o.shadows = true;
  o.step = 0.05f;
  RenderOptions cropped = o;
  cropped.crop = {-1, 2, -1, 2, -1, 0.5f};
  const Image want = GridRenderer(half).render(tf, cam, o);
  EXPECT_LT(test::max_abs_diff(GridRenderer(full).render(tf, cam, cropped), want), 1e-5) << "grid";
  EXPECT_GT(test::max_abs_diff(GridRenderer(full).render(tf, cam, o), want), 0.01) << "the crop matters";
  // The light volumes (--shadow-volume) too: the cut z = 0.5 falls on grid
  // points, where a light volume's steps are wholly inside or outside the
  // region (light/light_volume.h), so the image is the half grid's.
  o.shadow_volume = cropped.shadow_volume = true;
  const Image want_lv = GridRenderer(half).render(tf, cam, o);
  EXPECT_LT(test::max_abs_diff(GridRenderer(full).render(tf, cam, cropped), want_lv), 1e-5) << "light volume";
  EXPECT_GT(test::max_abs_diff(GridRenderer(full).render(tf, cam, o), want_lv), 0.01) << "light volume";
  o.shadow_volume = cropped.shadow_volume = false;
  const Image want_mesh = MeshRenderer(tetrahedralize(*half, GridSplit::Kuhn6)).render(tf, cam, o);
  EXPECT_LT(
      test::max_abs_diff(MeshRenderer(tetrahedralize(*full, GridSplit::Kuhn6)).render(tf, cam, cropped), want_mesh),
      1e-5)
      << "mesh";
}

// Malformed regions are errors naming the option.
TEST(Clip, MalformedRegionsAreErrors) {
  const auto v = test::unit_volume(5, [](float, float, float) { return 0.5f; });
  auto expect = [&](const std::function<void(RenderOptions&)>& set, const char* key) {
    RenderOptions o = slab_options();
    set(o);
    try {
      GridRenderer(v).render(test::grey_slab_tf(), test::axis_camera(), o);
      FAIL() << "expected an error naming " << key;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  expect([](RenderOptions& o) { o.crop = {0, 1, 0, 1, 0}; }, "crop");
  expect([](RenderOptions& o) { o.crop = {0, 1, 0.5f, 0.5f, 0, 1}; }, "crop");
  expect([](RenderOptions& o) { o.clip_planes = {"0,0,0,1"}; }, "clip_planes");
  expect([](RenderOptions& o) { o.clip_planes = {"1,2,x,1"}; }, "clip_planes");
}

// Projected tetrahedra, clipped, on an oblique perspective view of the
// blobs' mesh with a crop box and an oblique plane that cut through tets:
// each fragment cut to its pixel's interval of the region is the ray
// caster's cut segment, so the two methods agree as they do unclipped
// (ProjectedTetrahedra.EqualsTheRayCasterOnConvexAndNonConvexMeshes: float
// rounding of the interpolated depths, 1e-4); and the clip matters.
TEST(Clip, ProjectedTetrahedraAreCutAsTheRayCaster) {
  const auto mesh = tetrahedralize(*test::unit_volume(7, test::blobs), GridSplit::Kuhn6);
  const MeshRenderer r(mesh);
  const TransferFunction tf({{0.0f, 0.2f, 0.4f, 0.9f, 0.5f}, {0.6f, 0.9f, 0.5f, 0.1f, 6.0f}, {1.2f, 1, 1, 1, 9}},
                            false);
  Camera cam;
  cam.position = Vec3(1.8f, -1.2f, 1.5f);
  cam.focal_point = Vec3(0.5f, 0.5f, 0.5f);
  cam.view_up = Vec3(0, 0, 1);
  RenderOptions o = test::exact_options(32, 32);
  o.scheme = "linear";
  o.crop = {0.1f, 0.83f, 0.05f, 0.9f, 0.2f, 0.77f};
  o.clip_planes = {"-1,-0.5,-0.8,1.3"};
  RenderOptions p = o;
  p.method = "projected";
  const Image want = r.render(tf, cam, o);
  EXPECT_LT(test::max_abs_diff(r.render(tf, cam, p), want), 1e-4);
  RenderOptions whole = p;
  whole.crop.clear();
  whole.clip_planes.clear();
  EXPECT_GT(test::max_abs_diff(r.render(tf, cam, whole), want), 0.05);
}

// Refraction, clipped, through the renderers: with one index everywhere
// nothing bends (Refraction.StraightRayInAUniformIndex), so both models on
// the grid and on its tetrahedralization must give the clipped straight-ray
// image (float rounding, 1e-5). On the mesh with the blobs' TF: the linear
// scheme is exact on the pieces the chords and the interface cut. On the
// grid the refracting paths sample where the lattice march does not, so
// the TF there is the homogeneous slab's, whose image depends on the
// clipped chord only. The bending itself with a clip region is held by
// Refraction.AClipRegionCutsTheMediumWithoutAnInterface and
// MeshRefraction.AClipRegionCutsTheMediumWithoutAnInterface.
TEST(Clip, RefractionSeesOnlyTheClippedMedium) {
  const auto v = test::unit_volume(9, test::blobs);
  const auto mesh = tetrahedralize(*v, GridSplit::Kuhn6);
  const TransferFunction blob_tf({{0.0f, 0.2f, 0.4f, 0.9f, 0.5f}, {0.6f, 0.9f, 0.5f, 0.1f, 6.0f}, {1.2f, 1, 1, 1, 9}},
                                 false);
  const TransferFunction slab_tf = test::grey_slab_tf();
  Camera cam;
  cam.position = Vec3(1.8f, -1.2f, 1.5f);
  cam.focal_point = Vec3(0.5f, 0.5f, 0.5f);
  cam.view_up = Vec3(0, 0, 1);
  RenderOptions o = test::exact_options(16, 16);
  o.crop = {0.1f, 0.83f, 0.05f, 0.9f, 0.2f, 0.77f};
  o.clip_planes = {"-1,-0.5,-0.8,1.3"};
  for (int m = 0; m < 2; ++m) {
    RenderOptions base = o;
    if (m == 1) base.scheme = "linear";
    const TransferFunction& tf = m == 0 ? slab_tf : blob_tf;
    auto draw = [&](const RenderOptions& ro) {
      return m == 0 ? GridRenderer(v).render(tf, cam, ro) : MeshRenderer(mesh).render(tf, cam, ro);
    };
    const Image want = draw(base);
    RenderOptions c = base;
    c.refraction = "continuous";
    c.refraction_index = {{0.0f, 1.3f}};
    EXPECT_LE(test::max_abs_diff(draw(c), want), 1e-5) << (m ? "mesh" : "grid") << " continuous";
    RenderOptions s = base;
    s.refraction = "snell";
    s.isovalues = {0.4f};
    s.refraction_indices = {1.3f, 1.3f};
    EXPECT_LE(test::max_abs_diff(draw(s), want), 1e-5) << (m ? "mesh" : "grid") << " snell";
    RenderOptions whole = base;
    whole.crop.clear();
    whole.clip_planes.clear();
    EXPECT_GT(test::max_abs_diff(draw(whole), want), 0.05) << "the clip matters";
  }
}

// Exact isosurfaces on grids, clipped: the field f = z has the surface
// z = 0.5 (opaque, iso opacity 1); seen from above (+z), a crop box x in
// [0, 0.45] leaves it only at pixels whose ray has x < 0.45, a clip plane
// x + y <= 1 only where x + y < 1, and a crop box z in [0.6, 1] none (the
// surface lies below it): alpha 1 and the TF's colour there, the
// background with alpha 0 elsewhere. Pixels within 1.5 pixel widths of a
// cut are not checked (the ray through a pixel's centre decides it).
TEST(Clip, GridIsosurfacesAreCutExactly) {
  const auto flat = test::unit_volume(9, [](float, float, float z) { return z; });
  const TransferFunction tf({{0.0f, 0.2f, 0.6f, 0.9f, 1}, {1.0f, 0.2f, 0.6f, 0.9f, 1}}, false);
  struct Case {
    std::vector<float> crop;
    std::vector<std::string> planes;
    std::function<double(double, double)> inside;  // > 0 inside, < 0 outside
  };
  const std::vector<Case> cases = {
      {{0, 0.45f, -1, 2, -1, 2}, {}, [](double x, double) { return 0.45 - x; }},
      {{}, {"-1,-1,0,1"}, [](double x, double y) { return 1 - x - y; }},
      {{-1, 2, -1, 2, 0.6f, 1}, {}, [](double, double) { return -1.0; }},
  };
  const int n = 20;
  for (const Case& c : cases) {
    RenderOptions o = test::exact_options(n, n);
    o.isovalues = {0.5f};
    o.iso_opacity = 1;
    o.crop = c.crop;
    o.clip_planes = c.planes;
    const Image img = GridRenderer(flat).render(tf, test::top_camera(), o);
    int hit = 0, miss = 0;
    for (int py = 0; py < n; ++py)
      for (int px = 0; px < n; ++px) {
        // The top camera's window is [0, 1]^2 (x right, y up).
        const double x = (px + 0.5) / n, y = 1 - (py + 0.5) / n;
        const double side = c.inside(x, y);
        if (std::fabs(side) < 1.5 / n) continue;
        const float* p = img.pixel(px, py);
        if (side > 0) {
          ++hit;
          EXPECT_NEAR(p[3], 1, 1e-6) << px << "," << py;
          EXPECT_NEAR(p[2], 0.9, 1e-5) << px << "," << py;
        } else {
          ++miss;
          EXPECT_NEAR(p[3], 0, 1e-6) << px << "," << py;
        }
      }
    EXPECT_GT(hit + miss, n * n / 2);
  }
}

}  // namespace
}  // namespace optivol

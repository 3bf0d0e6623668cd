// Sparse volumes (issue 14, part 3): OpenVDB files written by OpenVDB's own
// Python module and NanoVDB files written by NanoVDB's builder and writer
// render as the same fields stored densely (nibabel's NIfTI copies, or the
// samples in memory), by every estimator the sparse medium takes; a root
// tile against its closed form; the tree's skipping leaves the image
// unchanged; grids chosen by name; memory against the dense grid
// (scripts/derive-vdb.py writes the files).
#include <gtest/gtest.h>
#include <nanovdb/util/GridBuilder.h>
#include <nanovdb/util/IO.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/vdb/vdb_volume.h"
#include "optivol/light/affine_shade.h"
#include "optivol/light/shading_options.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/scene/scene.h"
#include "test_util.h"

namespace optivol {
namespace {

std::string data(const std::string& name) { return test::data("vdb/" + name); }

#define REQUIRE_DATA() \
  if (!std::ifstream(data("done")).good()) GTEST_FAIL() << "missing " << data("done") << ": run scripts/fetch-data.sh"

struct Rendered {
  Image img;
  RenderStats st;
};

// The scene through its renderer: sparse or dense, as load_scene read it.
Rendered render(const Scene& s) {
  Rendered r;
  if (s.sparse)
    s.sparse->renderer(0)->render_into(r.img, s.tf, s.camera, s.options, &r.st);
  else
    GridRenderer(s.volume).render_into(r.img, s.tf, s.camera, s.options, &r.st);
  return r;
}

// The head scene (scenes/mri-ch2better.json: its TF and camera) on `volume`.
Scene head_scene(const std::string& volume, nlohmann::json overrides = nlohmann::json::object()) {
  SceneInput in;
  in.path = std::string(OPTIVOL_SOURCE_DIR) + "/scenes/mri-ch2better.json";
  in.overrides = std::move(overrides);
  in.overrides["volume"] = volume;
  if (!in.overrides.contains("size")) in.overrides["size"] = {48, 48};
  in.overrides["threads"] = 2;
  return load_scene(in);
}

// The head with options o rendered from its sparse grid and its dense copy
// (placement "", "-rotated" or "-sheared"; the dense copy of the
// axis-aligned tree is its domain's crop), held to the shaded models'
// bounds: max 1e-3 and RMS 1e-5, rotated 5e-3 and 1e-4 (the dense frame's
// rotation rounds too). Returns the sparse image.
Image expect_as_dense_copy(const std::string& place, nlohmann::json o, const std::string& what) {
  const bool rotated = place == "-rotated";
  if (!place.empty()) o["camera"] = {{"focal_point", {30, 0, 20}}};
  const std::string dense = !place.empty() ? "ch2better" + place + ".nii.gz" : "ch2better-crop.nii.gz";
  const Rendered a = render(head_scene(data("ch2better" + place + ".vdb"), o));
  const Rendered b = render(head_scene(data(dense), o));
  double sq = 0;
  for (size_t i = 0; i < a.img.rgba.size(); ++i) sq += std::pow(double(a.img.rgba[i]) - b.img.rgba[i], 2);
  const double rms = std::sqrt(sq / double(a.img.rgba.size()));
  EXPECT_LE(test::max_abs_diff(a.img, b.img), rotated ? 5e-3 : 1e-3) << what << place;
  EXPECT_LE(rms, rotated ? 1e-4 : 1e-5) << what << place;
  return a.img;
}

// The sparse grid and its dense copy take the same samples: the emission
// estimators' lattice starts where each ray enters the domain, which is the
// dense grid's box, and its samples are the same trilinear blends of the
// same voxels. What differs is the rounding of each sample's index
// coordinates (the world-to-index map, A^-1 x against (x - origin) /
// spacing; index coordinates below 400 round at 2^-15 voxel), which moves a
// sample's value by the field's slope times that; composited over a ray's
// ~100 samples it stays near 1e-6 (measured 2.2e-6 on the axis-aligned
// head, 9e-5 rotated, where the dense frame's rotation rounds too, 8.8e-6
// sheared, where both lattices are in index space). The projections read
// the same values: 2.4e-6 measured.
TEST(Vdb, HeadRendersAsItsDenseCopyByEveryEstimator) {
  REQUIRE_DATA();
  struct Case {
    const char* vdb;
    const char* dense;
    double emission, projection;
  } cases[] = {{"ch2better.vdb", "ch2better-crop.nii.gz", 2e-5, 2e-5},
               {"ch2better-rotated.vdb", "ch2better-rotated.nii.gz", 1e-3, 1e-4},
               {"ch2better-sheared.vdb", "ch2better-sheared.nii.gz", 1e-4, 1e-4}};
  for (const Case& c : cases) {
    for (const char* est : {"emission", "mip", "minip", "average"}) {
      nlohmann::json o = {{"estimator", est}};
      if (std::string(c.vdb) != "ch2better.vdb") o["camera"] = {{"focal_point", {30, 0, 20}}};
      const Scene sparse = head_scene(data(c.vdb), o), dense = head_scene(data(c.dense), o);
      ASSERT_TRUE(sparse.sparse && dense.volume);
      const Rendered a = render(sparse), b = render(dense);
      const bool projection = std::string(est) != "emission";
      if (std::string(est) == "emission" || std::string(est) == "mip") {
        double lit = 0;
        for (size_t i = 3; i < a.img.rgba.size(); i += 4) lit += a.img.rgba[i] > 0.05f;
        EXPECT_GT(lit, 0.1 * 48 * 48) << c.vdb << " " << est << ": the head fills much of the view";
      }
      EXPECT_LE(test::max_abs_diff(a.img, b.img), projection ? c.projection : c.emission) << c.vdb << " " << est;
    }
  }
}

// The same under a sheared placement: the projections walk the sparse and
// the dense grid medium (medium/grid_medium.h) the same way (the pieces of
// medium/value_pieces.h over the domain): 1.9e-5 measured.
TEST(Vdb, ShearedPlacementProjectsAsTheDenseGrid) {
  REQUIRE_DATA();
  for (const char* est : {"mip", "average"}) {
    const nlohmann::json o = {{"estimator", est}, {"camera", {{"focal_point", {30, 0, 20}}}}};
    const Rendered a = render(head_scene(data("ch2better-sheared.vdb"), o));
    const Rendered b = render(head_scene(data("ch2better-sheared.nii.gz"), o));
    EXPECT_LE(test::max_abs_diff(a.img, b.img), 1e-4) << est;
  }
}

// Tiles of the upper (128^3) and lower (8^3) nodes beside leaves: the
// emission image, with each of the grid schemes, and the isosurfaces as
// the dense field's.
TEST(Vdb, TilesAndLeavesRenderAsTheirDenseField) {
  REQUIRE_DATA();
  const std::shared_ptr<SparseVolume> v = read_sparse(data("tiles.vdb"), {});
  EXPECT_EQ(v->info().tiles, 2u) << "an upper node's tile and a lower node's";
  EXPECT_GT(v->info().leaves, 10u);
  for (const char* scheme : {"exact", "riemann", "taylor"}) {
    const nlohmann::json o = {{"tf", {{"points", {{0, 0, 0, 0, 0}, {1, 0.2, 0.5, 1, 1.0}, {5, 1, 0.6, 0.2, 3.0}}}}},
                              {"scheme", scheme},
                              {"camera", {{"position", {3.5, 2.5, -3}}, {"focal_point", {0.4, 0.1, 0.1}}}}};
    const Rendered a = render(head_scene(data("tiles.vdb"), o)), b = render(head_scene(data("tiles.nii.gz"), o));
    double alpha = 0;
    for (size_t i = 3; i < a.img.rgba.size(); i += 4) alpha = std::fmax(alpha, a.img.rgba[i]);
    EXPECT_GT(alpha, 0.5) << scheme;
    EXPECT_LE(test::max_abs_diff(a.img, b.img), 2e-5) << scheme;
  }
  // Exact isosurfaces where the tiles meet the leaves (the crossings in a
  // tile's shell of cells, found through its reach), unshaded: the colour
  // at the isovalue wherever a surface is met, so the images agree but
  // for rounding of the crossing (1e-5).
  const nlohmann::json o = {{"tf", {{"points", {{0, 0, 0, 0, 0}, {1, 0.2, 0.5, 1, 1.0}, {5, 1, 0.6, 0.2, 3.0}}}}},
                            {"isovalues", {0.5, 2.5}},
                            {"iso_opacity", 0.5},
                            {"camera", {{"position", {3.5, 2.5, -3}}, {"focal_point", {0.4, 0.1, 0.1}}}}};
  const Rendered a = render(head_scene(data("tiles.vdb"), o)), b = render(head_scene(data("tiles.nii.gz"), o));
  double alpha = 0;
  for (size_t i = 3; i < a.img.rgba.size(); i += 4) alpha = std::fmax(alpha, a.img.rgba[i]);
  EXPECT_GT(alpha, 0.7) << "both surfaces seen";
  EXPECT_LE(test::max_abs_diff(a.img, b.img), 1e-5) << "isosurfaces";
}

// A root tile of value 1 over 4096^3 voxels of 1e-3: along an axis the
// reconstruction is 1 inside and ramps to the background over the voxel on
// either side, so the optical depth of a ray across it is tau (4096 - 1 + 2
// x 1/2) voxels = 4.096 tau; with tau = 0.5 per unit, T = exp(-2.048). The
// reconstruction is linear between voxel centres, and without jitter the
// lattice's samples fall on them (the ray enters a voxel before the first
// centre, dt = one voxel), so the exact scheme, exact for tau linear on a
// segment, leaves only rounding: the sample positions' (2^-24 of 4 units,
// 5e-4 voxel, moving the ramps' depth by 1e-7) and the product of 4097
// segment transmittances, each rounded at 2^-24 (4097 x 6e-8 = 2.4e-4 of T
// at worst). The walk crosses the tile as one region.
TEST(Vdb, RootTileMatchesTheClosedForm) {
  REQUIRE_DATA();
  const std::shared_ptr<SparseVolume> v = read_sparse(data("roottile.vdb"), {});
  EXPECT_EQ(v->info().root_tiles, 1u);
  EXPECT_EQ(v->info().leaves, 0u);
  const TransferFunction tf({{0.0f, 1, 1, 1, 0}, {1.0f, 1, 1, 1, 0.5f}}, false);
  RenderOptions o = test::exact_options();
  o.step = 1e-3f;
  Image img;
  v->renderer(1)->render_into(img, tf, test::x_axis_camera(2.0f, 1.5f), o, nullptr);
  EXPECT_NEAR(img.pixel(0, 0)[3], 1 - std::exp(-2.048), 2.4e-4 * std::exp(-2.048));
}

// The tree's skipping (the regions the TF leaves empty) changes no pixel:
// the segments integrated are those of the whole lattice that meet a
// non-empty region; fewer samples are taken.
TEST(Vdb, SkippingLeavesTheImageUnchanged) {
  REQUIRE_DATA();
  for (const char* file : {"tiles.vdb", "ch2better.vdb"}) {
    nlohmann::json o = {{"camera", {{"position", {3.5, 2.5, -3}}, {"focal_point", {0.4, 0.1, 0.1}}}},
                        {"tf", {{"points", {{0, 0, 0, 0, 0}, {2.5, 0, 0, 0, 0}, {5, 1, 0.6, 0.2, 3.0}}}}}};
    if (std::string(file) == "ch2better.vdb") o = nlohmann::json::object();
    const Rendered skip = render(head_scene(data(file), o));
    o["empty_space_skipping"] = false;
    const Rendered all = render(head_scene(data(file), o));
    EXPECT_EQ(test::max_abs_diff(skip.img, all.img), 0.0) << file;
    EXPECT_LT(double(skip.st.samples), 0.8 * double(all.st.samples)) << file;
  }
}

// Local shading: the normal is the central-difference gradient of the
// reconstruction, which is the dense grids' on-the-fly central gradient
// (light/affine_shade.h) except at the domain's outer cells, where the dense
// differences are one-sided and the tree reads its background: those cells
// are the ramp to the zero border, so few samples there are lit at all
// (axis-aligned: measured 1.6e-4 at most, 3e-8 on average). Rotated, the
// samples' positions round differently in the dense grid's frame and in
// index space, and the gradient, a difference of nearby samples, magnifies
// that: an RMS of 1.4e-5 and a largest pixel difference of 1e-3 measured.
// Sheared, both shade on their index lattices with the same A^-T normals
// (light/affine_shade.h): 1.8e-5 at most, 4.9e-7 RMS measured.
TEST(Vdb, ShadedHeadRendersAsItsDenseCopy) {
  REQUIRE_DATA();
  for (const char* model : {"blinn-phong", "cook-torrance"}) {
    for (const char* place : {"", "-rotated", "-sheared"}) {
      nlohmann::json o = {{"shading", model}, {"gradient_storage", "on-the-fly"}};
      if (std::string(model) == "cook-torrance") o["lights"] = {"directional:1,0,-1:2"};
      expect_as_dense_copy(place, o, model);
    }
  }
}

// Exact isosurfaces of the sparse grid (render/vdb_iso.h) are those of its
// dense copy (render/grid_iso.h): the same cubic per cell from the same
// eight voxels, its root bisected in double; the ray's index coordinates
// round differently (the world-to-index map against (x - origin) /
// spacing), which moves a crossing by ~2^-15 voxel. Unshaded the colour is
// the TF's at the isovalue either way; shaded (Blinn-Phong, central
// differences of the reconstruction against the dense grid's on-the-fly
// central gradient, the same blend of the same voxels' differences) the
// normals differ by that shift times the field's curvature. Axis-aligned,
// rotated and sheared, two isovalues, opacity 0.6 (the second surface
// seen through the first): over the pixels within 0.01 an RMS of 1e-5
// (measured 2e-7 axis-aligned and sheared, where both rays are in index
// space) or, rotated, where the dense frame's rotation rounds too, 5e-4
// (measured 1.2e-5 unshaded, 1.6e-4 shaded); at most 0.5 % of the pixels
// beyond, where a ray grazes a surface (measured: 2 of 2304, rotated and
// shaded, 0.043 at a specular highlight's edge). And the surfaces are
// there: a tenth of the view at least is covered.
TEST(Vdb, IsosurfacesAreTheDenseCopysSurfaces) {
  REQUIRE_DATA();
  struct Case {
    const char* vdb;
    const char* dense;
  } cases[] = {{"ch2better.vdb", "ch2better-crop.nii.gz"},
               {"ch2better-rotated.vdb", "ch2better-rotated.nii.gz"},
               {"ch2better-sheared.vdb", "ch2better-sheared.nii.gz"}};
  for (const Case& c : cases)
    for (const char* shading : {"none", "blinn-phong"}) {
      nlohmann::json o = {{"isovalues", {60, 110}}, {"iso_opacity", 0.6}, {"shading", shading}};
      o["gradient_storage"] = "on-the-fly";
      if (std::string(c.vdb) != "ch2better.vdb") o["camera"] = {{"focal_point", {30, 0, 20}}};
      const Rendered a = render(head_scene(data(c.vdb), o)), b = render(head_scene(data(c.dense), o));
      double sq = 0;
      size_t off = 0, covered = 0;
      const size_t n = a.img.rgba.size() / 4;
      for (size_t i = 0; i < n; ++i) {
        double m = 0, s2 = 0;
        for (int ch = 0; ch < 4; ++ch) {
          const double d = double(a.img.rgba[4 * i + ch]) - b.img.rgba[4 * i + ch];
          s2 += d * d;
          m = std::fmax(m, std::fabs(d));
        }
        if (m > 0.01)
          ++off;
        else
          sq += s2;
        covered += a.img.rgba[4 * i + 3] > 0.5f;
      }
      const bool rotated = std::string(c.vdb) == "ch2better-rotated.vdb";
      EXPECT_LE(std::sqrt(sq / double(4 * (n - off))), rotated ? 5e-4 : 1e-5) << c.vdb << " " << shading;
      EXPECT_LE(off, n / 200) << c.vdb << " " << shading;
      EXPECT_GT(covered, n / 10) << c.vdb << " " << shading;
    }
}

// The sampled terms on the tree (light/shade.h SurfaceTerms through
// light/affine_shade.h, as on sheared dense grids): a 2D TF (gaussians in
// value and gradient magnitude, its zeros over a region's value range the
// empty space: TransferFunction2DView::zero_over), iso presence under
// Lambert, and a lighting TF under Blinn-Phong, against the dense copy
// with the on-the-fly central gradient (the same blend of the same voxels'
// differences): the bounds of Vdb.ShadedHeadRendersAsItsDenseCopy (max
// 1e-3 and RMS 1e-5, rotated 5e-3 and 1e-4, where the dense frame's
// rotation rounds too); and each term changes the image.
TEST(Vdb, SampledSurfaceTermsRenderAsTheDenseCopy) {
  REQUIRE_DATA();
  const nlohmann::json tf2d = {
      {"primitives",
       {{{"shape", "gaussian"}, {"center", {90, 20}}, {"sigma", {25, 12}}, {"color", {1, 0.8, 0.6}}, {"tau", 0.08}},
        {{"shape", "gaussian"}, {"center", {40, 4}}, {"sigma", {10, 4}}, {"color", {0.3, 0.5, 1}}, {"tau", 0.02}}}}};
  const nlohmann::json ltf = {
      {"distance", 2},
      {"primitives",
       {{{"shape", "rectangle"}, {"value", {60, 255}}, {"gradient", {8, 1000}}, {"diffuse", 0.3}, {"specular", 0}}}}};
  const std::vector<std::pair<std::string, nlohmann::json>> cases = {
      {"tf2d", {{"tf2d", tf2d}}},
      {"iso presence", {{"shading", "lambert"}, {"presence", "iso"}, {"presence_value", 80}}},
      {"lighting tf", {{"shading", "blinn-phong"}, {"lighting_tf", ltf}}}};
  for (const auto& [name, extra] : cases)
    for (const char* place : {"", "-rotated", "-sheared"}) {
      const bool rotated = std::string(place) == "-rotated";
      if (rotated && name != "tf2d") continue;  // (the rotated frame's rounding: once is enough)
      nlohmann::json o = extra;
      o["gradient_storage"] = "on-the-fly";
      const Image a = expect_as_dense_copy(place, o, name);
      if (*place) continue;
      nlohmann::json plain = o;
      plain.erase("tf2d");
      plain.erase("presence");
      plain.erase("presence_value");
      plain.erase("lighting_tf");
      EXPECT_GT(test::max_abs_diff(a, render(head_scene(data("ch2better.vdb"), plain)).img), 0.02) << name;
    }
  // Boundary presence needs its reference on a tree (no volume-wide
  // maximum is taken), contour presence a table: both refused by name.
  for (const auto& [key, o] : std::vector<std::pair<std::string, nlohmann::json>>{
           {"presence_gradient", {{"shading", "lambert"}, {"presence", "boundary"}}},
           {"presence", {{"shading", "lambert"}, {"presence", "contour"}, {"presence_value", 80}}}}) {
    try {
      render(head_scene(data("ch2better.vdb"), o));
      ADD_FAILURE() << key;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

// --shadows march the sparse medium toward the light (midpoint substeps of
// its majorant intervals, integrate/tracking.h), the dense grid its
// macrocells': two midpoint sums of the same depth over different
// partitions, each off by O(dt^2), so their difference falls at second
// order with the step (measured RMS 2.4e-4 at 0.25 mm, 7.1e-5 at 0.125:
// a ratio of 0.30; first order would give 0.5).
TEST(Vdb, ShadowsConvergeToTheDenseShadowsAtSecondOrder) {
  REQUIRE_DATA();
  double rms[2];
  for (int i = 0; i < 2; ++i) {
    const nlohmann::json o = {{"shading", "blinn-phong"},
                              {"shadows", true},
                              {"gradient_storage", "on-the-fly"},
                              {"step", i == 0 ? 0.25 : 0.125}};
    const Rendered a = render(head_scene(data("ch2better.vdb"), o));
    const Rendered b = render(head_scene(data("ch2better-crop.nii.gz"), o));
    double sq = 0;
    for (size_t k = 0; k < a.img.rgba.size(); ++k) sq += std::pow(double(a.img.rgba[k]) - b.img.rgba[k], 2);
    rms[i] = std::sqrt(sq / double(a.img.rgba.size()));
  }
  EXPECT_LT(rms[1], 0.4 * rms[0]) << rms[0] << " " << rms[1];
  EXPECT_LT(rms[1], 2e-4);
}

// The normal of a sheared placement is the world gradient: A^T g_world is
// the index-space gradient (the central differences along the index axes),
// at interior points of the sheared head (ch2better-sheared.vdb), to float
// rounding of the 3x3 products (1e-5 of the gradient's size).
TEST(Vdb, ShearedGradientIsTheWorldGradient) {
  REQUIRE_DATA();
  const auto sv = read_sparse(data("ch2better-sheared.vdb"), {});
  const auto* v = dynamic_cast<const NanoVdbVolume*>(sv.get());
  ASSERT_TRUE(v);
  const TransferFunction tf({{0.0f, 1, 1, 1, 0}, {130.0f, 1, 1, 1, 1}}, false);
  ShadingSetup shading;
  shading.model = ShadingModel::BlinnPhong;
  const VdbClassifier<Interpolation::Trilinear> post{VdbSampler(v->tree()), tf.view()};
  const auto cls = affine_shaded<VdbMedium<>>(post, shading, v->info().index_to_world, v->world_to_index());
  const Affine3& A = v->info().index_to_world;
  int checked = 0;
  for (int n = 0; n < 200; ++n) {
    const Vec3 u(40.5f + 1.37f * float(n), 60.25f + 1.11f * float(n), 50.75f + 0.97f * float(n));
    const Vec3 g = decltype(cls)::Probe{cls, u}.gradient();
    Vec3 gi;
    for (int a = 0; a < 3; ++a) {
      Vec3 e;
      e[a] = 1;
      gi[a] = 0.5f * (cls.value(u + e) - cls.value(u - e));
    }
    if (!(length(gi) > 1)) continue;
    ++checked;
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(dot(A.column(a), g), gi[a], 1e-5 * length(gi)) << n;
  }
  EXPECT_GT(checked, 50);
}

// Back to front (no early termination) the runs come from the reversed
// walk: the same segments, composited the other way, as the dense grid's
// (float rounding: 2e-5).
TEST(Vdb, BackToFrontAsTheDenseGrid) {
  REQUIRE_DATA();
  const nlohmann::json o = {{"order", "back-to-front"}, {"ert_threshold", 0}};
  for (const char* f : {"tiles", "ch2better"}) {
    nlohmann::json oo = o;
    if (std::string(f) == "tiles") {
      oo["tf"] = {{"points", {{0, 0, 0, 0, 0}, {2.5, 0, 0, 0, 0}, {5, 1, 0.6, 0.2, 3.0}}}};
      oo["camera"] = {{"position", {3.5, 2.5, -3}}, {"focal_point", {0.4, 0.1, 0.1}}};
    }
    const std::string dense = std::string(f) == "tiles" ? "tiles.nii.gz" : "ch2better-crop.nii.gz";
    const Rendered a = render(head_scene(data(std::string(f) + ".vdb"), oo)), b = render(head_scene(data(dense), oo));
    EXPECT_LE(test::max_abs_diff(a.img, b.img), 2e-5) << f;
    oo["order"] = "front-to-back";
    EXPECT_LE(test::max_abs_diff(a.img, render(head_scene(data(std::string(f) + ".vdb"), oo)).img), 1e-4)
        << f << ": either order, the same integral";
  }
}

// Scattering: single scattering of a directional light on the tiles, sparse
// against dense. The two walks draw different random numbers (their
// majorants differ: the tree's regions against 4^3 macrocells), so the
// images agree within their standard errors: block means of 8x8 pixels
// within 4 of the combined standard errors.
TEST(Vdb, ScatteringAgreesWithTheDenseFieldWithinStandardErrors) {
  REQUIRE_DATA();
  const nlohmann::json o = {
      {"tf", {{"points", {{0, 0.8, 0.8, 0.8, 0}, {2, 0.8, 0.8, 0.8, 2.0}, {5, 0.9, 0.5, 0.3, 6.0}}}}},
      {"estimator", "single"},
      {"lights", {"directional:0.3,-1,0.2:3"}},
      {"samples", 64},
      {"size", {32, 32}},
      {"camera", {{"position", {3.5, 2.5, -3}}, {"focal_point", {0.4, 0.1, 0.1}}}}};
  Scene sa = head_scene(data("tiles.vdb"), o), sb = head_scene(data("tiles.nii.gz"), o);
  sa.options.error_image = sb.options.error_image = true;
  const Rendered a = render(sa), b = render(sb);
  ASSERT_TRUE(a.st.error_image && b.st.error_image);
  int blocks = 0, off = 0;
  for (int by = 0; by < 32; by += 8)
    for (int bx = 0; bx < 32; bx += 8) {
      double ma = 0, mb = 0, va = 0, vb = 0;
      for (int y = by; y < by + 8; ++y)
        for (int x = bx; x < bx + 8; ++x) {
          ma += a.img.pixel(x, y)[0], mb += b.img.pixel(x, y)[0];
          va += std::pow(a.st.error_image->pixel(x, y)[0], 2), vb += std::pow(b.st.error_image->pixel(x, y)[0], 2);
        }
      ++blocks;
      off += std::fabs(ma - mb) / 64 > 4 * std::sqrt(va + vb) / 64 + 1e-7;
      EXPECT_LE(std::fabs(ma - mb) / 64, 5 * std::sqrt(va + vb) / 64 + 1e-7) << bx << "," << by;
    }
  EXPECT_LE(off, 1) << "of " << blocks;
}

// A NanoVDB file written by NanoVDB's own builder and writer (zlib-
// compressed): the blob field's voxels above zero, read back and rendered as
// the same samples in a dense grid (the domain is the dense box: the blobs
// vanish only on its faces).
TEST(Vdb, NanoVdbFileRendersAsTheDenseSamples) {
  const int n = 48;
  // (the faces set to zero, as the blobs are up to rounding, so that the
  // active voxels' box grown by one is the dense box)
  const auto dense = test::unit_volume(n, [](float x, float y, float z) {
    return std::fmin(std::fmin(x, y), z) <= 0 || std::fmax(std::fmax(x, y), z) >= 1 - 1e-6f ? 0.0f
                                                                                            : test::blobs(x, y, z);
  });
  const double h = 1.0 / (n - 1);
  nanovdb::GridBuilder<float> builder(0.0f);
  builder([&](const nanovdb::Coord& ijk) { return dense->view<float>().at(ijk[0], ijk[1], ijk[2]); },
          nanovdb::CoordBBox(nanovdb::Coord(0), nanovdb::Coord(n - 1)));
  const std::string path = ::testing::TempDir() + "/blobs.nvdb";
  nanovdb::io::writeGrid(path, builder.getHandle<>(h, nanovdb::Vec3d(0), "density"), nanovdb::io::Codec::ZIP);
  const std::shared_ptr<SparseVolume> v = read_sparse(path, {});
  EXPECT_EQ(v->info().format, "NanoVDB");
  EXPECT_EQ(v->info().lo[0], 1);
  EXPECT_EQ(v->info().hi[0], n - 2);
  const TransferFunction tf = test::blob_tf();
  RenderOptions o = test::exact_options(40, 40);
  o.jitter = true;
  o.ert_threshold = 1e-3f;
  for (const char* est : {"emission", "mip"}) {
    o.estimator = est;
    Image a;
    v->renderer(1)->render_into(a, tf, test::oblique_camera(), o, nullptr);
    const Image b = GridRenderer(dense).render(tf, test::oblique_camera(), o);
    EXPECT_LE(test::max_abs_diff(a, b), 2e-5) << est;
  }
  std::filesystem::remove(path);
}

// Memory: the tiles' tree against a dense float grid of its domain.
TEST(Vdb, ReportsItsMemoryAgainstTheDenseGrid) {
  REQUIRE_DATA();
  const SparseInfo s = read_sparse(data("tiles.vdb"), {})->info();
  EXPECT_EQ(s.dense_bytes, uint64_t(4) * (141 + 3) * (127 + 3) * (127 + 3));
  EXPECT_LT(s.bytes, s.dense_bytes / 10);
  EXPECT_GT(s.bytes, uint64_t(24) * 512 * 4) << "at least its leaves' values";
  const Bbox b = s.world_bounds();
  EXPECT_NEAR(b.lo.x, -1.0 - 0.02, 1e-6);
  EXPECT_NEAR(b.hi.y, -1.5 + 0.025 * 128, 1e-6);
}

// Grids by name; other value types, missing grids and broken files refused
// naming the file.
TEST(Vdb, GridsAreChosenByNameAndBadFilesRefused) {
  REQUIRE_DATA();
  auto error_of = [](const std::string& path, const std::string& field) {
    VolumeReadOptions o;
    o.field = field;
    try {
      read_sparse(path, o);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string grids = data("grids.vdb");
  EXPECT_NE(error_of(grids, "").find("several float grids"), std::string::npos) << error_of(grids, "");
  EXPECT_NE(error_of(grids, "").find("'velocity' (vec3s)"), std::string::npos);
  VolumeReadOptions t;
  t.field = "temperature";
  const SparseInfo s = read_sparse(grids, t)->info();
  EXPECT_EQ(s.grid, "temperature");
  EXPECT_EQ(s.value_max, 300.0f);
  EXPECT_NE(error_of(grids, "velocity").find("vec3s values"), std::string::npos) << error_of(grids, "velocity");
  EXPECT_NE(error_of(grids, "nope").find("has no grid 'nope'"), std::string::npos);
  const std::string cut = error_of(data("truncated.vdb"), "");
  EXPECT_NE(cut.find("truncated.vdb"), std::string::npos) << cut;
  EXPECT_NE(cut.find("not a readable OpenVDB file"), std::string::npos) << cut;
  const std::string junk = ::testing::TempDir() + "/junk.nvdb";
  std::ofstream(junk) << "not a grid";
  EXPECT_NE(error_of(junk, "").find("junk.nvdb: not a NanoVDB file"), std::string::npos) << error_of(junk, "");
  std::filesystem::remove(junk);
}

// --world index: voxel (i, j, k) at (i, j, k).
TEST(Vdb, IndexWorldPlacesVoxelsAtTheirIndices) {
  REQUIRE_DATA();
  VolumeReadOptions o;
  o.world = WorldFrame::Index;
  const Bbox b = read_sparse(data("tiles.vdb"), o)->info().world_bounds();
  EXPECT_EQ(b.lo.x, -1.0f);
  EXPECT_EQ(b.hi.x, 142.0f);
  EXPECT_EQ(b.hi.z, 128.0f);
}

}  // namespace
}  // namespace optivol

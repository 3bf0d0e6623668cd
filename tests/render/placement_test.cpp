// Grids placed by rotations and flips (render/grid_placement.h) render with
// every emission-side model: the same world field stored in another index
// order, its direction matrix turned to match, gives the world grid's image.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "optivol/error.h"
#include "optivol/optics/transfer_function_2d.h"
#include "optivol/render/grid_placement.h"
#include "optivol/render/grid_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

constexpr int kN = 17;
constexpr double kPi = 3.14159265358979323846;

float base_field(float x, float y, float z) { return test::blobs(x, y, z); }

// The unit-cube field of base_field on kN^3 points, stored so that index
// (i, j, k) sits at world o + D h (i, j, k) for a signed permutation D
// (entries 0, +-1): the same lattice points of [0, 1]^3, each holding the
// same sample, in another order. o puts the box on [0, 1]^3.
std::shared_ptr<const Volume> placed(const std::array<int, 9>& D) {
  const float h = 1.0f / float(kN - 1);
  GridGeometry geo;
  geo.dims = {kN, kN, kN};
  geo.spacing = Vec3(h, h, h);
  for (int k = 0; k < 9; ++k) geo.direction[size_t(k)] = float(D[size_t(k)]);
  float o[3];
  for (int r = 0; r < 3; ++r) {
    o[r] = 0;
    for (int c = 0; c < 3; ++c)
      if (D[size_t(3 * r + c)] < 0) o[r] = 1;  // that world axis runs down from 1
  }
  geo.origin = Vec3(o[0], o[1], o[2]);
  auto s = std::make_shared<std::vector<float>>(size_t(kN) * kN * kN);
  for (int k = 0; k < kN; ++k)
    for (int j = 0; j < kN; ++j)
      for (int i = 0; i < kN; ++i) {
        const int idx[3] = {i, j, k};
        int w[3];  // the world lattice index: o / h + D idx
        for (int r = 0; r < 3; ++r) {
          w[r] = o[r] > 0 ? kN - 1 : 0;
          for (int c = 0; c < 3; ++c) w[r] += D[size_t(3 * r + c)] * idx[c];
        }
        (*s)[size_t(i) + size_t(kN) * (size_t(j) + size_t(kN) * size_t(k))] =
            base_field(float(w[0]) * h, float(w[1]) * h, float(w[2]) * h);
      }
  return make_float_volume(geo, s, "placed");
}

// A sky that varies in theta and phi (so a lookup that is not turned back to
// the world sees another sky), written as a PFM.
std::string sky_file() {
  const std::string path = std::string(::testing::TempDir()) + "optivol_placement_sky.pfm";
  Image img(32, 16);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 32; ++x) {
      float* p = img.pixel(x, y);
      p[0] = 0.2f + 1.5f * float(x) / 31.0f;
      p[1] = 0.2f + 1.2f * float(y) / 15.0f;
      p[2] = 0.3f + 0.8f * float((x + 2 * y) % 7) / 6.0f;
      p[3] = 1;
    }
  write_image(img, path);
  return path;
}

struct Case {
  const char* name;
  std::function<void(RenderOptions&)> set;
  TransferFunction tf = test::blob_tf();
};

std::vector<Case> cases() {
  const std::string sky = sky_file();
  std::vector<Case> c;
  c.push_back({"unshaded (packet kernel)", [](RenderOptions&) {}});
  c.push_back({"unshaded back to front, riemann", [](RenderOptions& o) {
                 o.order = "back-to-front";
                 o.scheme = "riemann";
               }});
  c.push_back({"catmull-rom", [](RenderOptions& o) { o.interpolation = "catmull-rom"; }});
  c.push_back({"classify pre", [](RenderOptions& o) { o.classify = "pre"; }});
  c.push_back({"blinn-phong, directional and point lights, shadows", [](RenderOptions& o) {
                 o.shading = "blinn-phong";
                 o.lights = {"directional:1,0.5,-1:1", "point:1.4,1.2,-0.6:0.8"};
                 o.shadows = true;
               }});
  c.push_back({"lambert, light volume shadows", [](RenderOptions& o) {
                 o.shading = "lambert";
                 o.lights = {"directional:-0.3,-1,0.4:1.5"};
                 o.shadows = true;
                 o.shadow_volume = true;
               }});
  c.push_back({"phong under the environment", [sky](RenderOptions& o) {
                 o.shading = "phong";
                 o.lights = {"headlight:0.3"};
                 o.environment = sky;
               }});
  c.push_back({"gooch (the environment's median-cut lights)", [sky](RenderOptions& o) {
                 o.shading = "gooch";
                 o.lights = {"headlight:0"};
                 o.environment = sky;
               }});
  c.push_back({"hg phase under the environment", [sky](RenderOptions& o) {
                 o.shading = "hg";
                 o.g = 0.5f;
                 o.lights = {"directional:0,1,0.2:1"};
                 o.environment = sky;
               }});
  c.push_back({"isosurfaces", [](RenderOptions& o) {
                 o.isovalues = {0.4f, 0.8f};
                 o.iso_opacity = 0.6f;
                 o.shading = "blinn-phong";
                 o.lights = {"directional:1,0.5,-1:1"};
               }});
  c.push_back({"continuous refraction, sky behind", [sky](RenderOptions& o) {
                 o.refraction = "continuous";
                 o.refraction_index = {{0.0f, 1.0f}, {1.0f, 1.25f}};
                 o.environment = sky;
               }});
  // Per-channel tau as the loader builds it: the grey tau the channels'
  // maximum, the channels in the extinction table.
  TransferFunction chroma({{0.1f, 0.9f, 0.5f, 0.2f, 0}, {0.5f, 0.9f, 0.5f, 0.2f, 12}, {1.0f, 0.3f, 0.8f, 1.0f, 30}},
                          false);
  chroma.set_extinction(std::make_shared<TransferFunction>(
      std::vector<TfPoint>{{0.1f, 0, 0, 0, 0}, {0.5f, 12, 6, 2, 0}, {1.0f, 30, 20, 5, 0}}, false));
  c.push_back({"per-channel tau", [](RenderOptions&) {}, chroma});
  return c;
}

// The same world field in four index orders: the identity, a flip of x, a
// quarter turn about z, and a permutation with a flip (det -1). The rigid
// frame maps the camera, the lights and the sky's lookups exactly (signed
// permutations move no float), and the turned lattice holds the same samples
// at the same world points, so each ray meets the same samples at the same
// distances: what can differ is the order of float sums in the march and the
// gradients (1e-6 relative). The bound, 2e-4 on radiance and alpha of order
// 1, is that rounding amplified through a few hundred compositing steps and
// refraction's bent paths (measured: at most 1.2e-5, the environment-lit and
// refracted cases; 6e-6 the rest). A renderer that ignored the placement would render the
// field mirrored or turned: differences of order 0.1 (checked below).
// A^-T (Affine3::linear_transpose of the inverse) maps an index-space
// gradient to the world gradient: f(x) = g . A^-1 (x - t) is linear in world
// with gradient A^-T g, checked by central differences (exact for a linear
// f up to float rounding: relative 1e-4 over steps of 1e-2 on a map whose
// entries are O(1)).
TEST(PlacedGrid, InverseTransposeMapsIndexGradientsToTheWorld) {
  Affine3 a;
  const float m[9] = {0.8f, 0.3f, -0.2f, 0.1f, 1.3f, 0.4f, -0.5f, 0.2f, 0.9f};
  for (int k = 0; k < 9; ++k) a.m[k] = m[k];
  a.t = Vec3(0.3f, -1.0f, 2.0f);
  bool ok = false;
  const Affine3 inv = a.inverse(&ok);
  ASSERT_TRUE(ok);
  const Affine3 nt = inv.linear_transpose();
  EXPECT_EQ(nt.t.x, 0.0f);
  const Vec3 g(0.7f, -1.1f, 0.4f);
  const auto f = [&](Vec3 x) { return double(dot(g, inv(x))); };
  const Vec3 x0(0.2f, 0.5f, -0.3f), world = nt.linear(g);
  const float h = 1e-2f;
  for (int axis = 0; axis < 3; ++axis) {
    Vec3 e(0, 0, 0);
    (axis == 0 ? e.x : axis == 1 ? e.y : e.z) = h;
    const double fd = (f(x0 + e) - f(x0 - e)) / (2.0 * h);
    const double want = axis == 0 ? world.x : axis == 1 ? world.y : world.z;
    EXPECT_NEAR(fd, want, 1e-4 * (1 + std::fabs(want))) << "axis " << axis;
  }
}

TEST(PlacedGrid, RotatedAndFlippedGridsRenderTheWorldsImage) {
  const std::array<int, 9> identity{1, 0, 0, 0, 1, 0, 0, 0, 1};
  const std::vector<std::array<int, 9>> turns = {
      {-1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, -1, 0, 1, 0, 0, 0, 0, 1}, {0, 1, 0, 0, 0, -1, 1, 0, 0}};
  const GridRenderer world(placed(identity));
  for (const Case& c : cases()) {
    RenderOptions o;
    o.width = o.height = 24;
    o.threads = 2;
    o.seed = 3;
    c.set(o);
    const Image want = world.render(c.tf, test::oblique_camera(), o);
    double signal = 0;
    for (float x : want.rgba) signal = std::fmax(signal, double(x));
    ASSERT_GT(signal, 0.05) << c.name << ": the scene must show something";
    for (const auto& D : turns) {
      const auto v = placed(D);
      const Image got = GridRenderer(v).render(c.tf, test::oblique_camera(), o);
      EXPECT_LT(test::max_abs_diff(got, want), 2e-4)
          << c.name << ", direction " << D[0] << D[1] << D[2] << D[3] << D[4] << D[5] << D[6] << D[7] << D[8];
    }
  }
  // The placement matters: the flipped grid read as axis-aligned (its
  // direction dropped) renders the mirrored field.
  auto flipped = placed(turns[0]);
  GridGeometry g = flipped->geometry();
  g.direction = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  g.origin = Vec3(0, 0, 0);
  const auto mirrored =
      make_float_volume(g,
                        std::make_shared<std::vector<float>>(flipped->view<float>().data,
                                                             flipped->view<float>().data + flipped->sample_count()),
                        "mirrored");
  RenderOptions o;
  o.width = o.height = 24;
  o.threads = 2;
  EXPECT_GT(test::max_abs_diff(GridRenderer(mirrored).render(test::blob_tf(), test::oblique_camera(), o),
                               world.render(test::blob_tf(), test::oblique_camera(), o)),
            0.05);
}

// A rotation by angles that are not quarter turns: the field f = z (world),
// which trilinear interpolation and central differences reproduce exactly on
// any lattice, so every sample's normal is +z in the world, seen through a
// grid turned 30 degrees about z and 20 about x, against the axis-aligned
// grid. The TF makes the slab 0.3 <= z <= 0.7 a homogeneous medium inside
// both boxes where the camera looks (as in
// SingleScatter.RotatedGridMatchesAxisAligned, whose derivation bounds the
// unshaded radiance's difference by 2 x 1.1e-4 from the midpoint error at
// tau's kinks). Shading multiplies each sample's source by at most
// glow + kd E (1 + ks) < 2.5 here, and the shadow march's optical depth to
// the light errs by the same kink bound, so 1e-3 bounds the difference
// (measured: 1.8e-5). A light or normal left in the grid's frame changes n.l
// by sin 30 x: 0.1 and more (checked below).
TEST(PlacedGrid, GeneralRotationShadesAsTheWorld) {
  const float sigma = 2.0f, a = 0.6f;
  const TransferFunction tf({{0.29f, a, a, a, 0}, {0.3f, a, a, a, sigma}, {0.7f, a, a, a, sigma}, {0.71f, a, a, a, 0}},
                            false);
  const auto flat = test::unit_volume(21, [](float, float, float z) { return z; });
  const auto rotated = test::rotated_z_volume();
  const GridGeometry& geo = rotated->geometry();
  ASSERT_TRUE(orthonormal(geo.direction));
  Camera cam = test::top_camera();
  cam.parallel_scale = 0.25f;
  RenderOptions o;
  o.width = o.height = 16;
  o.step = 0.002f;
  o.threads = 2;
  o.shading = "blinn-phong";
  o.lights = {"directional:0.5,0.2,-1:1", "point:0.9,0.1,1.5:0.6"};
  o.shadows = true;
  const Image want = GridRenderer(flat).render(tf, cam, o);
  const Image got = GridRenderer(rotated).render(tf, cam, o);
  EXPECT_LT(test::max_abs_diff(got, want), 1e-3);
  // The same grid with its lights in the grid's frame: far off.
  RenderOptions off = o;
  const GridPlacement place(geo);
  const Vec3 d = place.direction(normalize(Vec3(0.5f, 0.2f, -1)));
  const Vec3 p = place.point(Vec3(0.9f, 0.1f, 1.5f));
  off.lights = {"directional:" + std::to_string(d.x) + "," + std::to_string(d.y) + "," + std::to_string(d.z) + ":1",
                "point:" + std::to_string(p.x) + "," + std::to_string(p.y) + "," + std::to_string(p.z) + ":0.6"};
  EXPECT_GT(test::max_abs_diff(GridRenderer(flat).render(tf, cam, off), want), 0.05);
}

// A sheared direction matrix has no rigid frame: emission goes through the
// lattice in index space (IndexLattice, render/lattice_ea.h). A shear of x
// along y keeps z = o_z + h k, so the field f = z is exact on it, and the
// slab closed form of SingleScatter.RotatedGridMatchesAxisAligned holds:
// L = a (1 - e^{-sigma 0.41}), within 2e-4 (the exact scheme's error at
// tau's four kinks, dt = 0.002), with each grid scheme. Shaded (Lambert,
// Blinn-Phong; a directional and a point light), the normal is the world
// gradient of f = z, (0, 0, 1), as on the axis-aligned grid of the same
// field: the two images agree within 2e-4 (the same kinks; central
// differences are exact for a linear field, and A^-T maps them exactly up
// to rounding). What the lattice does not take (contour presence here) is
// refused by name.
TEST(PlacedGrid, ShearedGridsRenderOnTheirIndexLattice) {
  const float sigma = 2.0f, a = 0.6f;
  const TransferFunction tf({{0.29f, a, a, a, 0}, {0.3f, a, a, a, sigma}, {0.7f, a, a, a, sigma}, {0.71f, a, a, a, 0}},
                            false);
  const int n = 21;
  const float h = 0.075f;  // the box spans 1.5 in y and z, 1.5 + 0.45 in x
  GridGeometry geo;
  geo.dims = {n, n, n};
  geo.spacing = Vec3(h, h, h);
  geo.direction = {1, 0.3f, 0, 0, 1, 0, 0, 0, 1};
  geo.origin = Vec3(-0.5f, -0.25f, -0.25f);
  ASSERT_FALSE(orthonormal(geo.direction));
  auto samples = std::make_shared<std::vector<float>>(size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        (*samples)[size_t(i) + size_t(n) * (size_t(j) + size_t(n) * size_t(k))] = geo.origin.z + h * float(k);
  const auto v = make_float_volume(geo, samples, "sheared");
  GridGeometry flat_geo = geo;
  flat_geo.direction = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  flat_geo.dims = {31, n, n};  // wide enough in x to cover the window at every depth
  flat_geo.origin = Vec3(-0.8f, -0.25f, -0.25f);
  auto flat_samples = std::make_shared<std::vector<float>>(size_t(31) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < 31; ++i)
        (*flat_samples)[size_t(i) + size_t(31) * (size_t(j) + size_t(n) * size_t(k))] = geo.origin.z + h * float(k);
  const auto flat = make_float_volume(flat_geo, flat_samples, "flat");
  Camera cam = test::top_camera();
  cam.parallel_scale = 0.25f;  // the window [0.25, 0.75]^2, inside the box at every depth of the slab
  RenderOptions o;
  o.width = o.height = 16;
  o.step = 0.002f;
  o.threads = 2;
  const double L = a * (1 - std::exp(-double(sigma) * 0.41));
  for (const char* scheme : {"exact", "riemann", "taylor"}) {
    o.scheme = scheme;
    const Image img = GridRenderer(v).render(tf, cam, o);
    const double bound = std::string(scheme) == "exact" ? 2e-4 : 2e-3;  // riemann, taylor: first order in dt
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) ASSERT_NEAR(img.pixel(x, y)[0], L, bound) << scheme << " " << x << "," << y;
  }
  o.scheme = "exact";
  for (const char* model : {"lambert", "blinn-phong"}) {
    o.shading = model;
    o.gradient_storage = "on-the-fly";
    o.lights = {"directional:0.3,0.2,-1:1", "point:0.5,0.5,1.5:0.5"};
    const Image sheared = GridRenderer(v).render(tf, cam, o), want = GridRenderer(flat).render(tf, cam, o);
    EXPECT_GT(sheared.pixel(8, 8)[0], 1.2 * L * 0.15) << model << ": lit beyond the glow";
    EXPECT_LE(test::max_abs_diff(sheared, want), 2e-4) << model;
  }
  o.shading = "lambert";
  o.presence = "contour";
  try {
    GridRenderer(v).render(tf, cam, o);
    ADD_FAILURE() << "contour presence on a sheared grid must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sheared"), std::string::npos) << e.what();
  }
}

// A grid sheared in every index axis (i along x; j along (0.3, 1, 0); k
// along (0.2, 0.25, 1)) holding the world-affine field f(x) = g . x, and an
// axis-aligned grid over its world bounds (widened by two voxels) holding the
// same field. f is affine in the index coordinates too, so both trilinear
// interpolants are f itself, the isosurface f = q is the world plane g . x =
// q, and every gradient estimator is exact on either grid.
struct ShearedAndFlat {
  static constexpr int n = 17;
  static constexpr float h = 0.05f;
  Vec3 g = Vec3(0.3f, 0.4f, 0.85f);
  std::shared_ptr<Volume> sheared, flat;
  Affine3 to_index;
  Vec3 centre;
  ShearedAndFlat() {
    GridGeometry geo;
    geo.dims = {n, n, n};
    geo.spacing = Vec3(h, h, h);
    geo.direction = {1, 0.3f, 0.2f, 0, 1, 0.25f, 0, 0, 1};
    geo.origin = Vec3(0.1f, 0.05f, 0.1f);
    const Affine3 a = geo.index_to_world();
    to_index = a.inverse();
    centre = a(Vec3(0.5f * (n - 1), 0.5f * (n - 1), 0.5f * (n - 1)));
    auto f = [this](Vec3 x) { return dot(g, x); };
    auto samples = std::make_shared<std::vector<float>>(size_t(n) * n * n);
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
          (*samples)[size_t(i) + size_t(n) * (size_t(j) + size_t(n) * size_t(k))] =
              f(a(Vec3(float(i), float(j), float(k))));
    sheared = make_float_volume(geo, samples, "sheared");
    const Bbox wb = geo.world_bounds();
    GridGeometry fg;
    fg.spacing = geo.spacing;
    fg.origin = wb.lo - Vec3(2 * h, 2 * h, 2 * h);
    for (int ax = 0; ax < 3; ++ax) fg.dims[size_t(ax)] = int64_t(std::ceil((wb.hi[ax] - wb.lo[ax]) / h)) + 5;
    auto fs = std::make_shared<std::vector<float>>(size_t(fg.dims[0] * fg.dims[1] * fg.dims[2]));
    for (int64_t k = 0; k < fg.dims[2]; ++k)
      for (int64_t j = 0; j < fg.dims[1]; ++j)
        for (int64_t i = 0; i < fg.dims[0]; ++i)
          (*fs)[size_t(i + fg.dims[0] * (j + fg.dims[1] * k))] = f(fg.origin + Vec3(float(i), float(j), float(k)) * h);
    flat = make_float_volume(fg, fs, "flat");
  }
  // Where the ray meets the plane f = q, in the sheared grid's index
  // coordinates; false when it runs parallel to it.
  bool plane_hit(const Ray& r, float q, Vec3& u) const {
    const double gd = dot(g, r.d);
    if (std::fabs(gd) < 1e-6) return false;
    const double t = (q - dot(g, r.o)) / gd;
    u = to_index(r.o + r.d * float(t));
    return t > 0;
  }
  // The least distance of u inside the index box (negative: outside).
  static float inside(Vec3 u) {
    float m = 1e30f;
    for (int ax = 0; ax < 3; ++ax) m = std::fmin(m, std::fmin(u[ax], float(n - 1) - u[ax]));
    return m;
  }
  Camera camera() const {
    Camera c;
    c.position = centre + Vec3(0.5f, -0.6f, 1.8f);
    c.focal_point = centre;
    c.view_up = Vec3(0, 1, 0);
    c.view_angle = 30;
    return c;
  }
};

// Exact isosurfaces on a sheared grid: the rays traced in index space (A^-1),
// the normals the index-space gradients mapped by A^-T (VoxelFrame::placed).
// Every pixel whose ray meets the plane more than a voxel inside the
// sheared grid shows it as the axis-aligned grid does (shaded Blinn-Phong
// under a directional and a point light, central and Sobel gradients: the
// same normal g/|g| and hit point, so float rounding only, 1e-4); where it
// meets the plane more than a voxel outside, the sheared grid shows the
// background (alpha 0); with a clip plane the surface ends at the cut.
TEST(PlacedGrid, ShearedGridsTraceExactIsosurfaces) {
  const ShearedAndFlat s;
  const float q = dot(s.g, s.centre);
  const TransferFunction tf({{0.0f, 0.9f, 0.6f, 0.3f, 1}, {2.0f, 0.9f, 0.6f, 0.3f, 1}}, false);
  RenderOptions o = test::exact_options(40, 40);
  o.isovalues = {q};
  o.iso_opacity = 0.7f;
  o.shading = "blinn-phong";
  o.lights = {"directional:-0.3,0.2,-1:1", "point:1.2,0.2,1.6:0.6"};
  o.gradient_storage = "on-the-fly";
  const Camera cam = s.camera();
  const CameraView view = cam.view();
  for (const char* estimator : {"central", "sobel"}) {
    o.gradient = estimator;
    const Image got = GridRenderer(s.sheared).render(tf, cam, o), want = GridRenderer(s.flat).render(tf, cam, o);
    int in = 0, out = 0;
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 40; ++x) {
        Vec3 u;
        if (!s.plane_hit(view.ray(x, y, 40, 40), q, u)) continue;
        const float m = ShearedAndFlat::inside(u);
        if (m > 1) {
          ++in;
          for (int c = 0; c < 4; ++c)
            EXPECT_NEAR(got.pixel(x, y)[c], want.pixel(x, y)[c], 1e-4) << estimator << " " << x << "," << y;
          EXPECT_NEAR(got.pixel(x, y)[3], 0.7, 1e-6);
        } else if (m < -1) {
          ++out;
          EXPECT_NEAR(got.pixel(x, y)[3], 0, 1e-6) << estimator << " " << x << "," << y;
        }
      }
    EXPECT_GT(in, 200) << estimator;
    EXPECT_GT(out, 50) << estimator;
  }
  // Clipped (a plane keeping x >= the centre's x, world): the surface ends
  // at the cut (the clip region mapped to index coordinates).
  o.gradient = "central";
  RenderOptions cut = o;
  cut.clip_planes = {"1,0,0," + std::to_string(-s.centre.x)};
  const Image clipped = GridRenderer(s.sheared).render(tf, cam, cut);
  int kept = 0, gone = 0;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) {
      Vec3 u;
      if (!s.plane_hit(view.ray(x, y, 40, 40), q, u) || ShearedAndFlat::inside(u) < 1) continue;
      const float side = s.sheared->geometry().index_to_world()(u).x - s.centre.x;
      if (std::fabs(side) < 0.1f) continue;
      ++(side > 0 ? kept : gone);
      EXPECT_NEAR(clipped.pixel(x, y)[3], side > 0 ? 0.7 : 0.0, 1e-6) << x << "," << y;
    }
  EXPECT_GT(kept, 50);
  EXPECT_GT(gone, 50);
  // And the gradient matters: the lights see the plane's normal.
  RenderOptions unlit = o;
  unlit.shading = "none";
  EXPECT_GT(
      test::max_abs_diff(GridRenderer(s.sheared).render(tf, cam, o), GridRenderer(s.sheared).render(tf, cam, unlit)),
      0.05);
}

// The sampled surface terms on a sheared grid (light/shade.h SurfaceTerms
// through light/affine_shade.h): a 2D TF, iso and boundary presence and a
// lighting TF read the world gradient A^-T g (|g| = 0.986 on this field)
// as the axis-aligned grid's. Each TF here is non-zero only in the slab
// |f - q| < 0.1, and pixels whose ray crosses the slab a voxel inside the
// sheared grid are compared: the same integrand along the same ray, on
// lattices started at different entries (the exact scheme's error,
// second order in the step where the terms are smooth; the gaussian's cut
// at 3 sigma and presence's shell edges are first order: 1e-3 with step
// 0.0005). A gradient mapped wrongly would miss the 2D TF's gaussian in
// |g| (sigma 0.05) and the lighting TF's band: checked against the image
// without them.
TEST(PlacedGrid, ShearedGridsTakeTwoDimensionalTfsPresenceAndLightingTfs) {
  const ShearedAndFlat s;
  const float q = dot(s.g, s.centre);
  auto num = [](float x) { return std::to_string(x); };
  const TransferFunction tf({{q - 0.11f, 0.8f, 0.6f, 0.4f, 0},
                             {q - 0.1f, 0.8f, 0.6f, 0.4f, 6},
                             {q + 0.1f, 0.8f, 0.6f, 0.4f, 6},
                             {q + 0.11f, 0.8f, 0.6f, 0.4f, 0}},
                            false);
  RenderOptions base = test::exact_options(32, 32);
  base.background = {0.1f, 0.1f, 0.1f};
  base.step = 0.0005f;
  base.lights = {"directional:-0.3,0.2,-1:1"};
  std::vector<std::pair<std::string, RenderOptions>> cases;
  {
    RenderOptions o = base;
    o.tf2d = std::make_shared<TransferFunction2D>(
        parse_transfer_function_2d(R"({"primitives": [{"shape": "gaussian", "center": [)" + num(q) +
                                       R"(, 0.986], "sigma": [0.04, 0.05], "color": [0.2, 0.7, 0.9], "tau": 8}]})",
                                   "test"));
    cases.push_back({"tf2d", o});
  }
  {
    RenderOptions o = base;
    o.shading = "lambert";
    o.presence = "iso";
    o.presence_value = q;
    o.presence_width = 0.06f;
    cases.push_back({"iso presence", o});
    o.presence = "boundary";
    o.presence_width = 0;
    o.presence_gradient = 2;  // presence |g| / 2 = 0.49
    cases.push_back({"boundary presence", o});
  }
  {
    RenderOptions o = base;
    o.shading = "blinn-phong";
    o.lighting_tf = std::make_shared<TransferFunction2D>(parse_lighting_transfer_function(
        R"({"distance": 0.05, "primitives": [{"shape": "rectangle", "value": [)" + num(q - 0.2f) + ", " +
            num(q + 0.2f) + R"(], "gradient": [0.9, 1.1], "diffuse": 0.2, "specular": 0}]})",
        "test", o.lighting_tf_distance));
    cases.push_back({"lighting tf", o});
  }
  const Camera cam = s.camera();
  const CameraView view = cam.view();
  for (const auto& [name, o] : cases) {
    const Image got = GridRenderer(s.sheared).render(tf, cam, o), want = GridRenderer(s.flat).render(tf, cam, o);
    int in = 0;
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) {
        const Ray ray = view.ray(x, y, 32, 32);
        Vec3 ua, ub;
        if (!s.plane_hit(ray, q - 0.11f, ua) || !s.plane_hit(ray, q + 0.11f, ub) || ShearedAndFlat::inside(ua) < 1 ||
            ShearedAndFlat::inside(ub) < 1)
          continue;
        ++in;
        for (int c = 0; c < 4; ++c)
          EXPECT_NEAR(got.pixel(x, y)[c], want.pixel(x, y)[c], 1e-3) << name << " " << x << "," << y;
      }
    EXPECT_GT(in, 100) << name;
    RenderOptions plain = base;
    if (name != "tf2d") plain.shading = o.shading;
    EXPECT_GT(test::max_abs_diff(got, GridRenderer(s.sheared).render(tf, cam, plain)), 0.02) << name << " matters";
  }
  // Boundary presence's default reference is the largest |A^-T g| over the
  // grid: here |g| everywhere, so the presence is 1 and the image the
  // plain Lambert one (a reference above |g|, as the index-space gradient's
  // length over the spacing would be, dims it).
  RenderOptions lit = base, boundary = base;
  lit.shading = boundary.shading = "lambert";
  boundary.presence = "boundary";
  EXPECT_LT(test::max_abs_diff(GridRenderer(s.sheared).render(tf, cam, boundary),
                               GridRenderer(s.sheared).render(tf, cam, lit)),
            1e-5);
}

// Refraction on a sheared grid (snell: the plane f = q between n = 1 on the
// camera's side and 1.4 beyond; a TF that absorbs and glows only in the
// slab |f - q| < 0.05 about it): where a pixel's ray meets the plane three
// voxels inside the sheared grid at less than 60 degrees from its normal,
// the reflected and the refracted path (bent toward the normal) cross the
// slab within two voxels of the hit, inside both grids, and the image is
// the axis-aligned grid's (the same interface normal, Fresnel weights and
// slab chords; the pieces start at different box entries, so their samples
// differ: the exact scheme's error at the TF's kinks, 2e-4). The continuous
// model with an index graded from 1 to 1.3 across the slab is compared the
// same way: its leapfrog steps start at the box entries too, and n' jumps
// at the slab's faces, so the two paths differ at first order in the step
// (measured 1.1e-3, 4.0e-4, 2.6e-4 at steps 0.004, 0.002, 0.001; below
// 2e-4 at the 0.0005 used). Snell's law and Fresnel's weights on the
// sheared grid itself: Refraction.ShearedGridRefractsAtTheWorldsPlane.
TEST(PlacedGrid, ShearedGridsRefract) {
  const ShearedAndFlat s;
  const float q = dot(s.g, s.centre);
  const TransferFunction tf({{q - 0.06f, 0.2f, 0.5f, 0.9f, 0},
                             {q - 0.05f, 0.2f, 0.5f, 0.9f, 3},
                             {q + 0.05f, 0.9f, 0.5f, 0.2f, 3},
                             {q + 0.06f, 0.9f, 0.5f, 0.2f, 0}},
                            false);
  RenderOptions o = test::exact_options(32, 32);
  o.background = {0.3f, 0.3f, 0.3f};
  o.step = 0.0005f;
  const Camera cam = s.camera();
  const CameraView view = cam.view();
  RenderOptions snell = o;
  snell.refraction = "snell";
  snell.isovalues = {q};
  snell.refraction_indices = {1.4f, 1.0f};  // below q, above (the camera's side)
  RenderOptions graded = o;
  graded.refraction = "continuous";
  graded.refraction_index = {{q - 0.05f, 1.3f}, {q + 0.05f, 1.0f}};
  const Vec3 normal = normalize(s.g);
  for (const RenderOptions* r : {&snell, &graded}) {
    const Image got = GridRenderer(s.sheared).render(tf, cam, *r), want = GridRenderer(s.flat).render(tf, cam, *r);
    int in = 0;
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) {
        Vec3 u;
        const Ray ray = view.ray(x, y, 32, 32);
        if (!s.plane_hit(ray, q, u) || ShearedAndFlat::inside(u) < 3 || std::fabs(dot(ray.d, normal)) < 0.5f) continue;
        ++in;
        for (int c = 0; c < 4; ++c)
          EXPECT_NEAR(got.pixel(x, y)[c], want.pixel(x, y)[c], 2e-4) << r->refraction.name() << " " << x << "," << y;
      }
    EXPECT_GT(in, 100);
    // The bending is seen: not the straight-ray image.
    EXPECT_GT(test::max_abs_diff(got, GridRenderer(s.sheared).render(tf, cam, o)), 0.01) << r->refraction.name();
  }
}

}  // namespace
}  // namespace optivol

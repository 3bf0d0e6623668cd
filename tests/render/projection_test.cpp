// Maximum, minimum and average intensity projection (render/projection.h)
// on grids and meshes, against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "optivol/error.h"
#include "optivol/field/tetrahedralize.h"
#include "optivol/io/formats.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/render/mesh_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

// f = 0.2 + 0.6 z over the unit cube: linear, so trilinear reconstruction
// and every tet of its tetrahedralization hold it exactly, and along any
// ray it is linear: the maximum and minimum lie where the ray enters and
// leaves the cube, and the mean is their midpoint.
float ramp(float, float, float z) { return 0.2f + 0.6f * z; }

// colour and tau linear in the value over [0, 1].
TransferFunction ramp_tf() {
  return TransferFunction({{0.0f, 0.1f, 0.9f, 0.3f, 0.5f}, {1.0f, 0.9f, 0.2f, 0.6f, 4.5f}}, false);
}

// The closed form of one pixel: the ray through the pixel centre (the same
// camera model, in double), its entry and exit in the unit cube, the value
// projected, and a v = 1 - exp(-tau(v) u), L = a c(v) + (1 - a) B.
struct Expected {
  bool hit = false;
  double L[3] = {0, 0, 0}, alpha = 0;
};
Expected closed_form(const Camera& cam, int x, int y, int w, int h, EstimatorKind kind, double u, const double B[3]) {
  const CameraView v = cam.view();
  const Ray r = v.ray(x, y, w, h);
  double t0 = 0, t1 = 1e30;
  const double o[3] = {r.o.x, r.o.y, r.o.z}, d[3] = {r.d.x, r.d.y, r.d.z};
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (o[a] < 0 || o[a] > 1) return {};
      continue;
    }
    double ta = (0 - o[a]) / d[a], tb = (1 - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::fmax(t0, ta);
    t1 = std::fmin(t1, tb);
  }
  Expected e;
  if (!(t0 < t1)) {
    for (int c = 0; c < 3; ++c) e.L[c] = B[c];
    return e;
  }
  e.hit = true;
  const double f0 = 0.2 + 0.6 * (o[2] + d[2] * t0), f1 = 0.2 + 0.6 * (o[2] + d[2] * t1);
  const double val = kind == EstimatorKind::Mip     ? std::fmax(f0, f1)
                     : kind == EstimatorKind::Minip ? std::fmin(f0, f1)
                                                    : 0.5 * (f0 + f1);
  const double tau = 0.5 + 4.0 * val, c[3] = {0.1 + 0.8 * val, 0.9 - 0.7 * val, 0.3 + 0.3 * val};
  e.alpha = 1 - std::exp(-tau * u);
  for (int k = 0; k < 3; ++k) e.L[k] = e.alpha * c[k] + (1 - e.alpha) * B[k];
  return e;
}

// Every pixel of an oblique view against the closed form, on the grid and
// on its tetrahedralization, for MIP, MinIP and the average. The bound:
// float rounding of the ray set-up and of the entry/exit points (a few 1e-7
// of the unit cube) times the TF's slopes (below 10 per unit), and the
// average's sum over the lattice pieces in double: 1e-5. The unit distance
// u = 0.5 (a TF loaded with tf_unit_distance 0.5) enters the opacity.
TEST(Projection, ExtremesAndMeanOfALinearFieldMatchTheClosedForm) {
  const auto v = test::unit_volume(17, ramp);
  const auto mesh = tetrahedralize(*v, GridSplit::Kuhn6);
  TransferFunction tf = ramp_tf();
  tf.set_unit_distance(0.5f);
  const GridRenderer grid(v);
  const MeshRenderer cells(mesh);
  const double B[3] = {0.05, 0.1, 0.2};
  const Camera cam = test::oblique_camera();
  for (const char* est : {"mip", "minip", "average"}) {
    RenderOptions o = test::exact_options(20, 20);
    o.estimator = est;
    o.background = {0.05f, 0.1f, 0.2f};
    for (int pass = 0; pass < 2; ++pass) {
      const Image img = pass == 0 ? grid.render(tf, cam, o) : cells.render(tf, cam, o);
      int hits = 0;
      for (int y = 0; y < 20; ++y)
        for (int x = 0; x < 20; ++x) {
          const Expected e = closed_form(cam, x, y, 20, 20, o.estimator, 0.5, B);
          hits += e.hit;
          const float* p = img.pixel(x, y);
          for (int c = 0; c < 3; ++c)
            ASSERT_NEAR(p[c], e.L[c], 1e-5) << est << (pass ? " mesh" : " grid") << " pixel " << x << "," << y;
          ASSERT_NEAR(p[3], e.alpha, 1e-5) << est << (pass ? " mesh" : " grid");
        }
      EXPECT_GT(hits, 100) << "the cube fills much of the view";
    }
  }
}

// The projections see values where tau is 0 (empty space for emission):
// a field whose maximum lies in a region the TF leaves transparent shows
// that maximum's colour with opacity 0 under MIP, i.e. the background, and
// the minimum of a field that is 0.5 everywhere but one voxel is 0.5.
TEST(Projection, EmptySpaceForEmissionStillCounts) {
  const auto v = test::unit_volume(9, [](float x, float y, float z) {
    const float r2 = (x - 0.5f) * (x - 0.5f) + (y - 0.5f) * (y - 0.5f) + (z - 0.5f) * (z - 0.5f);
    return r2 < 1e-4f ? 1.0f : 0.5f;
  });
  // Opaque white at 0.5, transparent at 1.
  const TransferFunction tf({{0.0f, 1, 1, 1, 50}, {0.6f, 1, 1, 1, 50}, {0.61f, 1, 0, 0, 0}, {1.0f, 1, 0, 0, 0}}, false);
  RenderOptions o = test::exact_options();
  o.estimator = "mip";
  const Image mip = GridRenderer(v).render(tf, test::axis_camera(), o);
  EXPECT_NEAR(mip.pixel(0, 0)[3], 0.0, 1e-6) << "the maximum, 1, is transparent";
  o.estimator = "minip";
  const Image minip = GridRenderer(v).render(tf, test::axis_camera(), o);
  EXPECT_NEAR(minip.pixel(0, 0)[3], 1 - std::exp(-50.0), 1e-6);
  EXPECT_NEAR(minip.pixel(0, 0)[0], 1, 1e-5);
}

// A rescaled volume with a negative slope: the maximum of the values is the
// minimum of the stored samples; the image is that of the float volume of
// the values (1e-5: the values' float rounding).
TEST(Projection, NegativeRescaleProjectsTheValues) {
  auto f32 = test::unit_volume(13, test::blobs);
  auto bytes = std::make_shared<std::vector<uint8_t>>(f32->sample_count());
  auto values = std::make_shared<std::vector<float>>(f32->sample_count());
  for (size_t i = 0; i < bytes->size(); ++i) {
    (*bytes)[i] = uint8_t(std::lround(255 * f32->value_at(i)));
    (*values)[i] = float(-1.0 / 255 * (*bytes)[i] + 1.0);
  }
  auto stored = std::make_shared<Volume>(DType::U8, f32->geometry(), bytes->data(), bytes, "stored");
  stored->set_rescale(-1.0 / 255, 1.0);
  const auto data = make_float_volume(f32->geometry(), values, "values");
  for (const char* est : {"mip", "minip", "average"}) {
    RenderOptions o = test::exact_options(16, 16);
    o.estimator = est;
    const Image want = GridRenderer(data).render(test::blob_tf(), test::oblique_camera(), o);
    const Image got = GridRenderer(stored).render(test::blob_tf(), test::oblique_camera(), o);
    EXPECT_LE(test::max_abs_diff(want, got), 1e-5) << est;
    EXPECT_GT(test::max_abs_diff(want, Image(16, 16)), 0.05) << est << ": something is visible";
  }
}

// MIP and MinIP pass the macrocells whose value range cannot change the
// extreme so far (render/projection.h): the image is bit for bit the one
// without skipping (--no-skip), on the blob field and on the MRI head, and
// fewer samples are taken.
TEST(Projection, SkippingCellsLeavesMipAndMinipExact) {
  const std::string ch2 = test::data("ch2.nii.gz");
  ASSERT_TRUE(std::ifstream(ch2).good()) << "run scripts/fetch-data.sh";
  const auto head = read_volume(ch2);
  const TransferFunction head_tf({{0.0f, 0, 0, 0, 0}, {255.0f, 1, 1, 1, 0.05f}}, false);
  Camera cam;
  cam.position = Vec3(300, 250, 120);
  cam.focal_point = Vec3(0, -17, 19);
  cam.view_up = Vec3(0, 0, 1);
  struct Scene {
    std::shared_ptr<const Volume> v;
    TransferFunction tf;
    Camera cam;
  };
  const std::vector<Scene> scenes = {{test::unit_volume(33, test::blobs), test::blob_tf(), test::oblique_camera()},
                                     {head, head_tf, cam}};
  for (const Scene& sc : scenes)
    for (const char* est : {"mip", "minip"}) {
      RenderOptions o = test::exact_options(40, 40);
      o.estimator = est;
      o.jitter = true;
      RenderStats with, without;
      const GridRenderer r(sc.v);
      const Image a = r.render(sc.tf, sc.cam, o, &with);
      o.empty_space_skipping = false;
      const Image b = r.render(sc.tf, sc.cam, o, &without);
      EXPECT_EQ(test::max_abs_diff(a, b), 0.0) << est << " " << sc.v->source();
      EXPECT_LT(with.samples, without.samples) << est << " " << sc.v->source();
    }
}

// Options that have no meaning for a projection are errors naming them.
TEST(Projection, ShadingAndSurfacesAreRefused) {
  const auto v = test::unit_volume(5, ramp);
  RenderOptions o = test::exact_options();
  o.estimator = "mip";
  o.shading = "blinn-phong";
  try {
    GridRenderer(v).render(ramp_tf(), test::axis_camera(), o);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("shading"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("mip"), std::string::npos) << e.what();
  }
  o = test::exact_options();
  o.estimator = "average";
  o.isovalues = {0.5f};
  EXPECT_THROW(MeshRenderer(tetrahedralize(*v, GridSplit::Kuhn6)).render(ramp_tf(), test::axis_camera(), o), Error);
}

}  // namespace
}  // namespace optivol

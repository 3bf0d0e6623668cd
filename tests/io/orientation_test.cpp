// Every volume where its file says it is (issue 14, part 1): the index-to-world
// affines optivol reads against those of the software that wrote or reads the
// files (nibabel, teem's unu, VTK: scripts/derive-orientation.py), the world
// frames, and the same anatomy in another index order rendering the same
// image.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "json_file.h"
#include "optivol/error.h"
#include "optivol/field/tetrahedralize.h"
#include "optivol/io/formats.h"
#include "optivol/render/grid_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

using test::data;

nlohmann::json reference() {
  const std::string p = data("orientation/reference.json");
  if (!std::ifstream(p).good()) return nullptr;
  return test::json_file(p);
}

#define REQUIRE_REFERENCE(ref) \
  if (ref.is_null()) GTEST_FAIL() << "missing " << data("orientation/reference.json") << ": run scripts/fetch-data.sh"

// The reference affine in optivol's RAS world: NIfTI's in millimetres
// (nibabel keeps the file's unit; unit_scale converts), NRRD's in its space
// (LPS: x and y negated; LAS: x negated), VTK's as is (no anatomy).
void reference_in_ras(const nlohmann::json& e, double M[9], double t[3]) {
  const std::string frame = e["frame"];
  const double s = e["unit_scale"];
  const double fx = frame == "LPS" || frame == "LAS" ? -1 : 1, fy = frame == "LPS" ? -1 : 1;
  const double f[3] = {fx, fy, 1};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) M[3 * r + c] = f[r] * s * e["affine"][r][c].get<double>();
    t[r] = f[r] * s * e["affine"][r][3].get<double>();
  }
}

double sum(const Volume& v) {
  double s = 0;
  for (size_t i = 0; i < v.sample_count(); ++i) s += v.value_at(i);
  return s;
}

// Each file's affine as its writer (or nibabel, reading it) has it. optivol
// holds the placement as float spacing (column lengths), float unit
// directions and a float origin: each entry of D diag(s) is within 2 float
// roundings of the double affine (relative 2^-23 of the column's length), and
// the offset within one of its magnitude; 4e-7 leaves twice that. The
// orientation codes must be nibabel's aff2axcodes, and the samples the file's
// (their sum, exact for integer samples: 1e-9 relative covers float sums).
TEST(Orientation, AffinesMatchTheWritersOwn) {
  const auto ref = reference();
  REQUIRE_REFERENCE(ref);
  int nifti = 0, nrrd = 0, vti = 0;
  for (const auto& e : ref["entries"]) {
    const std::string name = e["name"], file = e["file"];
    SCOPED_TRACE(name + " (" + file + ", reference by " + e["by"].get<std::string>() + ")");
    const auto v = read_volume(data(file));
    const GridGeometry& g = v->geometry();
    for (int a = 0; a < 3; ++a) EXPECT_EQ(g.dims[size_t(a)], e["shape"][a].get<int64_t>());
    double M[9], t[3];
    reference_in_ras(e, M, t);
    const Affine3 got = g.index_to_world();
    for (int c = 0; c < 3; ++c) {
      const double len = std::sqrt(M[c] * M[c] + M[3 + c] * M[3 + c] + M[6 + c] * M[6 + c]);
      for (int r = 0; r < 3; ++r)
        EXPECT_NEAR(got.m[3 * r + c], M[3 * r + c], 4e-7 * len) << "M[" << r << "][" << c << "]";
    }
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(got.t[r], t[r], 4e-7 * std::fabs(t[r]) + 1e-12) << "t[" << r << "]";
    if (e.contains("axcodes")) {
      EXPECT_EQ(orientation_code(g), e["axcodes"].get<std::string>());
    }
    const double s = e["sum"];
    EXPECT_NEAR(sum(*v), s, 1e-9 * std::fabs(s));
    if (e.contains("corners")) {
      // VTK's own index-to-physical map of the 8 corners.
      for (int c = 0; c < 8; ++c) {
        const Vec3 p = got(Vec3(c & 1 ? float(g.dims[0] - 1) : 0.0f, c & 2 ? float(g.dims[1] - 1) : 0.0f,
                                c & 4 ? float(g.dims[2] - 1) : 0.0f));
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(p[a], e["corners"][c][a].get<double>(), 1e-5) << "corner " << c;
      }
    }
    const std::string by = e["by"];
    nifti += by.rfind("nibabel", 0) == 0;
    nrrd += by.rfind("teem", 0) == 0;
    vti += by.rfind("VTK", 0) == 0;
  }
  // The set the issue names: mricron-data's flipped templates, qform and
  // sform cases, NIfTI-2; NRRD in three spaces; a VTK direction matrix.
  EXPECT_GE(nifti, 18);
  EXPECT_GE(nrrd, 4);
  EXPECT_EQ(vti, 1);
}

// mricron-data's AICHAmc.nii.gz (sform x row -2, 0, 0, offset +90): x bounds
// [-90, 90] as the file says, not [90, 270].
TEST(Orientation, FlippedTemplateIsWhereItsFileSaysItIs) {
  const std::string p = data("mricron/AICHAmc.nii.gz");
  if (!std::ifstream(p).good()) GTEST_FAIL() << "missing " << p << ": run scripts/fetch-data.sh";
  const auto v = read_volume(p);
  const Bbox b = v->geometry().world_bounds();
  EXPECT_FLOAT_EQ(b.lo.x, -90);
  EXPECT_FLOAT_EQ(b.hi.x, 90);
  EXPECT_FLOAT_EQ(b.lo.y, -126);
  EXPECT_FLOAT_EQ(b.hi.y, 90);
  EXPECT_EQ(orientation_code(v->geometry()), "LAS");
  EXPECT_EQ(v->geometry().frame, AnatomicalFrame::RAS);
}

// --world: an LPS file read in LPS keeps its coordinates; read in RAS it has
// x and y negated; a RAS file read in LPS likewise; index space is the bare
// lattice; files without anatomy keep theirs in both anatomical frames.
TEST(Orientation, WorldFramesConvertOnlyDeclaredAnatomy) {
  const auto ref = reference();
  REQUIRE_REFERENCE(ref);
  for (const auto& e : ref["entries"]) {
    const std::string name = e["name"];
    if (name != "nrrd_lps_rotated" && name != "ch2" && name != "direction_vti") continue;
    SCOPED_TRACE(name);
    const std::string file = data(e["file"].get<std::string>());
    const GridGeometry ras = read_volume(file, WorldFrame::RAS)->geometry();
    const GridGeometry lps = read_volume(file, WorldFrame::LPS)->geometry();
    const GridGeometry idx = read_volume(file, WorldFrame::Index)->geometry();
    const bool anatomy = name != "direction_vti";
    const Affine3 a = ras.index_to_world(), b = lps.index_to_world();
    for (int r = 0; r < 3; ++r) {
      const float f = anatomy && r < 2 ? -1.0f : 1.0f;
      for (int c = 0; c < 3; ++c) EXPECT_EQ(b.m[3 * r + c], f * a.m[3 * r + c]);
      EXPECT_EQ(b.t[r], f * a.t[r]);
    }
    EXPECT_EQ(ras.frame, anatomy ? AnatomicalFrame::RAS : AnatomicalFrame::None);
    EXPECT_EQ(lps.frame, anatomy ? AnatomicalFrame::LPS : AnatomicalFrame::None);
    EXPECT_TRUE(idx.axis_aligned());
    EXPECT_EQ(idx.spacing, Vec3(1, 1, 1));
    EXPECT_EQ(idx.origin, Vec3(0, 0, 0));
  }
  EXPECT_THROW(parse_world_frame("scanner", "--world"), Error);
}

// A grid tetrahedralized (field/tetrahedralize.h) keeps its placement: each
// point at the affine's image of its index (nibabel's rotated qform here),
// within the rounding of the affine's three products and sums (the mesh
// sources round without FMA contraction, this test with it): 1e-6 relative.
TEST(Orientation, TetrahedralizedGridsKeepTheirPlacement) {
  const std::string p = data("orientation/qform_rotated.nii.gz");
  if (!std::ifstream(p).good()) GTEST_FAIL() << "missing " << p << ": run scripts/fetch-data.sh";
  const auto v = read_volume(p);
  const GridGeometry& g = v->geometry();
  ASSERT_FALSE(g.axis_aligned());
  const auto mesh = tetrahedralize(*v, GridSplit::Kuhn6);
  const Affine3 a = g.index_to_world();
  size_t n = 0;
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (int64_t j = 0; j < g.dims[1]; ++j)
      for (int64_t i = 0; i < g.dims[0]; ++i, ++n) {
        const Vec3 want = a(Vec3(float(i), float(j), float(k)));
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(mesh->points[n][c], want[c], 1e-6 * (std::fabs(want[c]) + 1));
      }
  EXPECT_EQ(n, mesh->points.size());
}

// Placements that are no placement: a zero column, a singular matrix,
// non-finite entries; each an error naming the file.
TEST(Orientation, DegenerateAffinesAreErrors) {
  GridGeometry g;
  g.dims = {2, 2, 2};
  const double t[3] = {0, 0, 0};
  auto expect = [&](const double* M, const char* what) {
    try {
      set_index_to_world(g, M, t, "file.nii");
      FAIL() << "expected an error: " << what;
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("file.nii"), std::string::npos) << m;
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
  };
  const double zero_col[9] = {1, 0, 0, 0, 0, 0, 0, 0, 1};
  expect(zero_col, "zero step");
  const double singular[9] = {1, 1, 0, 1, 1, 0, 0, 0, 1};
  expect(singular, "singular");
  const double nan[9] = {1, 0, 0, 0, NAN, 0, 0, 0, 1};
  expect(nan, "not finite");
  // A NRRD whose space directions are dependent.
  const std::string p = std::string(::testing::TempDir()) + "optivol_singular.nrrd";
  {
    std::ofstream f(p, std::ios::binary);
    f << "NRRD0004\ntype: uint8\ndimension: 3\nspace: LPS\nsizes: 2 2 2\n"
         "space directions: (1,0,0) (2,0,0) (0,0,1)\nencoding: raw\n\n12345678";
  }
  try {
    read_volume(p);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("singular"), std::string::npos) << e.what();
  }
}

// The same anatomy stored in other index orders and formats: ch2.nii.gz,
// nibabel's reorientation of it to P, I, L axes (permuted and flipped), its
// NIfTI-2 copy, and teem's NRRD of its samples in LPS coordinates. With
// --no-jitter each ray meets samples at the same world points: the rigid
// frames of the permuted and flipped grids (render/grid_placement.h) move no
// float beyond the camera's mapping (signed permutations), so what differs is
// the rounding of the ray-box distances and of the sample positions, whose
// voxel coordinates (up to 500 here) carry an error of a few 1e-5 voxel, and
// of the gradients' sums. Through the MRI's steepest edges (255 per voxel)
// that moves a sample's value by 1e-2 at most, a change of 1e-5 in opacity
// under this TF; measured: 2e-6 unshaded, 2e-5 shaded (the normals of noisy
// data amplify it). Bound 1e-4, a thousand times below the difference a
// mirrored or turned render makes (checked below). (Before VoxelMap::linear
// the ray's voxel velocity lost the bits of d below its origin's magnitude:
// errors of 1e-2 voxel after 300 steps, 2.6e-3 between these images.)
TEST(Orientation, SameAnatomyInOtherIndexOrdersRendersTheSameImage) {
  const std::string base = data("ch2.nii.gz");
  if (!std::ifstream(base).good() || !std::ifstream(data("orientation/ch2_pil.nii.gz")).good())
    GTEST_FAIL() << "missing ch2 data: run scripts/fetch-data.sh";
  const TransferFunction tf(
      {{0, 0, 0, 0, 0}, {40, 0.9f, 0.6f, 0.4f, 0}, {120, 1, 0.9f, 0.8f, 0.05f}, {255, 1, 1, 1, 0.2f}}, false);
  Camera cam;
  cam.position = Vec3(260, 180, 120);  // right, anterior, superior of the head (RAS)
  cam.focal_point = Vec3(0, -17, 19);
  cam.view_up = Vec3(0, 0, 1);
  cam.view_angle = 40;
  for (const char* shading : {"none", "blinn-phong"}) {
    RenderOptions o;
    o.width = o.height = 48;
    o.jitter = false;
    o.threads = 2;
    o.shading = shading;
    o.lights = {"headlight"};
    const Image want = GridRenderer(read_volume(base)).render(tf, cam, o);
    double signal = 0;
    for (float x : want.rgba) signal = std::fmax(signal, double(x));
    ASSERT_GT(signal, 0.2) << "the head must be visible";
    for (const char* other :
         {"orientation/ch2_pil.nii.gz", "orientation/ch2_nifti2.nii.gz", "orientation/ch2_lps.nrrd"}) {
      const Image got = GridRenderer(read_volume(data(other))).render(tf, cam, o);
      EXPECT_LT(test::max_abs_diff(got, want), 1e-4) << other << ", shading " << shading;
    }
    // Read without its placement (index space, re-placed at ch2's spacing and
    // origin), the reoriented file renders another image.
    auto pil = read_volume(data("orientation/ch2_pil.nii.gz"), WorldFrame::Index);
    GridGeometry g = pil->geometry();
    g.origin = read_volume(base)->geometry().origin;
    auto bare = std::make_shared<Volume>(pil->dtype(), g, pil->data(), pil, "bare");
    EXPECT_GT(test::max_abs_diff(GridRenderer(bare).render(tf, cam, o), want), 0.1) << shading;
  }
}

}  // namespace
}  // namespace optivol

// More of VTK's volume formats (issue 14, part 5), written by VTK's writers,
// h5py and netCDF4 (scripts/derive-vtk-formats.py): partitioned and
// multiblock image data, VTKHDF, NetCDF-CF, and --field picking arrays and
// vector components.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/render/mesh_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

using test::data;
#define REQUIRE_FORMATS() \
  if (!std::ifstream(data("vtkformats/done")).good()) GTEST_FAIL() << "run scripts/fetch-data.sh"

// heart.vti as a 2-piece .pvti, a 2-block .vtm, VTKHDF and NetCDF-CF: the
// same lattice (dims, spacing, origin: the NetCDF coordinate axes were
// written in double, 1e-6) and every sample equal.
TEST(VtkFormats, PartitionedHdfAndNetcdfImagesReadAsTheWholeVolume) {
  REQUIRE_FORMATS();
  const auto base = read_volume(data("heart.vti"));
  for (const char* f : {"vtkformats/heart_2pieces.pvti", "vtkformats/heart_blocks.vtm", "vtkformats/heart.vtkhdf",
                        "vtkformats/heart.nc"}) {
    SCOPED_TRACE(f);
    const auto v = read_volume(data(f));
    const GridGeometry &g = v->geometry(), &b = base->geometry();
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(g.dims[size_t(a)], b.dims[size_t(a)]);
      EXPECT_NEAR(g.spacing[a], b.spacing[a], 1e-6);
      EXPECT_NEAR(g.origin[a], b.origin[a], 1e-6);
    }
    ASSERT_EQ(v->sample_count(), base->sample_count());
    size_t differ = 0;
    for (size_t i = 0; i < v->sample_count(); ++i) differ += v->value_at(i) != base->value_at(i);
    EXPECT_EQ(differ, 0u);
  }
}

// A point array of 3 components v = (x, y^2, x + z) and a scalar s = 10 z:
// --field picks either, a component by index or letter, or the magnitude,
// each against the closed form at every sample's position (1e-5: float32
// storage). A vector without a component is an error naming the choices;
// a field on a format of one scalar is an error.
TEST(VtkFormats, FieldPicksAnArrayAComponentOrTheMagnitude) {
  REQUIRE_FORMATS();
  const std::string f = data("vtkformats/vectors.vti");
  auto read = [&](const std::string& field) {
    VolumeReadOptions o;
    o.field = field;
    return read_volume(f, o);
  };
  struct Case {
    const char* field;
    std::function<double(double, double, double)> want;
  };
  const std::vector<Case> cases = {
      {"v:0", [](double x, double, double) { return x; }},
      {"v:y", [](double, double y, double) { return y * y; }},
      {"v:2", [](double x, double, double z) { return x + z; }},
      {"v:magnitude",
       [](double x, double y, double z) { return std::sqrt(x * x + y * y * y * y + (x + z) * (x + z)); }},
      {"s", [](double, double, double z) { return 10 * z; }},
  };
  for (const Case& c : cases) {
    const auto v = read(c.field);
    const GridGeometry& g = v->geometry();
    const Affine3 a = g.index_to_world();
    size_t i = 0;
    for (int64_t k = 0; k < g.dims[2]; ++k)
      for (int64_t j = 0; j < g.dims[1]; ++j)
        for (int64_t n = 0; n < g.dims[0]; ++n, ++i) {
          const Vec3 p = a(Vec3(float(n), float(j), float(k)));
          ASSERT_NEAR(v->value_at(i), c.want(p.x, p.y, p.z), 1e-5) << c.field << " at " << i;
        }
  }
  try {
    read("");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("3 components"), std::string::npos) << m;
    EXPECT_NE(m.find("v:magnitude"), std::string::npos) << m;
  }
  EXPECT_THROW(read("w"), Error);
  EXPECT_THROW(read("v:3"), Error);
  VolumeReadOptions o;
  o.field = "x";
  EXPECT_THROW(read_volume(data("ch2.nii.gz"), o), Error);
}

// On meshes the components are fields of their own: NAME:x is NAME:0 and
// NAME:magnitude is NAME_magnitude (the same image, bit for bit).
TEST(VtkFormats, MeshFieldComponentsByLetterAndMagnitude) {
  REQUIRE_FORMATS();
  const MeshRenderer r(read_mesh(data("disk_out_ref.ex2")));
  const TransferFunction tf({{-25.0f, 0.1f, 0.2f, 0.9f, 0.05f}, {25.0f, 0.9f, 0.3f, 0.1f, 0.2f}}, false);
  Camera cam;
  cam.position = Vec3(0, -30, 10);
  cam.focal_point = Vec3(0, 0, 0);
  cam.view_up = Vec3(0, 0, 1);
  RenderOptions o = test::exact_options(16, 16);
  auto img = [&](const char* field) {
    RenderOptions p = o;
    p.field = field;
    return r.render(tf, cam, p);
  };
  EXPECT_EQ(test::max_abs_diff(img("V:x"), img("V:0")), 0.0);
  EXPECT_EQ(test::max_abs_diff(img("V:magnitude"), img("V_magnitude")), 0.0);
  EXPECT_GT(test::max_abs_diff(img("V:0"), img("V:2")), 1e-3) << "the components differ";
}

// What optivol does with what VTK returns (docs/reliability.md): files that
// VTK's own writers produced and its readers read without complaint
// (scripts/derive-vtk-bad.py), but that hold no renderable volume, are
// refused with an error naming the file and the problem; a 6-component
// point array is kept as its magnitude (sqrt of the row's sum of squares:
// sqrt(55) for the row 0..5) and its six components.
TEST(VtkFormats, WhatVtkReturnsIsCheckedBeforeUse) {
  if (!std::ifstream(data("vtkbad/done")).good()) GTEST_FAIL() << "run scripts/fetch-data.sh";
  struct Case {
    const char* file;
    const char* says;
  };
  const Case cases[] = {
      {"no_scalars.vti", "no point scalars in the image data"},
      {"flat.vti", "dimension 2 is 1; a volume needs at least 2 samples"},
      {"vectors_only.vti", "point array 'v' has 3 components: choose one"},
      {"nan_scalars.vti", "NaN sample at (1,1,1)"},
      {"empty.vtu", "no volume cells"},
      {"surface_only.vtu", "no volume cells (tetrahedra, hexahedra, wedges, pyramids) in the mesh (2 other cells"},
      {"no_fields.vtu", "the mesh has no point or cell field to render"},
      {"nan_point.vtu", "a point is not finite"},
      {"nan_field.vtu", "field 'f' holds a NaN or infinite value"},
  };
  for (const Case& c : cases) {
    const std::string f = data(std::string("vtkbad/") + c.file);
    try {
      if (!is_mesh_file(f)) {
        read_volume(f);
      } else {
        // A mesh with no field is refused when it is rendered (the field to
        // render is chosen then).
        const MeshRenderer r(read_mesh(f));
        const TransferFunction tf({{0.0f, 0.0f, 0.0f, 0.0f, 0.0f}, {3.0f, 1.0f, 1.0f, 1.0f, 1.0f}}, false);
        Camera cam;
        cam.position = Vec3(0.3f, -3, 0.3f);
        cam.focal_point = Vec3(0.3f, 0.3f, 0.3f);
        cam.view_up = Vec3(0, 0, 1);
        r.render(tf, cam, test::exact_options(8, 8));
      }
      ADD_FAILURE() << c.file << " was read";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(f + ": ", 0), 0u) << m;
      EXPECT_NE(m.find(c.says), std::string::npos) << m;
    }
  }
  const auto m = read_mesh(data("vtkbad/six_components.vtu"));
  const MeshField* mag = nullptr;
  int components = 0;
  for (const MeshField& fd : m->fields) {
    if (fd.name == "t_magnitude") mag = &fd;
    if (fd.name.rfind("t:", 0) == 0) ++components;
  }
  ASSERT_NE(mag, nullptr);
  EXPECT_EQ(components, 6);
  // Rows 6i..6i+5 (points renumbered at finalize, so compared as a set).
  std::vector<float> got = mag->values;
  std::sort(got.begin(), got.end());
  const double want[4] = {55, 451, 1279, 2539};
  ASSERT_EQ(got.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(got[size_t(i)], std::sqrt(want[i]), 1e-4) << i;
}

}  // namespace
}  // namespace optivol

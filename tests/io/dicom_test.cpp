// DICOM series through GDCM (io/dicom/dicom_reader.cpp) against series that
// other software wrote (scripts/derive-dicom.py): pydicom's oblique,
// tilted-gantry CT and its copies re-encoded by DCMTK (JPEG-LS, RLE, JPEG
// lossless) and GDCM (JPEG 2000), an Enhanced CT multi-frame file, mixed
// series in one folder, varying rescales, a missing slice, and vtk-dicom's
// niftitodicom of ch2.nii.gz, which must read back as the NIfTI volume; a
// list of files as its folder.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/util/mapped_file.h"
#include "test_util.h"

namespace optivol {
namespace {

std::string data(const std::string& name) { return test::data_dir() + "/" + name; }

nlohmann::json reference() {
  const std::string p = data("dicom/reference.json");
  if (!std::ifstream(p).good()) return nullptr;
  return nlohmann::json::parse(read_text_file(p));
}
#define REQUIRE_REFERENCE(ref) \
  if (ref.is_null()) GTEST_FAIL() << "missing " << data("dicom/reference.json") << ": run scripts/fetch-data.sh"

std::shared_ptr<Volume> read(const std::string& rel, const std::string& series = "",
                             WorldFrame world = WorldFrame::LPS) {
  VolumeReadOptions o;
  o.world = world;
  o.series = series;
  return read_volume(data(rel), o);
}

double sum(const Volume& v) {
  double s = 0;
  for (size_t i = 0; i < v.sample_count(); ++i) s += v.value_at(i);
  return s;
}

// Placement and values as the writer gave them, in DICOM's LPS frame. The
// in-plane columns are the written direction cosines times PixelSpacing
// (float spacing and unit directions: within 2 roundings, 4e-7 of the
// column's length); the slice column is the mean step between the sorted
// positions, which the writer printed to 10 digits (1e-9 relative, far
// below the float bound). Values: slope * stored + intercept summed, exact
// for the integer series (int16 samples, intercept -1024), 1e-6 relative
// for the float ones (one float rounding per sample).
TEST(Dicom, SeriesMatchTheWritersGeometryAndValues) {
  const auto ref = reference();
  REQUIRE_REFERENCE(ref);
  int checked = 0;
  const auto base = read("dicom/ct");
  for (const auto& [name, e] : ref.items()) {
    if (e["kind"] == "nifti") continue;
    SCOPED_TRACE(name + (e.contains("transfer_syntax") ? " (" + e["transfer_syntax"].get<std::string>() + ")" : ""));
    const auto v = read(e["path"], e["kind"] == "series" ? e["series"].get<std::string>() : "");
    const GridGeometry& g = v->geometry();
    EXPECT_EQ(g.frame, AnatomicalFrame::LPS);
    for (int a = 0; a < 3; ++a) EXPECT_EQ(g.dims[size_t(a)], e["dims"][a].get<int64_t>());
    const Affine3 A = g.index_to_world();
    for (int c = 0; c < 3; ++c) {
      double len = 0;
      for (int r = 0; r < 3; ++r) len += std::pow(e["affine_lps"][r][c].get<double>(), 2);
      len = std::sqrt(len);
      for (int r = 0; r < 3; ++r)
        EXPECT_NEAR(A.m[3 * r + c], e["affine_lps"][r][c].get<double>(), 4e-7 * len) << r << "," << c;
    }
    for (int r = 0; r < 3; ++r) {
      const double t = e["affine_lps"][r][3];
      EXPECT_NEAR(A.t[r], t, 4e-7 * std::fabs(t) + 1e-9);
    }
    const double s = e["sum"];
    const bool floats = e["varying_rescale"].get<bool>();
    EXPECT_EQ(v->dtype(), floats ? DType::F32 : (name == "mr" ? DType::U16 : DType::I16));
    EXPECT_NEAR(sum(*v), s, floats ? 1e-6 * std::fabs(s) : 0.0);
    if (!floats && name != "mr") {
      EXPECT_EQ(v->slope(), 1.0);
      EXPECT_EQ(v->intercept(), -1024.0);
      // Decoded samples equal the uncompressed series', one by one.
      ASSERT_EQ(v->sample_count(), base->sample_count());
      size_t differ = 0;
      for (size_t i = 0; i < v->sample_count(); ++i) differ += v->stored_at(i) != base->stored_at(i);
      EXPECT_EQ(differ, 0u);
    }
    ++checked;
  }
  EXPECT_EQ(checked, 8);  // ct, mr, four encodings, the multi-frame file, varying rescales
  // In the default RAS world the same series has x and y negated.
  const Affine3 lps = base->geometry().index_to_world(),
                ras = read("dicom/ct", "", WorldFrame::RAS)->geometry().index_to_world();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(ras.m[3 * r + c], (r < 2 ? -1.0f : 1.0f) * lps.m[3 * r + c]);
    EXPECT_EQ(ras.t[r], (r < 2 ? -1.0f : 1.0f) * lps.t[r]);
  }
}

// vtk-dicom's niftitodicom wrote ch2.nii.gz as an MR series, its columns and
// rows reordered for viewing: read back (both into RAS), every DICOM sample
// sits on a NIfTI sample (the index maps differ by a signed permutation and
// integer offsets: positions within 1e-3 voxel) and holds its value.
TEST(Dicom, NiftiToDicomSeriesReadsBackAsTheNifti) {
  const std::string dir = data("dicom/ch2_mr");
  if (!std::ifstream(data("ch2.nii.gz")).good() || !std::ifstream(data("dicom/reference.json")).good())
    GTEST_FAIL() << "missing data: run scripts/fetch-data.sh";
  const auto dcm = read_volume(dir);
  const auto nii = read_volume(data("ch2.nii.gz"));
  const GridGeometry &gd = dcm->geometry(), &gn = nii->geometry();
  ASSERT_EQ(gd.dims[0] * gd.dims[1] * gd.dims[2], gn.dims[0] * gn.dims[1] * gn.dims[2]);
  const Bbox bd = gd.world_bounds(), bn = gn.world_bounds();
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(bd.lo[a], bn.lo[a], 1e-4);
    EXPECT_NEAR(bd.hi[a], bn.hi[a], 1e-4);
  }
  const Affine3 to_nii = gn.index_to_world().inverse(), from_dcm = gd.index_to_world();
  size_t off_lattice = 0, differ = 0;
  for (int64_t k = 0; k < gd.dims[2]; ++k)
    for (int64_t j = 0; j < gd.dims[1]; ++j)
      for (int64_t i = 0; i < gd.dims[0]; ++i) {
        const Vec3 u = to_nii(from_dcm(Vec3(float(i), float(j), float(k))));
        const int64_t a = std::lround(u.x), b = std::lround(u.y), c = std::lround(u.z);
        if (std::fabs(u.x - float(a)) > 1e-3f || std::fabs(u.y - float(b)) > 1e-3f ||
            std::fabs(u.z - float(c)) > 1e-3f || a < 0 || b < 0 || c < 0 || a >= gn.dims[0] || b >= gn.dims[1] ||
            c >= gn.dims[2]) {
          ++off_lattice;
          continue;
        }
        const size_t di = size_t(i + gd.dims[0] * (j + gd.dims[1] * k));
        const size_t ni = size_t(a + gn.dims[0] * (b + gn.dims[1] * c));
        differ += dcm->value_at(di) != nii->value_at(ni);
      }
  EXPECT_EQ(off_lattice, 0u);
  EXPECT_EQ(differ, 0u);
}

// A folder of two series: the error lists both (UID, modality, size,
// description); each is read by its SeriesInstanceUID; an unknown UID is an
// error listing them; a single slice names the series it belongs to.
TEST(Dicom, MixedFolderListsItsSeriesAndReadsTheChosenOne) {
  const auto ref = reference();
  REQUIRE_REFERENCE(ref);
  const std::string ct = ref["ct"]["series"], mr = ref["mr"]["series"];
  try {
    read("dicom/mixed");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("2 series"), std::string::npos) << m;
    EXPECT_NE(m.find(ct), std::string::npos) << m;
    EXPECT_NE(m.find(mr), std::string::npos) << m;
    EXPECT_NE(m.find("CT 24 x 20 x 12"), std::string::npos) << m;
    EXPECT_NE(m.find("--series"), std::string::npos) << m;
  }
  EXPECT_EQ(read("dicom/mixed", mr)->geometry().dims[2], 5);
  EXPECT_EQ(read("dicom/mixed", ct)->geometry().dims[2], 12);
  EXPECT_THROW(read("dicom/mixed", "1.2.3"), Error);
  // One slice of the CT given: the CT series of its folder.
  std::string slice;
  for (const auto& f : std::filesystem::directory_iterator(data("dicom/mixed")))
    if (f.path().filename().string().rfind("ct_", 0) == 0) slice = f.path().string();
  ASSERT_FALSE(slice.empty());
  const auto v = read_volume(slice);
  EXPECT_EQ(v->geometry().dims[2], 12);
  EXPECT_EQ(sum(*v), ref["ct"]["sum"].get<double>());
}

// A list of files (--volume DIR/*.dcm, the scene's array) reads as the
// folder does: the CT's twelve files given in reverse and in a shuffled
// order make the same volume, sample for sample and in placement (the
// slices sorted by position, not by name or order given); the mixed
// folder's files list both series and read the chosen one; a file that is
// not a DICOM image, one given twice, or a folder inside the list are
// errors naming that file.
TEST(Dicom, AListOfFilesReadsAsItsFolder) {
  const auto ref = reference();
  REQUIRE_REFERENCE(ref);
  auto files_of = [](const std::string& dir) {
    std::vector<std::string> f;
    for (const auto& e : std::filesystem::directory_iterator(data(dir))) f.push_back(e.path().string());
    std::sort(f.begin(), f.end());
    return f;
  };
  VolumeReadOptions o;
  const auto folder = read_volume(data("dicom/ct"), o);
  std::vector<std::string> files = files_of("dicom/ct");
  ASSERT_EQ(files.size(), 12u);
  std::vector<std::string> reversed(files.rbegin(), files.rend()), shuffled = files;
  for (size_t i = 0; i + 1 < shuffled.size(); i += 2) std::swap(shuffled[i], shuffled[(i * 7 + 5) % 12]);
  for (const auto* list : {&files, &reversed, &shuffled}) {
    const auto v = read_volume(*list, o);
    ASSERT_EQ(v->sample_count(), folder->sample_count());
    const Affine3 a = v->geometry().index_to_world(), b = folder->geometry().index_to_world();
    for (int k = 0; k < 9; ++k) EXPECT_EQ(a.m[k], b.m[k]);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(a.t[k], b.t[k]);
    size_t differ = 0;
    for (size_t i = 0; i < v->sample_count(); ++i) differ += v->stored_at(i) != folder->stored_at(i);
    EXPECT_EQ(differ, 0u);
  }
  auto error_of = [&](const std::vector<std::string>& list, const std::string& series = "") {
    VolumeReadOptions so;
    so.series = series;
    try {
      read_volume(list, so);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const std::vector<std::string> mixed = files_of("dicom/mixed");
  const std::string m = error_of(mixed);
  EXPECT_NE(m.find("2 series"), std::string::npos) << m;
  EXPECT_NE(m.find(ref["mr"]["series"].get<std::string>()), std::string::npos) << m;
  VolumeReadOptions mr;
  mr.series = ref["mr"]["series"].get<std::string>();
  EXPECT_EQ(read_volume(mixed, mr)->geometry().dims[2], 5);
  std::vector<std::string> bad = files;
  bad.push_back(data("ch2.nii.gz"));
  std::string e = error_of(bad);
  EXPECT_NE(e.find("ch2.nii.gz"), std::string::npos) << e;
  EXPECT_NE(e.find("nifti"), std::string::npos) << e;
  bad = files;
  bad.push_back(data("dicom/reference.json"));  // a raw sidecar's extension, not a sidecar
  e = error_of(bad);
  EXPECT_NE(e.find("reference.json"), std::string::npos) << e;
  bad = files;
  bad.push_back(files[3]);
  e = error_of(bad);
  EXPECT_NE(e.find("listed twice"), std::string::npos) << e;
  EXPECT_NE(e.find(files[3]), std::string::npos) << e;
  bad = files;
  bad.push_back(data("dicom/mixed"));
  e = error_of(bad);
  EXPECT_NE(e.find("is a folder"), std::string::npos) << e;
}

// A series with a slice missing (positions 0, 2, 4, 8 mm): refused, naming
// the two slices and both spacings, not rendered stretched.
TEST(Dicom, NonUniformSliceSpacingIsAnError) {
  if (!std::ifstream(data("dicom/reference.json")).good()) GTEST_FAIL() << "run scripts/fetch-data.sh";
  try {
    read("dicom/uneven");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("not uniform"), std::string::npos) << m;
    EXPECT_NE(m.find("4.000000 mm"), std::string::npos) << m;
    EXPECT_NE(m.find("2.000000 mm"), std::string::npos) << m;
    EXPECT_NE(m.find("missing slice"), std::string::npos) << m;
  }
  // A folder without DICOM images.
  EXPECT_THROW(read_volume(data("orientation")), Error);
}

}  // namespace
}  // namespace optivol

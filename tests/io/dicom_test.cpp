// DICOM series through GDCM (io/dicom/dicom_reader.cpp) against series that
// other software wrote (scripts/derive-dicom.py): pydicom's oblique,
// tilted-gantry CT and its copies re-encoded by DCMTK (JPEG-LS, RLE, JPEG
// lossless) and GDCM (JPEG 2000), an Enhanced CT multi-frame file, mixed
// series in one folder, varying rescales, a missing slice, and vtk-dicom's
// niftitodicom of ch2.nii.gz, which must read back as the NIfTI volume; a
// list of files as its folder.
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <tuple>

#include "json_file.h"
#include "optivol/bulk_allocator.h"
#include "optivol/error.h"
#include "optivol/io/dicom/dicom_framing.h"
#include "optivol/io/dicom/worker_process.h"
#include "optivol/io/formats.h"
#include "optivol/util/mapped_file.h"
#include "test_util.h"

namespace optivol {
namespace {

using test::data;

nlohmann::json reference() {
  const std::string p = data("dicom/reference.json");
  if (!std::ifstream(p).good()) return nullptr;
  return test::json_file(p);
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
  EXPECT_EQ(checked, 11);  // ct, mr, seven encodings, the multi-frame file, varying rescales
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

// The framing check (io/dicom/dicom_framing.h) before GDCM: it passes every
// file that pydicom, DCMTK (implicit VR, explicit big endian, deflated,
// JPEG-LS, RLE, JPEG lossless), GDCM (JPEG 2000) and vtk-dicom wrote, so it
// refuses no valid file GDCM reads; all of them are read back in
// SeriesMatchTheWritersGeometryAndValues.
TEST(DicomFraming, PassesEveryFileThatOtherSoftwareWrote) {
  REQUIRE_REFERENCE(reference());
  size_t n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(data("dicom"))) {
    if (!e.is_regular_file() || e.path().extension() == ".json") continue;
    EXPECT_EQ(dicom_framing_problem(e.path().string()), "") << e.path();
    ++n;
  }
  EXPECT_EQ(n, 181u + 17u + 12u * 8 + 1 + 4 + 4);  // ch2_mr, mixed, the CT and 7 encodings, enhanced, 2 small
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}
std::string first_file(const std::string& dir) {
  std::vector<std::string> f;
  for (const auto& e : std::filesystem::directory_iterator(data(dir))) f.push_back(e.path().string());
  std::sort(f.begin(), f.end());
  return f.front();
}
// Offset of the last occurrence of `pattern` in `bytes` (a tag and VR as the
// standard encodes them), failing the test when there is none.
size_t find_last(const std::string& bytes, const std::string& pattern) {
  const size_t at = bytes.rfind(pattern);
  EXPECT_NE(at, std::string::npos);
  return at == std::string::npos ? 0 : at;
}
void put32(std::string& b, size_t at, uint32_t v, bool big = false) {
  for (int i = 0; i < 4; ++i) b[at + size_t(i)] = char(big ? v >> (24 - 8 * i) : v >> (8 * i));
}
// What the check says of `bytes` as a file, and what reading it says: the
// framing's message, naming the file, so GDCM never saw it.
std::string problem_of(const std::string& bytes) {
  const std::string f = "framing_test.dcm";
  set_memory_file(f, bytes);
  std::string p = dicom_framing_problem(f);
  try {
    read_volume(std::vector<std::string>{f, f}, VolumeReadOptions{});
    ADD_FAILURE() << "read without an error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(f + ": a malformed DICOM file: " + p), std::string::npos) << m;
  }
  clear_memory_files();
  return p;
}
std::string tag_pattern(const char* tag_vr_hex) {  // "e07f1000" -> bytes
  std::string out;
  for (const char* c = tag_vr_hex; c[0] && c[1]; c += 2) out += char(std::stoi(std::string(c, 2), nullptr, 16));
  return out;
}

// Lengths past the end, in each byte order: the pixel data's length set to
// 0xFFFFFFF0 (what GDCM would allocate, 4 GiB from a 1 KiB file in the fuzz
// campaign) is refused naming the element, its offset and the true bytes
// left, in explicit little endian, implicit VR and explicit big endian (a
// walk reading the wrong byte order would name another tag or length).
TEST(DicomFraming, LengthsPastTheEndAreRefusedInEveryByteOrder) {
  REQUIRE_REFERENCE(reference());
  struct Case {
    const char* dir;
    std::string pattern;  // the pixel data's tag (and VR)
    size_t length_at;     // the 32-bit length's offset from the tag
    bool big;
  } cases[] = {{"dicom/ct", tag_pattern("e07f10004f570000"), 8, false},
               {"dicom/ct_implicit", tag_pattern("e07f1000"), 4, false},
               {"dicom/ct_big_endian", tag_pattern("7fe000104f570000"), 8, true}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.dir);
    std::string b = file_bytes(first_file(c.dir));
    const size_t at = find_last(b, c.pattern);
    const size_t header = c.length_at + 4, left = b.size() - at - header;
    EXPECT_EQ(left, 24u * 20u * 2u);  // the CT's 24 x 20 int16 slice, nothing after it
    put32(b, at + c.length_at, 0xfffffff0u, c.big);
    EXPECT_EQ(problem_of(b), "(7FE0,0010) at byte " + std::to_string(at) + " claims 4294967280 bytes; " +
                                 std::to_string(left) + " are left");
  }
  // A value cut short (GDCM asserts on the stream's end), and a header cut.
  const std::string ct = file_bytes(first_file("dicom/ct"));
  const size_t px = find_last(ct, tag_pattern("e07f10004f570000"));
  EXPECT_EQ(problem_of(ct.substr(0, px + 12 + 100)),
            "(7FE0,0010) at byte " + std::to_string(px) + " claims 960 bytes; 100 are left");
  EXPECT_EQ(problem_of(ct.substr(0, px + 6)), "ends inside a data element's header at byte " + std::to_string(px));
}

// The file meta information GDCM asserts on: an undefined length or a
// sequence in group 0002 (gdcmFileMetaInformation.cxx's "Should not
// happen"), refused before it.
TEST(DicomFraming, AFileMetaInformationGdcmAssertsOnIsRefused) {
  REQUIRE_REFERENCE(reference());
  std::string b = file_bytes(first_file("dicom/ct"));
  const size_t version = find_last(b.substr(0, 256), tag_pattern("020001004f420000"));  // (0002,0001) OB
  put32(b, version + 8, 0xffffffffu);
  EXPECT_EQ(problem_of(b), "(0002,0001) at byte " + std::to_string(version) +
                               " in the file meta information has an undefined length (it must hold a value)");
  b[version + 4] = 'S';
  b[version + 5] = 'Q';
  put32(b, version + 8, 2);
  EXPECT_EQ(problem_of(b), "(0002,0001) at byte " + std::to_string(version) +
                               " in the file meta information has VR SQ (it must hold a value)");
  // A file that ends right after its meta information (GDCM reads one tag
  // past it and asserts on the end): its group length (0002,0000), a UL at
  // byte 132, says where the meta information ends.
  const std::string ct = file_bytes(first_file("dicom/ct"));
  ASSERT_EQ(ct.substr(132, 6), tag_pattern("02000000554c"));
  const size_t meta_end =
      144 + (uint8_t(ct[140]) | uint8_t(ct[141]) << 8 | uint8_t(ct[142]) << 16 | uint32_t(uint8_t(ct[143])) << 24);
  EXPECT_EQ(problem_of(ct.substr(0, meta_end)), "ends at byte " + std::to_string(meta_end) +
                                                    ", inside or right after the file meta information: no data set");
}

// Nested sequences (undefined lengths, items, delimiters) before the pixel
// data: 32 levels pass, deeper is refused (GDCM recurses once per level), and
// a sequence left open at the end is refused.
TEST(DicomFraming, NestingIsFollowedAndBounded) {
  REQUIRE_REFERENCE(reference());
  const std::string ct = file_bytes(first_file("dicom/ct"));
  const size_t px = find_last(ct, tag_pattern("e07f10004f570000"));
  auto nested = [&](int depth, bool closed) {
    std::string open, close;
    for (int i = 0; i < depth; ++i) {
      open += tag_pattern(
          "08001511"
          "5351"
          "0000"
          "ffffffff");  // (0008,1115) SQ, undefined length
      open += tag_pattern(
          "feff00e0"
          "ffffffff");  // item, undefined length
      close += tag_pattern(
          "feff0de0"
          "00000000"
          "feffdde0"
          "00000000");
    }
    return ct.substr(0, px) + open + (closed ? close + ct.substr(px) : "");
  };
  const std::string f = "nested.dcm";
  set_memory_file(f, nested(32, true));
  EXPECT_EQ(dicom_framing_problem(f), "");
  clear_memory_files();
  const std::string deep = problem_of(nested(33, true));
  EXPECT_EQ(deep.rfind("nests sequences more than 32 deep", 0), 0u) << deep;
  EXPECT_EQ(problem_of(nested(3, false)),
            "ends inside a sequence or encapsulated pixel data (no delimiter before the end)");
}

// A deflated data set (PS3.5 A.5) is inflated and walked: DCMTK's passes (and
// reads back, above); one that inflates past the memory limit (a deflate
// bomb: 24 MiB of zeros in about 100 KiB) and a corrupt stream are refused.
TEST(DicomFraming, DeflatedDataSetsAreInflatedWithinTheMemoryLimit) {
  REQUIRE_REFERENCE(reference());
  const std::string d = file_bytes(first_file("dicom/ct_deflated"));
  // The meta information ends where its group length (0002,0000), a UL at
  // byte 132 whose value is at 140, says.
  ASSERT_EQ(d.substr(132, 6), tag_pattern("02000000554c"));
  const size_t meta_end =
      144 + (uint8_t(d[140]) | uint8_t(d[141]) << 8 | uint8_t(d[142]) << 16 | uint32_t(uint8_t(d[143])) << 24);
  ASSERT_LT(meta_end, d.size());
  std::string zeros(size_t(24) << 20, '\0'), bomb(compressBound(uLong(zeros.size())), '\0');
  z_stream z{};
  ASSERT_EQ(deflateInit2(&z, 1, Z_DEFLATED, -MAX_WBITS, 9, Z_DEFAULT_STRATEGY), Z_OK);
  z.next_in = reinterpret_cast<Bytef*>(zeros.data());
  z.avail_in = uInt(zeros.size());
  z.next_out = reinterpret_cast<Bytef*>(bomb.data());
  z.avail_out = uInt(bomb.size());
  ASSERT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
  bomb.resize(z.total_out);
  deflateEnd(&z);
  EXPECT_LT(bomb.size(), size_t(128) << 10);
  set_memory_limit(size_t(16) << 20);
  EXPECT_EQ(problem_of(d.substr(0, meta_end) + bomb),
            "its deflate-encoded data set inflates past the memory limit (16.0 MiB)");
  set_memory_limit(0);
  std::string corrupt = d;
  corrupt[meta_end] = char(0xff);  // BFINAL = 1, BTYPE = 11: a reserved block type
  const std::string c = problem_of(corrupt);
  EXPECT_EQ(c.rfind("its deflate-encoded data set is corrupt (zlib: invalid block type)", 0), 0u) << c;
}

// Sample layouts optivol does not read are refused from the header, before
// GDCM decodes (and allocates for) them: BitsAllocated 12 (patched into two
// slices of the CT; its US value follows the tag, VR and 16-bit length) and
// SamplesPerPixel 3, each naming the file.
TEST(Dicom, SampleLayoutsOptivolDoesNotReadAreRefusedFromTheHeader) {
  REQUIRE_REFERENCE(reference());
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(data("dicom/ct"))) names.push_back(e.path().string());
  std::sort(names.begin(), names.end());
  for (const auto& [tag, value, what] :
       {std::tuple{"28000001555302001000", uint16_t(12),
                   std::string("has BitsAllocated 12; optivol reads 8, 16, 32 or 64 bits a sample")},
        std::tuple{"28000200555302000100", uint16_t(3), std::string("has 3 samples per pixel")}}) {
    std::vector<std::string> files;
    for (size_t i = 0; i < 2; ++i) {
      std::string b = file_bytes(names[i]);
      const std::string pattern = tag_pattern(tag);
      const size_t at = find_last(b, pattern);
      b[at + 8] = char(value & 0xff);
      b[at + 9] = char(value >> 8);
      files.push_back("layout_" + std::to_string(i) + ".dcm");
      set_memory_file(files.back(), b);
    }
    try {
      read_volume(files, VolumeReadOptions{});
      ADD_FAILURE() << "read";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("layout_0.dcm: " + what, 0), 0u) << e.what();
    }
    clear_memory_files();
  }
}

// GDCM's worker process (io/dicom/worker_process.h): an abort or a crash
// in it ends the worker, not the caller, who learns how and the worker's
// last stderr line; the next request forks a new worker; records come back
// whole and in order (1 MiB ones too, past a socket's buffer).
TEST(WorkerProcess, AnAbortOrACrashEndsTheWorkerAndTheNextRequestStartsANewOne) {
  WorkerProcess w([](WorkerProcess& self, char type, const std::string& request) {
    if (type == 'A') {
      std::fprintf(stderr, "first line\nlib.cxx:12: f: Assertion `x' failed.\n");
      std::abort();
    }
    if (type == 'S') std::raise(SIGSEGV);
    if (type == 'T') throw Error("thrown: " + request);
    self.put('R', request);
    self.put('B', std::string(size_t(1) << 20, 'b'));
  });
  auto answer = [&](char type, const std::string& req) {
    w.request(type, req);
    std::vector<std::string> got;
    char t = 0;
    std::string bytes;
    while (w.next(t, bytes)) {
      std::string r(1, t);  // (appended, not operator+: GCC 12's false -Wrestrict, its bug 105329)
      r += bytes.size() > 100 ? std::to_string(bytes.size()) : bytes;
      got.push_back(r);
    }
    return got;
  };
  EXPECT_EQ(answer('X', "hello"), (std::vector<std::string>{"Rhello", "B1048576"}));
  EXPECT_FALSE(w.failed());
  EXPECT_EQ(answer('A', ""), std::vector<std::string>{});
  EXPECT_TRUE(w.failed());
  EXPECT_EQ(w.failure(), "aborted (SIGABRT)");
  EXPECT_EQ(w.last_stderr_line(), "lib.cxx:12: f: Assertion `x' failed.");
  EXPECT_EQ(answer('X', "again"), (std::vector<std::string>{"Ragain", "B1048576"}));
  EXPECT_FALSE(w.failed());
  EXPECT_EQ(answer('S', ""), std::vector<std::string>{});
  EXPECT_EQ(w.failure(), "crashed (SIGSEGV)");
  EXPECT_EQ(answer('T', "x"), std::vector<std::string>{"Ethrown: x"});  // an exception: the worker lives on
  EXPECT_FALSE(w.failed());
  EXPECT_EQ(answer('X', "last"), (std::vector<std::string>{"Rlast", "B1048576"}));
}

// A worker that stops answering (a library looping forever) is killed once
// it has been silent for the request's limit; the caller learns that it did
// not answer, and the next request starts a new worker. The silence limit
// runs from the last byte: a worker that answers a record every 0.3 s
// lives through a request of 3 s under a 1.5 s limit (the 1.2 s margin
// is for a loaded machine's scheduling). No upper bound on the time is
// asserted (no timed tests); the kill must not come before the limit.
TEST(WorkerProcess, AWorkerSilentPastTheLimitIsKilledAndANewOneServesTheNextRequest) {
  WorkerProcess w([](WorkerProcess& self, char type, const std::string&) {
    if (type == 'H') {
      for (;;) ::pause();  // hangs, sending nothing
    }
    if (type == 'P') {
      for (int i = 0; i < 10; ++i) {
        ::usleep(300000);
        self.put('R', std::to_string(i));
      }
      return;
    }
    self.put('R', "ok");
  });
  auto records = [&](char type, double silence) {
    w.request(type, "", silence);
    int n = 0;
    char t = 0;
    std::string bytes;
    while (w.next(t, bytes)) ++n;
    return n;
  };
  EXPECT_EQ(records('X', 0.5), 1);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(records('H', 0.5), 0);
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0.5);
  EXPECT_TRUE(w.failed());
  EXPECT_EQ(w.failure(), "did not answer for 0.5 s (killed)");
  EXPECT_EQ(records('X', 0.5), 1);
  EXPECT_FALSE(w.failed());
  EXPECT_EQ(records('P', 1.5), 10);  // slow, but never silent for 1.5 s
  EXPECT_FALSE(w.failed());
  EXPECT_EQ(records('P', 1e300), 10);  // a limit past the clock's range is no limit
  EXPECT_FALSE(w.failed());
}

// An allocation past the worker's address-space limit (the memory limit
// plus, sanitized, the runtime's room: worker_process.cpp) ends the request:
// as bad_alloc in a release build (an 'E' record; the worker lives on), as
// AddressSanitizer's out-of-memory report in a sanitized one (the worker
// ends with the report's SUMMARY line). Then the same with the space used
// up first, as ASan's quarantine once left it in the fuzz target: release
// as before; sanitized, the report cannot map its own memory, and the
// worker dies ("Failed to mmap") or hangs in the report (clang's runtime),
// which the silence limit ends: either way the request ends.
TEST(WorkerProcess, AnAllocationPastTheLimitEndsTheRequestEvenWithTheSpaceUsedUp) {
  WorkerProcess w([](WorkerProcess& self, char type, const std::string&) {
    if (type == 'F') {
      size_t mapped = 0;
      for (size_t chunk = size_t(1) << 36; chunk >= 4096; chunk /= 2)  // fill to the limit
        while (::mmap(nullptr, chunk, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0) != MAP_FAILED)
          mapped += chunk;
      self.put('M', std::to_string(mapped));  // (short strings: no allocation)
    }
    std::vector<char> v(size_t(memory_limit()) * 2 + (size_t(1) << 30));  // past the limit
    self.put('V', "");
  });
  auto answer = [&](char type) {
    w.request(type, "", 5);
    std::string got;
    char t = 0;
    std::string bytes;
    while (w.next(t, bytes)) got += t;
    return got;
  };
  const bool sanitized = answer('A') != "E";
  if (sanitized) {
    EXPECT_TRUE(w.failed());
    EXPECT_FALSE(w.hung());
    EXPECT_NE(w.last_stderr_line().find("AddressSanitizer: out-of-memory"), std::string::npos) << w.last_stderr_line();
  }
  const std::string full = answer('F');
  EXPECT_EQ(full.substr(0, 1), "M");
  if (sanitized) {
    EXPECT_TRUE(w.failed());
  } else {
    EXPECT_EQ(full, "ME");
  }
  EXPECT_EQ(answer('A'), sanitized ? "" : "E");  // the next request is answered (by a new worker, sanitized)
}

// The processes this process forked (Linux: /proc/self/task/*/children).
std::vector<pid_t> child_processes() {
  std::vector<pid_t> out;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream in(task.path() / "children");
    pid_t p = 0;
    while (in >> p) out.push_back(p);
  }
  return out;
}

// GDCM's process stopped (SIGSTOP, as a GDCM that loops forever looks from
// outside): the read fails after --reader-timeout's silence with one line
// naming the file and saying GDCM did not answer; the next read, with the
// default limit, works in a new process. (The reader's default limit,
// 60 s + 1 s per MiB, is in io/formats.h.)
TEST(Dicom, AGdcmThatStopsAnsweringIsKilledAndTheErrorNamesTheFile) {
  REQUIRE_REFERENCE(reference());
  const double ct_sum = reference()["ct"]["sum"].get<double>();
  EXPECT_EQ(sum(*read("dicom/ct")), ct_sum);  // starts GDCM's process
  const std::vector<pid_t> workers = child_processes();
  ASSERT_EQ(workers.size(), 1u);
  ASSERT_EQ(::kill(workers[0], SIGSTOP), 0);
  set_reader_timeout(0.5, "test");
  try {
    read("dicom/ct");
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(data("dicom/ct/"), 0), 0u) << m;
    EXPECT_NE(m.find(": GDCM did not answer for 0.5 s (killed) while reading it"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  set_reader_timeout(0, "test");
  EXPECT_TRUE(child_processes().empty() || child_processes() != workers);  // the stopped one was reaped
  EXPECT_EQ(sum(*read("dicom/ct")), ct_sum);
  for (const double bad : {-1.0, std::nan(""), HUGE_VAL}) {
    try {
      set_reader_timeout(bad, "the test's limit");
      ADD_FAILURE() << bad << ": expected an error";
    } catch (const Error& e) {  // the message starts with the source it was given
      EXPECT_EQ(std::string(e.what()).rfind("the test's limit: ", 0), 0u) << e.what();
    }
  }
  EXPECT_EQ(reader_timeout(), 0);  // a refused value leaves the limit as it was
}

// A series whose last slice makes GDCM assert while decoding it (found by
// the dicom fuzz target; its framing is sound, so only GDCM's process
// meets it): one error naming that file, the assertion and SIGABRT, and the
// next read (the CT) works in a new process.
TEST(Dicom, AnAbortInsideGdcmIsReportedNamingTheFile) {
  REQUIRE_REFERENCE(reference());
  const std::string dir = std::string(OPTIVOL_SOURCE_DIR) + "/tests/data/gdcm/pixmap_assert/";
  std::vector<std::string> files;
  for (const char* f : {"s0.dcm", "s1.dcm", "s2.dcm", "s3.dcm"}) files.push_back(dir + f);
  try {
    read_volume(files, VolumeReadOptions{});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(dir + "s3.dcm: GDCM aborted (SIGABRT) while decoding it (", 0), 0u) << m;
    EXPECT_NE(m.find("gdcmPixmapReader.cxx"), std::string::npos) << m;
    EXPECT_NE(m.find("Assertion"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  EXPECT_EQ(sum(*read("dicom/ct")), reference()["ct"]["sum"].get<double>());
}

}  // namespace
}  // namespace optivol

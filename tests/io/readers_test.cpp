// Readers on real files (fetched from Debian packages by scripts/fetch-data.sh)
// and on broken ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "json_file.h"
#include "optivol/bulk_allocator.h"
#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/util/mapped_file.h"
#include "test_util.h"

namespace optivol {
namespace {

using test::data;

bool have(const std::string& name) { return std::ifstream(data(name)).good(); }

#define REQUIRE_DATA(name) \
  if (!have(name)) GTEST_FAIL() << "missing " << data(name) << ": run scripts/fetch-data.sh"

double sum(const Volume& v) {
  double s = 0;
  for (size_t i = 0; i < v.sample_count(); ++i) s += v.value_at(i);
  return s;
}

TEST(Readers, EveryFormatOfTheHeartVolumeMatchesTheReference) {
  // heart.vti from mayavi2, and the same samples written by VTK's MetaImage
  // writer and by scripts/derive-formats.py (NRRD raw/gzip/detached, big-endian raw).
  REQUIRE_DATA("heart_reference.json");
  const auto ref = test::json_file(data("heart_reference.json"));
  const auto base = read_volume(data("heart.vti"));
  for (const char* f : {"heart.vti", "heart.vtk", "heart_vtk.mha", "heart_vtk.mhd", "heart_raw.nrrd", "heart_gzip.nrrd",
                        "heart_detached.nhdr", "heart_sidecar.json"}) {
    SCOPED_TRACE(f);
    const auto v = read_volume(data(f));
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(v->geometry().dims[a], ref["dims"][a].get<int64_t>());
      EXPECT_FLOAT_EQ(v->geometry().spacing[a], ref["spacing"][a].get<float>());
      EXPECT_FLOAT_EQ(v->geometry().origin[a], ref["origin"][a].get<float>());
    }
    EXPECT_EQ(sum(*v), ref["sum"].get<double>());
    EXPECT_EQ(v->value_min(), ref["min"].get<float>());
    EXPECT_EQ(v->value_max(), ref["max"].get<float>());
    for (size_t i = 0; i < v->sample_count(); ++i) ASSERT_EQ(v->value_at(i), base->value_at(i)) << "sample " << i;
  }
}

TEST(Readers, NiftiCompressedAndPlainAgree) {
  REQUIRE_DATA("ch2_reference.json");
  const auto ref = test::json_file(data("ch2_reference.json"));
  const auto gz = read_volume(data("ch2.nii.gz"));
  const auto plain = read_volume(data("ch2.nii"));
  for (const auto* v : {gz.get(), plain.get()}) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(v->geometry().dims[a], ref["dims"][a].get<int64_t>());
      EXPECT_FLOAT_EQ(v->geometry().spacing[a], ref["pixdim"][a].get<float>());
      EXPECT_FLOAT_EQ(v->geometry().origin[a], ref["origin"][a].get<float>());
    }
    EXPECT_EQ(v->dtype(), DType::U8);
    EXPECT_EQ(sum(*v), ref["sum"].get<double>());
  }
}

// Writes `bytes` under the test's temporary folder and returns the path.
std::string temp_file(const std::string& name, const std::string& bytes) {
  const std::string p = ::testing::TempDir() + "/" + name;
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

TEST(Readers, NrrdSpacingsFieldAndByteSkip) {
  // The heart samples behind a header that uses 'spacings' instead of space
  // directions, with 'byte skip' over 7 junk bytes.
  REQUIRE_DATA("heart_raw.nrrd");
  const std::string full = read_text_file(data("heart_raw.nrrd"));
  const std::string payload = full.substr(full.find("\n\n") + 2);
  const std::string hdr =
      "NRRD0004\ntype: float\ndimension: 3\nsizes: 32 32 12\nspacings: 1 1 4\nendian: little\nencoding: raw\n"
      "byte skip: 7\n\n";
  const auto v = read_volume(temp_file("spacings.nrrd", hdr + "JUNK!!!" + payload));
  const auto ref = read_volume(data("heart.vti"));
  EXPECT_FLOAT_EQ(v->geometry().spacing.z, 4.0f);
  ASSERT_EQ(v->sample_count(), ref->sample_count());
  for (size_t i = 0; i < v->sample_count(); ++i) ASSERT_EQ(v->value_at(i), ref->value_at(i)) << i;
}

TEST(Readers, NiftiSlopeAndInterceptAreApplied) {
  // ch2.nii with scl_slope = 2 and scl_inter = 10 written into its header:
  // every value becomes 2 v + 10 (NIfTI-1 §scl_slope), the samples kept as
  // stored (uint8) with the rescale, which the renderer folds into the TF.
  REQUIRE_DATA("ch2.nii");
  std::string bytes = read_text_file(data("ch2.nii"));
  const float slope = 2, inter = 10;
  std::memcpy(&bytes[112], &slope, 4);
  std::memcpy(&bytes[116], &inter, 4);
  const auto scaled = read_volume(temp_file("scaled.nii", bytes));
  const auto plain = read_volume(data("ch2.nii"));
  EXPECT_EQ(scaled->dtype(), plain->dtype());
  EXPECT_EQ(scaled->slope(), 2.0);
  EXPECT_EQ(scaled->intercept(), 10.0);
  EXPECT_EQ(scaled->value_min(), 2 * plain->value_min() + 10);
  EXPECT_EQ(scaled->value_max(), 2 * plain->value_max() + 10);
  for (size_t i = 0; i < plain->sample_count(); i += 997) {
    ASSERT_EQ(scaled->value_at(i), 2 * plain->value_at(i) + 10) << i;
    ASSERT_EQ(scaled->stored_at(i), plain->value_at(i)) << i;
  }
}

class BadInput : public ::testing::Test {
 protected:
  std::string dir = ::testing::TempDir();
  std::string write(const std::string& name, const std::string& bytes) {
    const std::string p = dir + "/" + name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  // Reads `path` expecting an Error whose message names the file and contains `what`.
  void expect_error(const std::string& path, const std::string& what) {
    try {
      read_volume(path);
      ADD_FAILURE() << path << ": expected an error about '" << what << "'";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(path.substr(path.find_last_of('/') + 1)), std::string::npos) << m;
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
  }
};

TEST_F(BadInput, TruncatedNrrd) {
  REQUIRE_DATA("heart_raw.nrrd");
  const std::string full = read_text_file(data("heart_raw.nrrd"));
  expect_error(write("trunc.nrrd", full.substr(0, full.size() - 1000)), "truncated");
  const std::string gz = read_text_file(data("heart_gzip.nrrd"));
  expect_error(write("trunc_gz.nrrd", gz.substr(0, gz.size() / 2)), "truncated");
}

TEST_F(BadInput, HeaderDimsLargerThanTheFile) {
  write("small.raw", std::string(100, '\0'));
  expect_error(write("lies.json", R"({"file":"small.raw","dims":[10,10,10],"dtype":"uint8"})"), "only 100 bytes");
  REQUIRE_DATA("heart_vtk.mha");
  std::string mha = read_text_file(data("heart_vtk.mha"));
  const size_t p = mha.find("DimSize = 32 32 12");
  mha.replace(p, 18, "DimSize = 32 32 99");
  expect_error(write("lies.mha", mha), "truncated");
}

// Large uncompressed payloads are read (read_file_range, in parallel chunks)
// rather than mapped: a 5 MiB + 3-byte range at an odd offset comes back
// byte for byte, a range past the file's end is an error naming the file
// and the byte counts, and a raw volume of 6 MiB loads its samples.
TEST_F(BadInput, LargePayloadsReadInChunks) {
  std::string bytes(size_t(5 << 20) + 40, '\0');
  uint32_t x = 1;
  for (char& c : bytes) c = char((x = x * 1664525u + 1013904223u) >> 24);
  const std::string path = write("big.bin", bytes);
  std::vector<char> got(size_t(5 << 20) + 3);
  read_file_range(path, 17, got.size(), got.data(), "big.bin");
  EXPECT_TRUE(std::equal(got.begin(), got.end(), bytes.begin() + 17));
  try {
    read_file_range(path, 100, got.size(), got.data(), "big.bin");
    ADD_FAILURE() << "no error for a range past the end";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("big.bin"), std::string::npos) << m;
    EXPECT_NE(m.find(std::to_string(got.size()) + " bytes"), std::string::npos) << m;
  }
  write("big6.raw", bytes + std::string((size_t(6) << 20) - bytes.size(), '\7'));
  const auto v = read_volume(write("big6.json", R"({"file":"big6.raw","dims":[256,256,96],"dtype":"uint8"})"));
  ASSERT_EQ(v->sample_count(), size_t(6) << 20);
  EXPECT_EQ(v->value_at(12345), float(uint8_t(bytes[12345])));
  EXPECT_EQ(v->value_at((size_t(6) << 20) - 1), 7.0f);
}

// A payload is the volume's own memory once loaded (io/payload.cpp): the
// data file truncated to 1000 bytes, and then rewritten with other bytes,
// while the volume is alive changes none of its samples and faults nothing
// (a memory-mapped payload would raise SIGBUS on the pages cut off). For a
// small raw payload (once mapped: under 2 MiB), an attached NRRD and a gzip
// NRRD.
TEST_F(BadInput, TruncatingTheDataFileAfterLoadingChangesNothing) {
  std::string bytes(size_t(300) * 300 * 10, '\0');
  uint32_t x = 7;
  for (char& c : bytes) c = char((x = x * 1664525u + 1013904223u) >> 24);
  const std::string raw = write("cut.raw", bytes);
  std::vector<std::pair<std::string, std::string>> files = {
      {raw, write("cut.json", R"({"file":"cut.raw","dims":[300,300,10],"dtype":"uint8"})")},
      {dir + "/cut.nrrd", write("cut.nrrd",
                                "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 300 300 10\n"
                                "encoding: raw\n\n" +
                                    bytes)}};
  REQUIRE_DATA("heart_gzip.nrrd");
  const std::string gz = write("cut_gz.nrrd", read_text_file(data("heart_gzip.nrrd")));
  files.push_back({gz, gz});
  for (const auto& [data_file, header] : files) {
    const auto v = read_volume(header);
    double before = 0;
    for (size_t i = 0; i < v->sample_count(); ++i) before += v->value_at(i);
    std::filesystem::resize_file(data_file, 1000);
    double after = 0;
    for (size_t i = 0; i < v->sample_count(); ++i) after += v->value_at(i);
    EXPECT_EQ(after, before) << header;
    write(data_file.substr(data_file.find_last_of('/') + 1), std::string(size_t(1) << 20, '\1'));
    double rewritten = 0;
    for (size_t i = 0; i < v->sample_count(); ++i) rewritten += v->value_at(i);
    EXPECT_EQ(rewritten, before) << header;
    EXPECT_GT(before, 0) << header;
  }
}

TEST_F(BadInput, AbsurdDimensions) {
  write("tiny.raw", std::string(8, '\0'));
  expect_error(
      write("overflow.json", R"({"file":"tiny.raw","dims":[2147483647,2147483647,2147483647],"dtype":"float32"})"),
      "overflow");
  expect_error(write("huge.json", R"({"file":"tiny.raw","dims":[100000,100000,1000],"dtype":"uint8"})"),
               "memory limit");
  expect_error(write("flat.json", R"({"file":"tiny.raw","dims":[8,1,1],"dtype":"uint8"})"), "at least 2 samples");
  expect_error(write("neg.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 -2 2\nencoding: raw\n\n12345678"),
               "at least 2");
}

// A volume whose samples alone pass the memory limit (--memory-limit) is
// refused from its header, before the data file is read: the message names
// the file, the bytes it needs and the limit. Under the limit it loads, and
// its samples count against it while the volume lives (memory_in_use).
TEST_F(BadInput, VolumesOverTheMemoryLimitAreRefusedBeforeReading) {
  const std::string bytes(size_t(4) << 20, '\3');  // 128 x 128 x 256 uint8: 4 MiB
  write("big.raw", bytes);
  const std::string side = write("big.json", R"({"file":"big.raw","dims":[128,128,256],"dtype":"uint8"})");
  set_memory_limit(size_t(3) << 20);
  expect_error(side, "need 4.0 MiB of samples, more than the memory limit of 3.0 MiB");
  // A gzip payload: refused before inflating, its claimed size known first.
  const std::string gz =
      write("big_gz.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 128 128 256\nencoding: gzip\n\nnot gzip");
  expect_error(gz, "more than the memory limit of 3.0 MiB");
  set_memory_limit(size_t(64) << 20);
  EXPECT_EQ(memory_in_use(), 0u);
  {
    const auto v = read_volume(side);
    EXPECT_EQ(v->value_at(12345), 3.0f);
    EXPECT_EQ(memory_in_use(), size_t(4) << 20);  // the samples, in whole 2 MiB pages
  }
  EXPECT_EQ(memory_in_use(), 0u);
  set_memory_limit(0);
}

// The virtual file layer (util/mapped_file.h) that the fuzz targets feed:
// a detached NRRD header and its data file registered as bytes read as the
// same files on disk do, sample for sample; once cleared, the paths are
// the disk's again (missing there).
TEST_F(BadInput, MemoryFilesReadAsTheSameFilesOnDisk) {
  std::string payload(2 * 3 * 4 * 2, '\0');
  for (size_t i = 0; i < payload.size() / 2; ++i) {
    const uint16_t x = uint16_t(1000 + 37 * i);
    std::memcpy(&payload[2 * i], &x, 2);
  }
  const std::string header =
      "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 2 3 4\nspacings: 1 2 3\nendian: little\nencoding: raw\n"
      "data file: m.raw\n\n";
  write("m.raw", payload);
  const auto disk = read_volume(write("m.nhdr", header));
  const std::string vdir = "/optivol-virtual-test/";
  set_memory_file(vdir + "m.nhdr", header);
  set_memory_file(vdir + "m.raw", payload);
  EXPECT_TRUE(file_status(vdir + "m.raw").exists);
  EXPECT_EQ(file_status(vdir + "m.raw").size, payload.size());
  const auto mem = read_volume(vdir + "m.nhdr");
  ASSERT_EQ(mem->sample_count(), disk->sample_count());
  for (size_t i = 0; i < mem->sample_count(); ++i) EXPECT_EQ(mem->value_at(i), disk->value_at(i)) << i;
  EXPECT_EQ(mem->value_at(5), float(1000 + 37 * 5));
  EXPECT_EQ(mem->geometry().world_bounds().hi.z, disk->geometry().world_bounds().hi.z);
  clear_memory_files();
  EXPECT_FALSE(file_status(vdir + "m.raw").exists);
  expect_error(vdir + "m.nhdr", "cannot open");
}

// Text files (scenes, TFs, headers) are read whole up to the memory limit
// (1 GiB at most): a larger one, such as a device named as a scene, is an
// error naming it, and so is a folder.
TEST_F(BadInput, TextFilesOverTheLimitAndFoldersAreRefused) {
  const std::string big = write("big_scene.json", std::string(size_t(3) << 20, ' '));
  set_memory_limit(size_t(2) << 20);
  try {
    read_text_file(big);
    ADD_FAILURE() << "a 3 MiB text file read under a 2 MiB limit";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), big + ": is larger than 2.0 MiB: not a file optivol reads whole");
  }
  set_memory_limit(0);
  EXPECT_EQ(read_text_file(big).size(), size_t(3) << 20);
  try {
    read_text_file(dir);
    ADD_FAILURE() << "a folder read as a text file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot read: it is a directory, not a file"), std::string::npos) << e.what();
  }
}

TEST_F(BadInput, NanSamples) {
  float v[8] = {0, 1, 2, 3, 4, NAN, 6, 7};
  write("nan.raw", std::string(reinterpret_cast<const char*>(v), sizeof v));
  expect_error(write("nan.json", R"({"file":"nan.raw","dims":[2,2,2],"dtype":"float32"})"), "NaN sample at (1,0,1)");
}

TEST_F(BadInput, UnknownKeysAndTypes) {
  write("ok.raw", std::string(8, '\0'));
  expect_error(write("key.json", R"({"file":"ok.raw","dims":[2,2,2],"dtype":"uint8","spacinng":[1,1,1]})"),
               "unknown key 'spacinng'");
  expect_error(write("type.json", R"({"file":"ok.raw","dims":[2,2,2],"dtype":"complex"})"),
               "key 'dtype': 'complex' is not one of");
  expect_error(write("enc.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: bzip2\n\n12345678"),
               "encoding 'bzip2'");
  expect_error(write("x.unknownext", "x"), "unknown volume format");
  expect_error(write("bad.nii", std::string(400, 'x')), "not a NIfTI file");
  expect_error(dir + "/does_not_exist.nrrd", "cannot open");
}

TEST(ImageIo, PfmRoundTripAndAtomicWrite) {
  Image img(3, 2);
  for (size_t i = 0; i < img.rgba.size(); ++i) img.rgba[i] = (i % 4 == 3) ? 1.0f : float(i) * 0.37f;
  const std::string p = ::testing::TempDir() + "/round.pfm";
  write_image(img, p);
  const Image back = read_pfm(p);
  ASSERT_EQ(back.width, 3);
  ASSERT_EQ(back.height, 2);
  EXPECT_EQ(back.rgba, img.rgba);  // row order (PFM is bottom-up) and values survive exactly
  // A failing write leaves no file, not even a temporary one.
  const std::string bad = ::testing::TempDir() + "/no_such_dir/out.png";
  EXPECT_THROW(write_image(img, bad), Error);
  EXPECT_FALSE(std::ifstream(bad).good());
}

}  // namespace
}  // namespace optivol

// Every fuzz target's code (fuzz/, docs/reliability.md) in this build, on the
// inputs that found a bug (tests/data/fuzz/TARGET: a crash, an uncaught
// exception, an out-of-memory or an error on two lines before its fix) and
// on its minimised corpus (fuzz/corpus/TARGET). Each input must give a
// result or the one-line Error naming the file that fuzz/fuzz.h demands;
// anything else aborts the test's process (fuzz.h's check), crashes, or is
// a sanitizer report (CI runs this under ASan and UBSan too).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <ostream>
#include <string>
#include <vector>

#define LLVMFuzzerTestOneInput fuzz_raw_one_input
#include "fuzz_raw.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_nrrd_one_input
#include "fuzz_nrrd.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_nifti_one_input
#include "fuzz_nifti.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_metaimage_one_input
#include "fuzz_metaimage.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_gmsh_one_input
#include "fuzz_gmsh.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_opendx_one_input
#include "fuzz_opendx.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_pfm_one_input
#include "fuzz_pfm.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_tf_one_input
#include "fuzz_tf.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_tf2d_one_input
#include "fuzz_tf2d.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_lighting_tf_one_input
#include "fuzz_lighting_tf.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_slicer_preset_one_input
#include "fuzz_slicer_preset.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_camera_one_input
#include "fuzz_camera.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_scene_one_input
#include "fuzz_scene.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_cli_one_input
#include "fuzz_cli.cpp"
#undef LLVMFuzzerTestOneInput
#if OPTIVOL_TEST_HAVE_GDCM
#define LLVMFuzzerTestOneInput fuzz_dicom_one_input
#include "fuzz_dicom.cpp"
#undef LLVMFuzzerTestOneInput
#endif

namespace {

using OneInput = int (*)(const uint8_t*, size_t);
struct Target {
  const char* name;
  OneInput fn;
};
const Target kTargets[] = {
    {"raw", fuzz_raw_one_input},
    {"nrrd", fuzz_nrrd_one_input},
    {"nifti", fuzz_nifti_one_input},
    {"metaimage", fuzz_metaimage_one_input},
    {"gmsh", fuzz_gmsh_one_input},
    {"opendx", fuzz_opendx_one_input},
    {"pfm", fuzz_pfm_one_input},
    {"tf", fuzz_tf_one_input},
    {"tf2d", fuzz_tf2d_one_input},
    {"lighting_tf", fuzz_lighting_tf_one_input},
    {"slicer_preset", fuzz_slicer_preset_one_input},
    {"camera", fuzz_camera_one_input},
    {"scene", fuzz_scene_one_input},
    {"cli", fuzz_cli_one_input},
#if OPTIVOL_TEST_HAVE_GDCM
    {"dicom", fuzz_dicom_one_input},
#endif
};

void PrintTo(const Target& t, std::ostream* os) { *os << t.name; }

class FuzzInputs : public ::testing::TestWithParam<Target> {};

// The files of a folder, in name order (none when it is missing).
std::vector<std::filesystem::path> inputs(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.is_regular_file()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

TEST_P(FuzzInputs, FindingsAndTheCorpusGiveAResultOrOneClearError) {
  const Target t = GetParam();
  const std::filesystem::path root(OPTIVOL_SOURCE_DIR);
  const auto findings = inputs(root / "tests/data/fuzz" / t.name), corpus = inputs(root / "fuzz/corpus" / t.name);
  // Every target has a committed corpus (scripts/fuzz.sh writes it).
  EXPECT_FALSE(corpus.empty()) << "no corpus in fuzz/corpus/" << t.name;
  size_t n = 0;
  for (const auto* set : {&findings, &corpus})
    for (const auto& p : *set) {
      std::ifstream in(p, std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), {});
      SCOPED_TRACE(p.string());
      EXPECT_EQ(t.fn(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()), 0);
      ++n;
    }
  EXPECT_EQ(n, findings.size() + corpus.size());
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzInputs, ::testing::ValuesIn(kTargets),
                         [](const ::testing::TestParamInfo<Target>& i) { return std::string(i.param.name); });

}  // namespace

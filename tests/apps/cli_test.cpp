// The command-line tool end to end: exit codes, messages, no partial output.
#include <gtest/gtest.h>

#ifdef OPTIVOL_TEST_HAVE_EXR
#include <ImfFloatAttribute.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#endif
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "json_file.h"
#include "test_util.h"

namespace {

struct Result {
  int code;
  std::string out;  // stdout and stderr together
};

// A shell command's stdout and exit status.
Result shell(const std::string& cmd) {
  Result r{-1, ""};
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

Result run(const std::string& args) { return shell(std::string(OPTIVOL_CLI) + " " + args + " 2>&1"); }

// A file's bytes ("" when it cannot be read).
std::string slurp(const std::string& f) {
  std::ifstream in(f, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

std::string tmp(const std::string& name) { return ::testing::TempDir() + "/" + name; }

void write(const std::string& path, const std::string& s) { std::ofstream(path) << s; }

const std::string kTf = std::string(OPTIVOL_SOURCE_DIR) + "/scenes/tf/mri-head.json";

TEST(Cli, RendersWithStatsAndWritesTheImage) {
  const std::string out = tmp("cli_ok.png");
  std::remove(out.c_str());
  const Result r = run("render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf +
                       " --size 32x24 --scheme riemann --stats --quiet -o " + out);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"samples_per_second\""), std::string::npos) << r.out;
  EXPECT_TRUE(std::ifstream(out).good());
}

// --memory-limit (docs/reliability.md): the MRI head (181 x 217 x 181
// uint8, 6.8 MiB) loads under 20 MiB, but its gradient volume (8 bytes a
// sample, 54 MiB, 56 MiB in whole 2 MiB pages) and its pre-classified volume (16 bytes a sample) pass it:
// each is refused before it is allocated, the message naming the file, what
// the memory was for and both sizes, and nothing written; under 4 MiB the
// samples themselves are refused from the header; a bad size names the flag.
TEST(Cli, MemoryLimitRefusesVolumesAndDerivedTablesNamingTheFile) {
  const std::string vol = optivol::test::data("ch2.nii.gz"), out = tmp("cli_memory.png");
  struct Case {
    std::string flags, says;
  };
  for (const Case& c : {Case{"--memory-limit 20M --shading blinn-phong",
                             "ch2.nii.gz: needs 56.0 MiB more for its gradient volume, which passes the memory limit "
                             "of 20.0 MiB"},
                        Case{"--memory-limit 20M --classify pre", "more for its pre-classified volume"},
                        Case{"--memory-limit 4M",
                             "ch2.nii.gz: dims 181x217x181 need 6.8 MiB of samples, more than the memory limit of "
                             "4.0 MiB"},
                        Case{"--memory-limit 12X", "command line (--memory-limit): expected a positive size"}}) {
    std::remove(out.c_str());
    const Result r = run("render --volume " + vol + " --tf " + kTf + " --size 16x16 --quiet " + c.flags + " -o " + out);
    EXPECT_EQ(r.code, 1) << c.flags << ": " << r.out;
    EXPECT_NE(r.out.find(c.says), std::string::npos) << c.flags << ": " << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
    EXPECT_FALSE(std::ifstream(out).good()) << c.flags;
  }
  // The same render fits in 80 MiB.
  const Result ok = run("render --volume " + vol + " --tf " + kTf +
                        " --size 16x16 --quiet --memory-limit 80M --shading blinn-phong -o " + out);
  EXPECT_EQ(ok.code, 0) << ok.out;
  EXPECT_TRUE(std::ifstream(out).good());
}

// --reader-timeout (docs/reliability.md, GDCM's worker): a negative,
// infinite or NaN value is one line naming the flag, exit 1, nothing
// written; a finite one reads a DICOM series as the default does (the
// limit on a worker that stops answering: Dicom.AGdcmThatStopsAnswering...).
TEST(Cli, ReaderTimeoutIsCheckedAndNamesTheFlag) {
  const std::string out = tmp("cli_reader_timeout.png");
  for (const char* bad : {"-1", "inf", "nan"}) {
    std::remove(out.c_str());
    const Result r = run("render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf +
                         " --size 16x16 --quiet --reader-timeout " + bad + " -o " + out);
    EXPECT_EQ(r.code, 1) << bad << ": " << r.out;
    EXPECT_NE(r.out.find("command line (--reader-timeout): "), std::string::npos) << bad << ": " << r.out;
    EXPECT_NE(r.out.find("is not a finite number of seconds >= 0"), std::string::npos) << bad << ": " << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
    EXPECT_FALSE(std::ifstream(out).good()) << bad;
  }
#ifdef OPTIVOL_TEST_HAVE_GDCM
  const std::string ct = optivol::test::data("dicom/ct");
  const Result a = run("info " + ct), b = run("info " + ct + " --reader-timeout 30");
  EXPECT_EQ(a.code, 0) << a.out;
  EXPECT_EQ(b.code, 0) << b.out;
  EXPECT_EQ(a.out, b.out);
  EXPECT_NE(a.out.find("dims:     24 x 20 x 12"), std::string::npos) << a.out;
#endif
}

// Output is written atomically (util/atomic_file.h: a temporary file in the
// same folder, synced, then renamed): a render killed with SIGKILL at any
// moment, its image half written included, leaves the file that was there
// before or the whole new image (the render is deterministic: byte for byte
// the image of an uninterrupted run), never a part. The kills are spread
// over the run until one lands while the image is being written (its
// temporary file is then left behind, which is what a SIGKILL allows).
TEST(Cli, KilledWhileWritingLeavesTheOldFileOrTheWholeNewOne) {
  const std::string out = tmp("cli_kill.png"), full = tmp("cli_kill_full.png");
  const std::string args = "render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf +
                           " --size 2400x2400 --scheme riemann --quiet -o ";
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run(args + full).code, 0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string whole = slurp(full), old = "the image of an earlier render";
  ASSERT_GT(whole.size(), 1000u);
  bool mid_write = false;
  int killed = 0;
  for (int k = 0; k < 24 && !mid_write; ++k) {
    std::ofstream(out, std::ios::binary) << old;
    const double at = seconds * (0.35 + 0.03 * k);
    const std::string cmd = std::string(OPTIVOL_CLI) + " " + args + out + " & pid=$!; sleep " + std::to_string(at) +
                            "; kill -9 $pid; wait $pid; echo rc=$? pid=$pid";
    const std::string o = shell(cmd).out;
    const std::string now = slurp(out);
    EXPECT_TRUE(now == old || now == whole) << "after a kill at " << at << " s: " << now.size() << " bytes";
    if (o.find("rc=137") == std::string::npos) continue;  // it had finished
    ++killed;
    const std::string pid =
        o.substr(o.find("pid=") + 4, o.find_first_not_of("0123456789", o.find("pid=") + 4) - o.find("pid=") - 4);
    const std::string part = out + ".tmp-" + pid;
    if (std::ifstream(part).good()) {
      mid_write = true;
      EXPECT_EQ(now, old) << "killed while writing: the old file stays";
      std::remove(part.c_str());
    }
  }
  EXPECT_GT(killed, 0);
  EXPECT_TRUE(mid_write) << "no kill landed while the image was written (" << seconds << " s runs)";
}

#if OPTIVOL_TEST_HAVE_GDCM
// GDCM (Debian's 3.0.21) asserts in its own parser on some malformed files
// (found by the dicom fuzz target; tests/data/gdcm/assert_in_file_meta.dcm
// is one: its file meta information claims 1.1 GB in an 1 KiB file). The
// framing check refuses it before GDCM reads it: exit 1 and one line naming
// the file, the element and both sizes, no assertion text (the guard that
// would report an abort past the check: Dicom.AnAbortInsideGdcmIsReportedNamingTheFile).
TEST(Cli, AFileGdcmAbortsOnIsRefusedBeforeGdcmReadsIt) {
  const std::string f = std::string(OPTIVOL_SOURCE_DIR) + "/tests/data/gdcm/assert_in_file_meta.dcm";
  const Result r = run("info " + f);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_EQ(r.out, "optivol: error: " + f +
                       ": a malformed DICOM file: (0002,4500) at byte 132 claims 1162167621 bytes; 883 are left\n");
}
#endif

// --camera and --tf take an inline object as well as a path (the help says
// so): the same image as from the files; a malformed object is an error
// naming the flag, with no image written.
TEST(Cli, InlineObjectsForCameraAndTf) {
  const std::string cam_file = tmp("cli_cam.json"), a = tmp("cli_file.pfm"), b = tmp("cli_inline.pfm");
  const std::string cam =
      R"({"position": [300, 40, 200], "focal_point": [0, 0, 0], "view_up": [0, 0, 1], "view_angle": 30})";
  const std::string tf = R"({"points": [[0, 0, 0, 0, 0], [60, 1, 0.5, 0.2, 0.05], [255, 1, 1, 1, 0.2]]})";
  write(cam_file, cam);
  write(tmp("cli_tf.json"), tf);
  const std::string vol = "render --volume " + optivol::test::data("heart.vti") + " --size 24x24 --quiet ";
  Result r = run(vol + "--camera " + cam_file + " --tf " + tmp("cli_tf.json") + " -o " + a);
  ASSERT_EQ(r.code, 0) << r.out;
  r = run(vol + "--camera '" + cam + "' --tf '" + tf + "' -o " + b);
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
  const std::string da((std::istreambuf_iterator<char>(fa)), {}), db((std::istreambuf_iterator<char>(fb)), {});
  EXPECT_FALSE(da.empty());
  EXPECT_EQ(da, db) << "the same render";
  const std::string bad = tmp("cli_bad_inline.png");
  std::remove(bad.c_str());
  r = run(vol + "--camera '{\"position\": [1, 2' --tf '" + tf + "' -o " + bad);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("--camera"), std::string::npos) << r.out;
  EXPECT_FALSE(std::ifstream(bad).good());
}

TEST(Cli, WritesOpenExrWithAlpha) {
  // OpenEXR files start with the magic number 0x762f3101 (little endian).
  const std::string out = tmp("cli_ok.exr");
  std::remove(out.c_str());
  const Result r =
      run("render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf + " --size 16x16 --quiet -o " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream f(out, std::ios::binary);
  unsigned char magic[4] = {0, 0, 0, 0};
  f.read(reinterpret_cast<char*>(magic), 4);
  EXPECT_EQ(magic[0], 0x76);
  EXPECT_EQ(magic[1], 0x2f);
  EXPECT_EQ(magic[2], 0x31);
  EXPECT_EQ(magic[3], 0x01);
}

#ifdef OPTIVOL_TEST_HAVE_EXR
// The EXR header gives the samples per pixel (and the film's RMS standard
// error for the scattering estimators), read back by OpenEXR.
TEST(Cli, ExrHeaderGivesSamplesPerPixel) {
  const std::string out = tmp("cli_spp.exr");
  for (const auto& [flags, spp, has_error] : std::vector<std::tuple<std::string, int, bool>>{
           {"--estimator path --samples 5 --light directional:0,0,-1:1", 5, true}, {"--samples 3", 3, false}}) {
    std::remove(out.c_str());
    const Result r = run("render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf +
                         " --size 8x8 --quiet --stats " + flags + " -o " + out);
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("\"samples_per_pixel\": " + std::to_string(spp)), std::string::npos) << r.out;
    Imf::InputFile f(out.c_str());
    const auto* a = f.header().findTypedAttribute<Imf::IntAttribute>("optivol:samplesPerPixel");
    ASSERT_NE(a, nullptr) << flags;
    EXPECT_EQ(a->value(), spp) << flags;
    const auto* e = f.header().findTypedAttribute<Imf::FloatAttribute>("optivol:stdError");
    EXPECT_EQ(e != nullptr, has_error) << flags;
    if (e) {
      EXPECT_GT(e->value(), 0.0f);
    }
  }
}
#endif

// Ctrl-C and SIGTERM (util/interrupt.h): a path-traced render (the film's
// passes, with a 600 s time limit it cannot reach) signalled 1.5 s after it
// started (heart.vti loads in milliseconds) writes the image of its last
// complete pass, the count in the PNG's tEXt chunk (stored uncompressed:
// found in the file's bytes), says so, and exits 128 + the signal; an
// emission-absorption frame of 65536 samples per pixel (far longer than
// that) cut short writes nothing.
TEST(Cli, InterruptedRendersKeepTheLastWholePassOrNothing) {
  const std::string vol = optivol::test::data("heart.vti") + " --tf " + kTf;
  struct Case {
    std::string flags;
    int signal;
    bool image;
  };
  for (const Case& c :
       {Case{"--estimator path --light directional:0,0,-1:1 --samples 1000000 --time-limit 600", 2, true},
        Case{"--estimator path --light directional:0,0,-1:1 --samples 1000000 --time-limit 600", 15, true},
        Case{"--samples 65536", 2, false}}) {
    const std::string out = tmp("cli_interrupted.png"), log = tmp("cli_interrupted.log");
    std::remove(out.c_str());
    const std::string cmd = std::string(OPTIVOL_CLI) + " render --volume " + vol + " --size 48x48 " + c.flags + " -o " +
                            out + " 2> " + log + " & pid=$!; sleep 1.5; kill -" + std::to_string(c.signal) +
                            " $pid; wait $pid; echo rc=$?";
    const std::string o = shell(cmd).out;
    const std::string err = slurp(log);
    EXPECT_NE(o.find("rc=" + std::to_string(128 + c.signal)), std::string::npos) << o << err;
    EXPECT_NE(err.find(c.signal == 2 ? "interrupted (SIGINT)" : "interrupted (SIGTERM)"), std::string::npos) << err;
    std::ifstream img(out, std::ios::binary);
    EXPECT_EQ(img.good(), c.image) << c.flags << ": " << err;
    if (!c.image) {
      EXPECT_NE(err.find("nothing written"), std::string::npos) << err;
      continue;
    }
    // The tEXt chunk "optivol:samplesPerPixel" holds a count of at least 1.
    const std::string png((std::istreambuf_iterator<char>(img)), {});
    const size_t k = png.find(std::string("tEXtoptivol:samplesPerPixel") + '\0');
    ASSERT_NE(k, std::string::npos);
    ASSERT_GE(k, 4u);
    // The chunk's length (big-endian, before its type) bounds the text: the
    // CRC after it may hold digits.
    const auto byte = [&](size_t i) { return uint32_t(uint8_t(png[i])); };
    const uint32_t len = byte(k - 4) << 24 | byte(k - 3) << 16 | byte(k - 2) << 8 | byte(k - 1);
    ASSERT_GT(len, 24u);
    const int spp = std::stoi(png.substr(k + 28, len - 24));
    EXPECT_GE(spp, 1);
    EXPECT_NE(err.find("from " + std::to_string(spp) + " complete passes"), std::string::npos) << err;
  }
}

// The catalogue of bad inputs (issue 15, part 3; tests/data/bad/make.py
// wrote the files and catalogue.json, docs/reliability.md tables them):
// for each, optivol exits 1 with one line that names the file (or the flag)
// and contains the entry's phrase for what is wrong, writes no output file,
// and reports no sanitizer error. At least 40 entries.
TEST(Cli, BadInputCatalogue) {
  const std::string dir = std::string(OPTIVOL_SOURCE_DIR) + "/tests/data/bad";
  const nlohmann::json cat = optivol::test::json_file(dir + "/catalogue.json");
  EXPECT_GE(cat.size(), 40u);
  const std::string out = tmp("cli_bad_catalogue.png");
  for (const auto& e : cat) {
    std::string args = e["args"].get<std::string>();
    for (size_t p; (p = args.find("{dir}")) != std::string::npos;) args.replace(p, 5, dir);
    const bool own_output = args.find(" -o ") != std::string::npos;
    if (!own_output) args += " -o " + out;
    std::remove(out.c_str());
    const Result r = run(args);
    const std::string name = e["name"];
    EXPECT_EQ(r.code, 1) << name << ": " << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << name << ": one line: " << r.out;
    EXPECT_EQ(r.out.rfind("optivol: error: ", 0), 0u) << name << ": " << r.out;
    EXPECT_NE(r.out.find(e["names"].get<std::string>()), std::string::npos) << name << ": names it: " << r.out;
    EXPECT_NE(r.out.find(e["says"].get<std::string>()), std::string::npos) << name << ": says what: " << r.out;
    EXPECT_EQ(r.out.find("Sanitizer"), std::string::npos) << name << ": " << r.out;
    EXPECT_EQ(r.out.find("runtime error"), std::string::npos) << name << ": " << r.out;
    if (!own_output) {
      EXPECT_FALSE(std::ifstream(out).good()) << name << ": no output";
    }
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/no_such_folder")) << "no folder made for the output";
}

TEST(Cli, UnknownSceneKeyIsAnErrorNamingKeyAndFile) {
  const std::string scene = tmp("bad_scene.json"), out = tmp("cli_bad.png");
  std::remove(out.c_str());
  write(scene,
        R"({"volume": ")" + optivol::test::data_dir() + R"(/heart.vti", "tf": ")" + kTf + R"(", "shceme": "exact"})");
  const Result r = run("render " + scene + " -o " + out);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("unknown key 'shceme'"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bad_scene.json"), std::string::npos) << r.out;
  EXPECT_FALSE(std::ifstream(out).good()) << "no output file after an error";
}

TEST(Cli, WrongTypesAndRangesNameTheKey) {
  const std::string out = tmp("cli_bad2.png");
  const std::string base = "render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf + " -o " + out;
  Result r = run(base + " --samples 0");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("--samples"), std::string::npos) << r.out;
  r = run(base + " --size 10xten");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("--size"), std::string::npos) << r.out;
  r = run(base + " --scheme simpson");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("simpson"), std::string::npos) << r.out;
  // Image sizes are refused before anything is allocated (issue 15): over
  // 2^28 pixels (65536x65536 once died with a bare std::bad_alloc), zero,
  // negative; each a clear line naming the key, exit 1.
  for (const auto& [size, says] :
       std::vector<std::pair<std::string, std::string>>{{"65536x65536", "over the maximum of 268435456"},
                                                        {"20000x20000", "over the maximum of 268435456"},
                                                        {"0x64", "out of range [1, 65536]"},
                                                        {"-5x64", "size"},
                                                        {"70000x10", "out of range [1, 65536]"}}) {
    r = run(base + " --size " + size);
    EXPECT_EQ(r.code, 1) << size << ": " << r.out;
    EXPECT_NE(r.out.find(says), std::string::npos) << size << ": " << r.out;
    EXPECT_EQ(r.out.find("bad_alloc"), std::string::npos) << r.out;
  }
  EXPECT_FALSE(std::ifstream(out).good());
}

TEST(Cli, TruncatedVolumeGivesAnErrorAndNoImage) {
  const std::string raw = tmp("t.raw"), side = tmp("t.json"), out = tmp("cli_trunc.pfm");
  std::remove(out.c_str());
  write(raw, std::string(1000, 'a'));
  write(side, R"({"file": "t.raw", "dims": [16, 16, 16], "dtype": "uint8"})");
  const Result r = run("render --volume " + side + " --tf " + kTf + " -o " + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("t.json"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("truncated"), std::string::npos) << r.out;
  EXPECT_FALSE(std::ifstream(out).good());
}

TEST(Cli, InfoHelpAndFormats) {
  Result r = run("info " + optivol::test::data("ch2.nii.gz"));
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("181 x 217 x 181"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("histogram"), std::string::npos);
  r = run("help render");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("ert_threshold"), std::string::npos);
  // Keys grouped by the part of the renderer that reads them, in a fixed
  // order, each key under its group.
  const size_t scene = r.out.find("[scene:"), est = r.out.find("[estimator"), lit = r.out.find("[local illumination");
  ASSERT_NE(scene, std::string::npos) << r.out;
  EXPECT_LT(scene, est);
  EXPECT_LT(est, lit);
  EXPECT_GT(r.out.find("  shadows ("), lit);
  EXPECT_GT(r.out.find("  max_depth ("), est);
  EXPECT_LT(r.out.find("  max_depth ("), lit);
  r = run("help nosuch");
  EXPECT_NE(r.code, 0);
  r = run("formats");
  EXPECT_NE(r.out.find(".nii.gz"), std::string::npos);
  r = run("info " + tmp("none.nrrd"));
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("none.nrrd"), std::string::npos);
}

// A ParaView preset list (vtk.js's) as the TF: a colour-only preset picked
// by name, its opacity given, rescaled to the data's range; a projection of
// the same data through it; a crop box.
TEST(Cli, ParaViewPresetWithOpacityRescaledProjectedAndCropped) {
  const std::string maps = optivol::test::data("presets/vtkjs-colormaps.json");
  const std::string out = tmp("cli_preset.png");
  std::remove(out.c_str());
  Result r = run("render --volume " + optivol::test::data("heart.vti") + " --tf " + maps +
                 " --tf-preset 'Cool to Warm' --tf-opacity 0:0,255:0.3 --tf-rescale --size 32x32 --estimator mip"
                 " --crop 0,20,0,31,0,44 --quiet -o " +
                 out);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(std::ifstream(out).good());
  r = run("render --volume " + optivol::test::data("heart.vti") + " --tf " + maps + " --size 8x8 -o " + out);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("choose one by name"), std::string::npos) << r.out;
}

// info reports the placement: mricron-data's AICHAmc (sform x row -2, 0, 0,
// offset +90) lies over x in [-90, 90] with its i axis pointing left (LAS),
// in RAS; in LPS the y bounds change sign (x's are symmetric) while the axis
// codes, which name anatomy, stay; an unknown world frame is an error naming
// the flag, in info and in render.
TEST(Cli, InfoReportsTheAffineAxisCodesAndWorldBounds) {
  const std::string f = optivol::test::data("mricron/AICHAmc.nii.gz");
  Result r = run("info " + f);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("axes:     LAS"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bounds:   [-90, 90] x [-126, 90] x [-72, 108]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("world:    RAS"), std::string::npos) << r.out;
  r = run("info --world lps " + f);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("axes:     LAS"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("world:    LPS"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bounds:   [-90, 90] x [-90, 126] x [-72, 108]"), std::string::npos) << r.out;
  r = run("info --world index " + f);
  EXPECT_NE(r.out.find("bounds:   [0, 90] x [0, 108] x [0, 90]"), std::string::npos) << r.out;
  r = run("info --world scanner " + f);
  EXPECT_NE(r.code, 0);
  const std::string out = tmp("cli_world.png");
  std::remove(out.c_str());
  r = run("render --volume " + f + " --tf " + kTf + " --world scanner --size 8x8 -o " + out);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("world"), std::string::npos) << r.out;
  EXPECT_FALSE(std::ifstream(out).good()) << "no image on an error";
}

#ifdef OPTIVOL_TEST_HAVE_GDCM
// A DICOM series given as its files (a shell glob) renders as its folder:
// the same image from --volume DIR, --volume DIR/*.dcm (the shell's list)
// and a scene whose "volume" is the array of the files (relative to the
// scene); info describes the list; a scene file among the volume's files
// is an error saying where the scene file goes, with no image written.
TEST(Cli, DicomSeriesFromAListOfFiles) {
  const std::string dir = optivol::test::data("dicom/ct");
  const std::string tf = " --tf '{\"points\": [[-1024, 0, 0, 0, 0], [200, 1, 0.8, 0.6, 0.05]]}'";
  const std::string a = tmp("cli_dcm_dir.pfm"), b = tmp("cli_dcm_list.pfm"), c = tmp("cli_dcm_scene.pfm");
  for (const auto& f : {a, b, c}) std::remove(f.c_str());
  Result r = run("render --volume " + dir + tf + " --size 16x16 --quiet -o " + a);
  ASSERT_EQ(r.code, 0) << r.out;
  r = run("render --volume " + dir + "/*.dcm" + tf + " --size 16x16 --quiet -o " + b);
  ASSERT_EQ(r.code, 0) << r.out;
  nlohmann::json files = nlohmann::json::array();
  for (const auto& e : std::filesystem::directory_iterator(dir))
    files.push_back(std::filesystem::relative(e.path(), ::testing::TempDir()).string());
  const std::string scene = tmp("cli_dcm_scene.json");
  write(scene, nlohmann::json{{"volume", files}}.dump());
  r = run("render " + scene + tf + " --size 16x16 --quiet -o " + c);
  ASSERT_EQ(r.code, 0) << r.out;
  auto bytes = [](const std::string& f) {
    std::ifstream in(f, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  EXPECT_FALSE(bytes(a).empty());
  EXPECT_EQ(bytes(a), bytes(b)) << "the folder and its files";
  EXPECT_EQ(bytes(a), bytes(c)) << "the folder and the scene's array";
  r = run("info " + dir + "/*.dcm");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("(and 11 more)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("24 x 20 x 12"), std::string::npos) << r.out;
  std::remove(a.c_str());
  r = run("render --volume " + dir + "/*.dcm " + scene + tf + " --size 8x8 -o " + a);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("a scene file goes before --volume"), std::string::npos) << r.out;
  EXPECT_FALSE(std::ifstream(a).good()) << "no image on an error";
}
#endif

#ifdef OPTIVOL_TEST_HAVE_OPENVDB
// Sparse volumes end to end: info reports the tree, its placement and its
// memory against a dense grid; render writes the image with the sparse
// statistics; what the sparse medium does not take (vicinity shading), a grid of
// another type and a missing grid are errors naming the key or the file,
// with no image written.
TEST(Cli, SparseVolumesInfoRenderAndRefusals) {
  const std::string tiles = optivol::test::data("vdb/tiles.vdb");
  Result r = run("info " + tiles);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("(OpenVDB)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 value tiles"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("as a dense float32 grid"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bounds:   [-1.02, 1.84]"), std::string::npos) << r.out;
  const std::string out = tmp("cli_vdb.png");
  std::remove(out.c_str());
  const std::string tf = " --tf '{\"points\": [[0, 0, 0, 0, 0], [5, 1, 0.5, 0.2, 3]]}'";
  r = run("render --volume " + tiles + tf + " --size 24x24 --stats --quiet -o " + out);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"sparse_bytes\""), std::string::npos) << r.out;
  EXPECT_TRUE(std::ifstream(out).good());
  std::remove(out.c_str());
  for (const auto& [args, says] : std::vector<std::pair<std::string, std::string>>{
           {"--volume " + tiles + tf + " --shading vicinity", "vicinity shading"},
           {"--volume " + optivol::test::data("vdb/grids.vdb") + " --field velocity" + tf, "vec3s values"},
           {"--volume " + optivol::test::data("vdb/grids.vdb") + tf, "choose one with --field"},
           {"--volume " + optivol::test::data("vdb/truncated.vdb") + tf, "truncated.vdb"}}) {
    r = run("render " + args + " --size 8x8 -o " + out);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_NE(r.out.find(says), std::string::npos) << r.out;
    EXPECT_FALSE(std::ifstream(out).good()) << "no image on an error: " << args;
  }
}
#endif

}  // namespace

namespace {

const std::string kDiskTf = std::string(OPTIVOL_SOURCE_DIR) + "/scenes/tf/disk-temperature.json";

TEST(Cli, RendersMeshesWithBothMethodsAndTheirOptions) {
  // disk_out_ref.ex2 through the same CLI as grids: field, schemes, method.
  const std::string vol = optivol::test::data("disk_out_ref.ex2");
  for (const char* extra : {"--scheme linear", "--scheme preintegrated --preint-size 32",
                            "--scheme gauss --gauss-points 3", "--method projected", "--iso 600,800 --iso-opacity 0.4",
                            "--shading blinn-phong --presence boundary --gradient vertex",
                            "--shading vicinity --vicinity-radius 2", "--shading lambert --method projected"}) {
    const std::string out = tmp("cli_mesh.pfm");
    std::remove(out.c_str());
    const Result r = run("render --volume " + vol + " --field Temp --tf " + kDiskTf + " --size 24x24 --stats --quiet " +
                         extra + " -o " + out);
    EXPECT_EQ(r.code, 0) << extra << "\n" << r.out;
    EXPECT_NE(r.out.find("\"tets\": 44832"), std::string::npos) << r.out;
    EXPECT_TRUE(std::ifstream(out).good()) << extra;
  }
}

TEST(Cli, MeshErrorsNameTheProblemAndWriteNothing) {
  const std::string vol = optivol::test::data("disk_out_ref.ex2");
  const std::string out = tmp("cli_mesh_bad.png");
  std::remove(out.c_str());
  struct Case {
    std::string args, message;
  };
  for (const Case& c :
       {Case{"--field Pressure", "no field 'Pressure' (fields: Temp"},
        Case{"--scheme taylor", "'taylor' is a grid scheme"},
        Case{"--classify pre", "'classify' applies to grids only"},
        Case{"--method splat", "'splat' is not one of raycast, projected"},
        Case{"--presence iso --scheme linear", "meshes sample it with scheme gauss, riemann, exact or constant"}}) {
    const Result r =
        run("render --volume " + vol + " --tf " + kDiskTf + " --size 8x8 --quiet " + c.args + " -o " + out);
    EXPECT_EQ(r.code, 1) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.message), std::string::npos) << c.args << "\n" << r.out;
    EXPECT_FALSE(std::ifstream(out).good()) << c.args;
  }
  // A mesh file whose element names a node that does not exist.
  const std::string bad = tmp("dangling.msh");
  write(bad,
        "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 0 1 0\n$EndNodes\n"
        "$Elements\n1\n1 4 0 1 2 3 9\n$EndElements\n");
  const Result r = run("render --volume " + bad + " --tf " + kDiskTf + " --quiet -o " + out);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("dangling.msh"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("node 9"), std::string::npos) << r.out;
  EXPECT_FALSE(std::ifstream(out).good());
  // info on a mesh: counts, fields, boundary.
  const Result i = run("info " + optivol::test::data("fire_ug_v41_binary.msh"));
  EXPECT_EQ(i.code, 0) << i.out;
  EXPECT_NE(i.out.find("62772"), std::string::npos) << i.out;
  EXPECT_NE(i.out.find("uvw_magnitude"), std::string::npos) << i.out;
}

}  // namespace

namespace {

TEST(Cli, ShadingFlags) {
  const std::string out = tmp("cli_shaded.pfm");
  std::remove(out.c_str());
  const Result r = run("render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf +
                       " --size 16x16 --quiet --shading blinn-phong --light headlight --light directional:1,0,0:0.5"
                       " --gradient sobel --ks 0.3 --kd 0.6 --shininess 20 --glow 0.1 -o " +
                       out);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(std::ifstream(out).good());
  const std::string bad = tmp("cli_shaded_bad.png");
  std::remove(bad.c_str());
  const Result e = run("render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf +
                       " --size 8x8 --quiet --shading lambert --light spot:1,2,3 -o " + bad);
  EXPECT_EQ(e.code, 1) << e.out;
  EXPECT_NE(e.out.find("unknown kind 'spot'"), std::string::npos) << e.out;
  EXPECT_FALSE(std::ifstream(bad).good());
  // The gradient storage is reported: a precomputed volume (8 bytes per
  // sample), none on the fly; the B-spline and trilinear (cell) derivatives
  // cannot be precomputed.
  const Result pre = run("render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf +
                         " --size 8x8 --quiet --stats --shading lambert --gradient regression -o " + out);
  EXPECT_EQ(pre.code, 0) << pre.out;
  EXPECT_NE(pre.out.find("\"gradient_bytes\": "), std::string::npos) << pre.out;
  EXPECT_EQ(pre.out.find("\"gradient_bytes\": 0,"), std::string::npos) << pre.out;
  const Result fly = run("render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf +
                         " --size 8x8 --quiet --stats --shading lambert --gradient bspline --interpolation "
                         "catmull-rom -o " +
                         out);
  EXPECT_EQ(fly.code, 0) << fly.out;
  EXPECT_NE(fly.out.find("\"gradient_bytes\": 0,"), std::string::npos) << fly.out;
  const Result no =
      run("render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf +
          " --size 8x8 --quiet --shading lambert --gradient bspline --gradient-storage precomputed -o " + bad);
  EXPECT_EQ(no.code, 1) << no.out;
  EXPECT_NE(no.out.find("on-the-fly only"), std::string::npos) << no.out;
  EXPECT_FALSE(std::ifstream(bad).good());
  const Result cell = run("render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf +
                          " --size 8x8 --quiet --stats --shading lambert --gradient cell -o " + out);
  EXPECT_EQ(cell.code, 0) << cell.out;
  EXPECT_NE(cell.out.find("\"gradient_bytes\": 0,"), std::string::npos) << cell.out;
  const Result no_cell = run("render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf +
                             " --size 8x8 --quiet --shading lambert --gradient cell --gradient-storage half -o " + bad);
  EXPECT_EQ(no_cell.code, 1) << no_cell.out;
  EXPECT_NE(no_cell.out.find("the cell gradient is the derivative of the reconstruction"), std::string::npos)
      << no_cell.out;
  EXPECT_FALSE(std::ifstream(bad).good());
  // A 2D TF file and surface presence; a bad 2D TF names its file.
  const std::string tf2d = tmp("cli_tf2d.json");
  std::ofstream(tf2d) << R"({"primitives": [{"shape": "gaussian", "center": [120, 30], "sigma": [40, 30],
                             "color": [1, 0.8, 0.6], "tau": 0.05}]})";
  const Result t2 = run("render --volume " + optivol::test::data("heart.vti") + " --tf2d " + tf2d +
                        " --size 8x8 --quiet --shading lambert --presence boundary -o " + out);
  EXPECT_EQ(t2.code, 0) << t2.out;
  std::ofstream(tf2d) << R"({"primitives": [{"shape": "oval"}]})";
  const Result t3 =
      run("render --volume " + optivol::test::data("heart.vti") + " --tf2d " + tf2d + " --size 8x8 --quiet -o " + bad);
  EXPECT_EQ(t3.code, 1) << t3.out;
  EXPECT_NE(t3.out.find("cli_tf2d.json"), std::string::npos) << t3.out;
  EXPECT_FALSE(std::ifstream(bad).good());
}

TEST(Cli, TfAuto) {
  // Writes a TF the renderer reads and a plot; a missing input leaves neither.
  const std::string tf = tmp("cli_auto_tf.json"), plot = tmp("cli_auto_plot.png"), img = tmp("cli_auto.png");
  for (const std::string& f : {tf, plot, img}) std::remove(f.c_str());
  const Result r = run("tf auto " + optivol::test::data("heart.vti") + " -o " + tf + " --plot " + plot + " --bins 64");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"sigma\": "), std::string::npos) << r.out;
  EXPECT_TRUE(std::ifstream(plot).good());
  const Result rr =
      run("render --volume " + optivol::test::data("heart.vti") + " --tf " + tf + " --size 8x8 --quiet -o " + img);
  EXPECT_EQ(rr.code, 0) << rr.out;
  const std::string tf2 = tmp("cli_auto_missing.json");
  std::remove(tf2.c_str());
  const Result bad = run("tf auto " + tmp("no_such_volume.nrrd") + " -o " + tf2);
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_NE(bad.out.find("no_such_volume.nrrd"), std::string::npos) << bad.out;
  EXPECT_FALSE(std::ifstream(tf2).good());
}

TEST(Cli, RefractionFlags) {
  // Both index models render; each bad combination names its key, exits 1
  // and writes nothing.
  const std::string heart = " --volume " + optivol::test::data("heart.vti") + " --tf " + kTf + " --size 8x8 --quiet";
  const std::string out = tmp("cli_refraction.pfm");
  std::remove(out.c_str());
  const Result c = run("render" + heart + " --refraction continuous --refraction-index 0:1,255:1.4 -o " + out);
  EXPECT_EQ(c.code, 0) << c.out;
  EXPECT_TRUE(std::ifstream(out).good());
  std::remove(out.c_str());
  const Result s =
      run("render" + heart +
          " --refraction snell --iso 40,120 --refraction-indices 1,1.33,1.5 --refraction-depth 3 -o " + out);
  EXPECT_EQ(s.code, 0) << s.out;
  EXPECT_TRUE(std::ifstream(out).good());
  const std::string bad = tmp("cli_refraction_bad.png");
  const std::pair<std::string, std::string> cases[] = {
      {" --refraction snell --iso 40 --refraction-indices 1,1.3,1.5",
       "one index per region: 2 for 1 isovalue(s), got 3"},
      {" --refraction snell --refraction-indices 1,1.3", "needs the interfaces"},
      {" --refraction snell --iso 120,40 --refraction-indices 1,1.3,1.5", "ascending isovalues"},
      {" --refraction snell --iso 40 --refraction-indices 1,-2", "(0, 100]"},
      {" --refraction continuous --refraction-index 10:1,5:1.2", "ascending (point 1)"},
      {" --refraction continuous --refraction-index 10-1", "--refraction-index"},
      {" --refraction continuous", "needs the index TF"},
      {" --refraction continuous --refraction-index 0:1,255:1.4 --shading lambert", "not with shading"},
      {" --refraction-index 0:1,255:1.4", "needs refraction continuous"},
      {" --refraction prism", "refraction"},
  };
  for (const auto& [flags, msg] : cases) {
    std::remove(bad.c_str());
    const Result e = run("render" + heart + flags + " -o " + bad);
    EXPECT_EQ(e.code, 1) << flags << "\n" << e.out;
    EXPECT_NE(e.out.find(msg), std::string::npos) << flags << "\n" << e.out;
    EXPECT_FALSE(std::ifstream(bad).good()) << flags;
  }
  // Meshes refract too, with the same checks; projected tetrahedra do not.
  const std::string disk = " --volume " + optivol::test::data("disk_out_ref.ex2") + " --field Temp --tf " + kTf;
  const Result m = run("render" + disk + " --size 8x8 --quiet --refraction snell -o " + bad);
  EXPECT_EQ(m.code, 1) << m.out;
  EXPECT_NE(m.out.find("refraction snell needs the interfaces"), std::string::npos) << m.out;
  const std::string snell = " --size 8x8 --quiet --refraction snell --iso 500 --refraction-indices 1,1.3";
  const Result p = run("render" + disk + snell + " --method projected -o " + bad);
  EXPECT_EQ(p.code, 1) << p.out;
  EXPECT_NE(p.out.find("it needs method raycast"), std::string::npos) << p.out;
  EXPECT_FALSE(std::ifstream(bad).good());
  const Result ok = run("render" + disk + snell + " -o " + bad);
  EXPECT_EQ(ok.code, 0) << ok.out;
  EXPECT_TRUE(std::ifstream(bad).good());
  std::remove(bad.c_str());
}

}  // namespace

// The scattering estimators from the command line: the film's samples per
// pixel and error in --stats, the standard-error image on request, and clear
// refusals with no image written.
TEST(Cli, PathTracesWithErrorImage) {
  const std::string out = tmp("cli_path.pfm"), err = tmp("cli_path_err.pfm");
  std::remove(out.c_str());
  std::remove(err.c_str());
  const Result r = run("render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf +
                       " --size 16x16 --estimator path --samples 3 --light directional:0,0,-1:1,0.5,0.25 "
                       "--phase double-hg --g1 0.5 --g2 -0.2 --hg-weight 0.8 --stats --quiet --error-out " +
                       err + " -o " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"samples_per_pixel\": 3"), std::string::npos) << r.out;
  const optivol::Image e = optivol::read_pfm(err);
  EXPECT_EQ(e.width, 16);
  EXPECT_TRUE(std::ifstream(out).good());
}

TEST(Cli, ScatteringRefusals) {
  const std::string out = tmp("cli_refused.png");
  std::remove(out.c_str());
  const std::string base =
      "render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf + " --size 8x8 --quiet ";
  for (const std::string& bad : {std::string("--estimator bogus"), std::string("--estimator path --phase nope"),
                                 std::string("--estimator single --shading lambert"), std::string("--max-depth 3"),
                                 std::string("--estimator path --g 1.5")}) {
    const Result r = run(base + bad + " -o " + out);
    EXPECT_EQ(r.code, 1) << bad << ": " << r.out;
    EXPECT_NE(r.out.find("error"), std::string::npos) << r.out;
    EXPECT_FALSE(std::ifstream(out).good()) << bad;
  }
  // Meshes take samples and seeds in every estimator.
  for (const char* est : {"single", "emission"}) {
    const Result m = run("render " + std::string(OPTIVOL_SOURCE_DIR) + "/scenes/disk_out_ref.json --estimator " + est +
                         " --samples 2 --seed 3 --size 8x8 --quiet -o " + out);
    EXPECT_EQ(m.code, 0) << m.out;
  }
  // Emission-absorption writes its standard-error image too.
  const std::string err = tmp("cli_ea_err.pfm");
  std::remove(err.c_str());
  const Result e = run(base + "--samples 3 --stats --error-out " + err + " -o " + out);
  ASSERT_EQ(e.code, 0) << e.out;
  EXPECT_NE(e.out.find("\"samples_per_pixel\": 3"), std::string::npos) << e.out;
  EXPECT_EQ(optivol::read_pfm(err).width, 8);
}

// --shadows: a shaded render with it is darker than without (light is
// attenuated, never added), and what it cannot shadow is refused by name.
TEST(Cli, ShadowsRefusals) {
  const std::string out = tmp("cli_shadows.pfm");
  const std::string base = "render --volume " + optivol::test::data("heart.vti") + " --tf " + kTf +
                           " --size 16x16 --quiet --light directional:1,-1,-1:1 ";
  double sum[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    std::remove(out.c_str());
    const Result r = run(base + "--shading blinn-phong --glow 0 " + (i ? "--shadows " : "") + "-o " + out);
    ASSERT_EQ(r.code, 0) << r.out;
    const optivol::Image img = optivol::read_pfm(out);
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x)
        for (int c = 0; c < 3; ++c) sum[i] += img.pixel(x, y)[c];
  }
  EXPECT_GT(sum[0], 0.0);
  EXPECT_LT(sum[1], sum[0]);
  for (const auto& [flags, msg] : std::vector<std::pair<std::string, std::string>>{
           {"--shadows", "give --shading"},
           {"--shadows --shading vicinity", "occlusion model of its own"},
           {"--shadows --shading lambert --silhouette 1", "presence_opacity or silhouettes"},
           {"--shadows --shading lambert --iso 100", "not with exact isosurfaces"},
           {"--shadows --estimator single", "always attenuate"},
           {"--shading hg --shadow-volume", "give shadows"}}) {
    std::remove(out.c_str());
    const Result r = run(base + flags + " -o " + out);
    EXPECT_EQ(r.code, 1) << flags << ": " << r.out;
    EXPECT_NE(r.out.find(msg), std::string::npos) << flags << ": " << r.out;
    EXPECT_FALSE(std::ifstream(out).good()) << flags;
  }
  // Light volumes are for grids; meshes march.
  std::remove(out.c_str());
  const Result m = run("render " + std::string(OPTIVOL_SOURCE_DIR) +
                       "/scenes/disk_out_ref.json --size 8x8 --quiet --shading hg --shadows --shadow-volume -o " + out);
  EXPECT_EQ(m.code, 1) << m.out;
  EXPECT_NE(m.out.find("applies to grids"), std::string::npos) << m.out;
  EXPECT_FALSE(std::ifstream(out).good());
}

// DICOM series assembly (io/dicom/dicom_reader.cpp) over GDCM's parsing:
// the input is up to four files (s0.dcm ... s3.dcm, joined by kNextFile),
// read as a list of files is (grouped by series, sorted along the normal,
// spacing and rescale checked, the samples decoded). GDCM reads the bytes
// through a stream (the virtual file layer); only optivol's code is
// instrumented for coverage.
#include "fuzz.h"
#include "optivol/io/dicom/worker_process.h"
#include "optivol/io/formats.h"
#include "volume_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  static const VolumeFormat* dicom = [] {
    for (const VolumeFormat& f : FormatRegistry::instance().volume_formats())
      if (f.read_files) return &f;
    return static_cast<const VolumeFormat*>(nullptr);
  }();
  if (!dicom) return 0;
  // A GDCM that stops answering is stopped after 3 s (a plain error naming
  // the file, as optivol's answer to it), well inside libFuzzer's 10 s.
  static const bool once = (set_reader_timeout(3, "fuzz_dicom"), true);
  (void)once;
  const int result = fuzz::run({fuzz::kDir}, [&] {
    const auto p = fuzz::parts(data, size, 4);
    std::vector<std::string> files;
    for (size_t i = 0; i < p.size(); ++i) {
      std::string name = "s";  // (not "s" + to_string(i): GCC 12's false -Wrestrict, its bug 105329)
      name += std::to_string(i);
      name += ".dcm";
      files.push_back(fuzz::path(name.c_str()));
      set_memory_file(files.back(), p[i]);
    }
    fuzz::touch(dicom->read_files(files, VolumeReadOptions{}));
  });
  // A sanitizer's report in GDCM's worker process, where optivol's header
  // extraction runs too (io/dicom/worker_process.h), is a finding here.
  static size_t reports = 0;
  if (WorkerProcess::sanitizer_reports() != reports) {
    std::fprintf(stderr, "optivol fuzz: a sanitizer report in GDCM's worker process: %s\n",
                 WorkerProcess::last_sanitizer_report().c_str());
    std::abort();
  }
  return result;
}

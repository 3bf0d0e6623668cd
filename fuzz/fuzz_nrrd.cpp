// NRRD (io/nrrd.cpp), raw, ASCII and gzip encodings: one attached .nrrd
// file, or a detached header and (after kNextFile) its data file "v.raw".
#include "fuzz.h"
#include "optivol/io/formats.h"
#include "volume_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  return fuzz::run({fuzz::kDir}, [&] {
    const auto p = fuzz::parts(data, size, 2);
    if (p.size() == 1) {
      set_memory_file(fuzz::path("v.nrrd"), p[0]);
      fuzz::touch(read_volume(fuzz::path("v.nrrd")));
    } else {
      set_memory_file(fuzz::path("v.nhdr"), p[0]);
      set_memory_file(fuzz::path("v.raw"), p[1]);
      fuzz::touch(read_volume(fuzz::path("v.nhdr")));
    }
  });
}

// Raw samples with a JSON sidecar (io/raw_sidecar.cpp): the input is the
// sidecar, then (after fuzz.h's kNextFile) the data file "v.raw".
#include "fuzz.h"
#include "optivol/io/formats.h"
#include "volume_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  return fuzz::run({fuzz::kDir}, [&] {
    const auto p = fuzz::parts(data, size, 2);
    set_memory_file(fuzz::path("v.json"), p[0]);
    if (p.size() > 1) set_memory_file(fuzz::path("v.raw"), p[1]);
    fuzz::touch(read_volume(fuzz::path("v.json")));
  });
}

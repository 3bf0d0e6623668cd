// MetaImage (io/metaimage.cpp): one .mha file, or a .mhd header and (after
// kNextFile) its data file "v.raw".
#include "fuzz.h"
#include "optivol/io/formats.h"
#include "volume_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  return fuzz::run({fuzz::kDir}, [&] {
    const auto p = fuzz::parts(data, size, 2);
    const std::string header = fuzz::path(p.size() == 1 ? "v.mha" : "v.mhd");
    set_memory_file(header, p[0]);
    if (p.size() > 1) set_memory_file(fuzz::path("v.raw"), p[1]);
    fuzz::touch(read_volume(header));
  });
}

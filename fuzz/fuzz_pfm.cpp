// PFM images (io/image_io.cpp) as environment maps (light/env_map.cpp): the
// input is the file, read and turned into the importance-sampling tables.
#include "fuzz.h"
#include "optivol/light/env_map.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  return fuzz::run({fuzz::kDir}, [&] {
    set_memory_file(fuzz::path("e.pfm"), std::string(reinterpret_cast<const char*>(data), size));
    const EnvMap e = EnvMap::load(fuzz::path("e.pfm"), 1.0f);
    (void)e.view();
  });
}

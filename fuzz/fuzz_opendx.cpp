// OpenDX native files (io/opendx.cpp): the input is the file, read into a
// tetrahedral mesh and finalized (adjacency, boundary faces).
#include "fuzz.h"
#include "optivol/io/formats.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  return fuzz::run({fuzz::kDir}, [&] {
    set_memory_file(fuzz::path("m.dx"), std::string(reinterpret_cast<const char*>(data), size));
    const auto m = read_mesh(fuzz::path("m.dx"));
    volatile size_t sink = m->points.size() + m->fields.size();
    (void)sink;
  });
}

// Lum & Ma's lighting transfer functions (optics/transfer_function_2d.cpp).
#include "fuzz.h"
#include "optivol/optics/transfer_function_2d.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  const std::string text(reinterpret_cast<const char*>(data), size);
  return fuzz::run({"fuzz-lighting-tf"}, [&] {
    float distance = 0;
    const TransferFunction2D tf = parse_lighting_transfer_function(text, "fuzz-lighting-tf", distance);
    (void)tf.content_key();
  });
}

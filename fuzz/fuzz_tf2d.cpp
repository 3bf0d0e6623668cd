// 2D transfer functions (optics/transfer_function_2d.cpp): rectangles,
// triangles and Gaussians over (value, gradient magnitude).
#include "fuzz.h"
#include "optivol/optics/transfer_function_2d.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  const std::string text(reinterpret_cast<const char*>(data), size);
  return fuzz::run({"fuzz-tf2d"}, [&] {
    const TransferFunction2D tf = parse_transfer_function_2d(text, "fuzz-tf2d");
    (void)tf.is_zero(0.0f, 1.0f);
    (void)tf.content_key();
  });
}

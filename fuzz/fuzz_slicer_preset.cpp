// 3D Slicer volume-rendering presets (.vp; optics/transfer_function.cpp).
#include "fuzz.h"
#include "optivol/optics/transfer_function.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  const std::string text(reinterpret_cast<const char*>(data), size);
  return fuzz::run({"fuzz-preset"}, [&] { (void)parse_slicer_preset(text, "fuzz-preset", 0.7f); });
}

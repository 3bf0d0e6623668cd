// Transfer functions (optics/transfer_function.cpp): optivol's JSON and
// ParaView's colour maps, read as given and rescaled onto a data range.
#include "fuzz.h"
#include "optivol/optics/transfer_function.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::run({"fuzz-tf"}, [&] {
    const TransferFunction tf = parse_transfer_function(text, "fuzz-tf", 0.5f);
    (void)tf.view();
  });
  return fuzz::run({"fuzz-tf"}, [&] {
    TfLoadOptions o;
    o.rescale = true;
    o.range_lo = -3, o.range_hi = 250;
    o.opacity = {{0, 0}, {100, 0.5f}};
    (void)parse_transfer_function(text, "fuzz-tf", o);
  });
}

// NIfTI-1 and -2 (io/nifti.cpp): the first byte picks the layout (mod 4:
// .nii, .nii.gz, .hdr + .img, .hdr.gz + .img.gz), the rest is the file, or
// the header and (after kNextFile) the image file.
#include "fuzz.h"
#include "optivol/io/formats.h"
#include "volume_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  if (size < 1) return 0;
  return fuzz::run({fuzz::kDir}, [&] {
    const int mode = data[0] % 4;
    const auto p = fuzz::parts(data + 1, size - 1, mode >= 2 ? 2 : 1);
    const bool gz = mode == 1 || mode == 3;
    std::string header = fuzz::path(mode >= 2 ? "v.hdr" : "v.nii");
    if (gz) header += ".gz";
    set_memory_file(header, p[0]);
    if (mode >= 2 && p.size() > 1) set_memory_file(fuzz::path(gz ? "v.img.gz" : "v.img"), p[1]);
    fuzz::touch(read_volume(header));
  });
}

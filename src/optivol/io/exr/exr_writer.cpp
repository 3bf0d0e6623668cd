// OpenEXR adapter: linear RGBA (alpha = 1 - T(D)) as 32-bit float.
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>

#include "optivol/error.h"
#include "optivol/io/formats.h"

namespace optivol {

namespace {
void write_exr(const Image& img, const std::string& path) {
  try {
    Imf::Header header(img.width, img.height);
    for (const char* c : {"R", "G", "B", "A"}) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
    Imf::OutputFile file(path.c_str(), header);
    Imf::FrameBuffer fb;
    const size_t xs = 4 * sizeof(float), ys = xs * size_t(img.width);
    const char* base = reinterpret_cast<const char*>(img.rgba.data());
    const char* names[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c)
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, const_cast<char*>(base + c * sizeof(float)), xs, ys));
    file.setFrameBuffer(fb);
    file.writePixels(img.height);
  } catch (const std::exception& e) {
    fail(path, std::string("OpenEXR: ") + e.what());
  }
}
}  // namespace

void register_exr_formats(FormatRegistry& r) {
  r.add(ImageFormat{"exr", {".exr"}, "OpenEXR, linear float RGBA (alpha = 1 - T)", write_exr});
}

}  // namespace optivol

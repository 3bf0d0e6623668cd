// OpenEXR adapter: linear RGBA (alpha = 1 - T(D)) as 32-bit float.
#include <ImfChannelList.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>

#include "optivol/error.h"
#include "optivol/io/formats.h"

namespace optivol {

namespace {
void write_exr(const Image& img, const std::string& path) {
  library_call(path, "OpenEXR: ", [&] {
    Imf::Header header(img.width, img.height);
    for (const char* c : {"R", "G", "B", "A"}) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
    if (img.samples_per_pixel > 0) header.insert("optivol:samplesPerPixel", Imf::IntAttribute(img.samples_per_pixel));
    if (img.std_error >= 0) header.insert("optivol:stdError", Imf::FloatAttribute(img.std_error));
    Imf::OutputFile file(path.c_str(), header);
    Imf::FrameBuffer fb;
    const size_t xs = 4 * sizeof(float), ys = xs * size_t(img.width);
    const char* base = reinterpret_cast<const char*>(img.rgba.data());
    const char* names[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c)
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, const_cast<char*>(base + c * sizeof(float)), xs, ys));
    file.setFrameBuffer(fb);
    file.writePixels(img.height);
  });
}
// Reads R, G, B as float (missing channels are 0; alpha = 1), rows from the top.
Image read_exr(const std::string& path) {
  return library_call(path, "OpenEXR: ", [&] {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i dw = file.header().dataWindow();
    const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    if (w <= 0 || h <= 0 || size_t(w) * size_t(h) > (size_t(1) << 30)) fail(path, "absurd EXR data window");
    Image img(w, h);
    Imf::FrameBuffer fb;
    const size_t xs = 4 * sizeof(float), ys = xs * size_t(w);
    char* base = reinterpret_cast<char*>(img.rgba.data()) - (size_t(dw.min.x) * xs + size_t(dw.min.y) * ys);
    const char* names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c)
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), xs, ys, 1, 1, 0.0));
    fb.insert("A", Imf::Slice(Imf::FLOAT, base + 3 * sizeof(float), xs, ys, 1, 1, 1.0));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    return img;
  });
}
}  // namespace

void register_exr_formats(FormatRegistry& r) {
  r.add(ImageFormat{"exr", {".exr"}, "OpenEXR, linear float RGBA (alpha = 1 - T)", write_exr, read_exr});
}

}  // namespace optivol

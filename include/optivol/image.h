// A rendered image: linear radiance RGB plus alpha = 1 - T(D), row 0 at the top.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "optivol/bulk_allocator.h"

namespace optivol {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<float, BulkAllocator<float>> rgba;  // width * height * 4, row-major from the top
  // What the render behind it measured, written into EXR headers as
  // optivol:samplesPerPixel and optivol:stdError (0 and < 0: not known).
  int samples_per_pixel = 0;
  float std_error = -1;

  Image() = default;
  // Pixels start zero; Image::uninitialized leaves them for a writer that fills all.
  Image(int w, int h) : width(w), height(h), rgba(size_t(w) * size_t(h) * 4, 0.0f) {}
  static Image uninitialized(int w, int h) {
    Image img;
    img.width = w;
    img.height = h;
    img.rgba.resize(size_t(w) * size_t(h) * 4);
    return img;
  }
  float* pixel(int x, int y) { return &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4]; }
  const float* pixel(int x, int y) const { return &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4]; }
};

// Writes by extension (.png: 8-bit sRGB; .pfm: linear RGB; .exr: linear RGBA
// where built) to a temporary name, then renames: a failure leaves no file.
void write_image(const Image& image, const std::string& path);
// Reads a PFM (RGB or greyscale) written by optivol or others; alpha = 1.
Image read_pfm(const std::string& path);

}  // namespace optivol

// A rendered image: linear radiance RGB plus alpha = 1 - T(D), row 0 at the top.
#pragma once

#include <string>
#include <vector>

namespace optivol {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<float> rgba;  // width * height * 4, row-major from the top

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(size_t(w) * size_t(h) * 4, 0.0f) {}
  float* pixel(int x, int y) { return &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4]; }
  const float* pixel(int x, int y) const { return &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4]; }
};

// Writes by extension (.png: 8-bit sRGB; .pfm: linear RGB; .exr: linear RGBA
// where built) to a temporary name, then renames: a failure leaves no file.
void write_image(const Image& image, const std::string& path);
// Reads a PFM (RGB or greyscale) written by optivol or others; alpha = 1.
Image read_pfm(const std::string& path);

}  // namespace optivol

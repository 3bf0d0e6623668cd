// PNG (8-bit, sRGB-encoded) and PFM (linear float) image files.
#include <png.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/util/atomic_file.h"
#include "optivol/util/mapped_file.h"

namespace optivol {

namespace {
struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

FilePtr open_for_write(const std::string& path) {
  FilePtr f(std::fopen(path.c_str(), "wb"));
  if (!f) fail(path, std::string("cannot create: ") + std::strerror(errno));
  return f;
}

void close_checked(FilePtr& f, const std::string& path) {
  std::FILE* raw = f.release();
  if (std::ferror(raw) || std::fclose(raw) != 0) fail(path, "write failed (disk full?)");
}

// IEC 61966-2-1 sRGB transfer function, then 8-bit quantisation.
uint8_t srgb8(float linear) {
  const float c = std::isfinite(linear) ? std::fmin(std::fmax(linear, 0.0f), 1.0f) : 0.0f;
  const float s = c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
  return uint8_t(std::lround(s * 255.0f));
}
}  // namespace

void write_png(const Image& img, const std::string& path) {
  FilePtr f = open_for_write(path);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) fail(path, "cannot initialise libpng");
  std::vector<uint8_t> rows(size_t(img.width) * img.height * 3);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c) rows[(size_t(y) * img.width + x) * 3 + c] = srgb8(img.pixel(x, y)[c]);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    fail(path, "libpng failed to write the image");
  }
  png_init_io(png, f.get());
  png_set_IHDR(png, info, png_uint_32(img.width), png_uint_32(img.height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  // The samples per pixel behind the image (a film's passes), as the EXR
  // header's optivol:samplesPerPixel: a tEXt chunk.
  std::string spp = std::to_string(img.samples_per_pixel);
  char key[] = "optivol:samplesPerPixel";
  png_text text = {};
  text.compression = PNG_TEXT_COMPRESSION_NONE;
  text.key = key;
  text.text = spp.data();
  text.text_length = spp.size();
  if (img.samples_per_pixel > 0) png_set_text(png, info, &text, 1);
  png_write_info(png, info);
  for (int y = 0; y < img.height; ++y) png_write_row(png, &rows[size_t(y) * img.width * 3]);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  close_checked(f, path);
}

// PFM: "PF\nW H\n-1.0\n", then little-endian float RGB rows from the bottom up.
void write_pfm(const Image& img, const std::string& path) {
  FilePtr f = open_for_write(path);
  std::fprintf(f.get(), "PF\n%d %d\n-1.0\n", img.width, img.height);
  std::vector<float> row(size_t(img.width) * 3);
  for (int y = img.height - 1; y >= 0; --y) {
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c) row[size_t(x) * 3 + c] = img.pixel(x, y)[c];
    std::fwrite(row.data(), sizeof(float), row.size(), f.get());
  }
  close_checked(f, path);
}

Image read_pfm(const std::string& path) {
  const MappedFile f(path);
  const char* p = reinterpret_cast<const char*>(f.data());
  const size_t n = f.size();
  size_t pos = 0;
  auto token = [&]() {
    while (pos < n && std::isspace(static_cast<unsigned char>(p[pos]))) ++pos;
    size_t s = pos;
    while (pos < n && !std::isspace(static_cast<unsigned char>(p[pos]))) ++pos;
    return std::string(p + s, pos - s);
  };
  const std::string magic = token();
  if (magic != "PF" && magic != "Pf") fail(path, "not a PFM file");
  const int channels = magic == "PF" ? 3 : 1;
  int w = 0, h = 0;
  double scale = 0;
  try {
    w = std::stoi(token());
    h = std::stoi(token());
    scale = std::stod(token());
  } catch (const std::exception&) {
    fail(path, "malformed PFM header");
  }
  ++pos;  // the single whitespace byte after the scale
  if (w <= 0 || h <= 0 || w > 65536 || h > 65536) fail(path, "absurd PFM dimensions");
  const size_t need = size_t(w) * h * channels * 4;
  if (pos > n || n - pos < need) fail(path, "PFM data is truncated");
  const bool little = scale < 0;
  const bool host_little = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c) {
        uint8_t b[4];
        std::memcpy(b, p + pos + ((size_t(y) * w + x) * channels + c) * 4, 4);
        if (little != host_little) {
          std::swap(b[0], b[3]);
          std::swap(b[1], b[2]);
        }
        float v;
        std::memcpy(&v, b, 4);
        float* px = img.pixel(x, h - 1 - y);
        if (channels == 1)
          px[0] = px[1] = px[2] = v;
        else
          px[c] = v;
        px[3] = 1.0f;
      }
  return img;
}

void write_image(const Image& image, const std::string& path) {
  const ImageFormat& fmt = FormatRegistry::instance().image_format_for(path);
  if (image.width <= 0 || image.height <= 0) fail(path, "empty image");
  write_atomically(path, [&](const std::string& tmp) { fmt.write(image, tmp); });
}

}  // namespace optivol

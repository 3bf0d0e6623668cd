#include "optivol/render/pick.h"

#include <cmath>

#include "optivol/bulk_allocator.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render/render_params.h"

namespace optivol {

void check_common_options(const RenderOptions& o) {
  if (o.width < 1 || o.height < 1 || o.width > 65536 || o.height > 65536)
    fail("size", "image size must be between 1x1 and 65536x65536");
  // The image and the film (mean and variance per pixel, and a pass's
  // buffer) take up to 64 bytes a pixel: refused before allocating when over
  // 2^28 pixels or half this machine's memory.
  const uint64_t pixels = uint64_t(o.width) * uint64_t(o.height);
  if (pixels > (uint64_t(1) << 28))
    fail("size", std::to_string(o.width) + "x" + std::to_string(o.height) + " is " + std::to_string(pixels) +
                     " pixels, over the maximum of 268435456 (16384x16384)");
  if (pixels * 64 > physical_memory_bytes() / 2)
    fail("size", std::to_string(o.width) + "x" + std::to_string(o.height) + " needs about " +
                     std::to_string((pixels * 64) >> 20) +
                     " MiB for the image and its film, over half this machine's " +
                     std::to_string(physical_memory_bytes() >> 20) + " MiB");
  if (!(o.ert_threshold >= 0 && o.ert_threshold < 1)) fail("ert_threshold", "must be in [0, 1)");
  if (!std::isfinite(o.step) || o.step < 0) fail("step", "step must be finite and >= 0");
  for (float c : o.background)
    if (!std::isfinite(c) || c < 0) fail("background", "background colour must be finite and >= 0");
  if (o.threads < 0) fail("threads", "threads must be >= 0");
}

ClipRegion decode_clip(const RenderOptions& o) {
  ClipRegion c;
  if (!o.crop.empty()) {
    if (o.crop.size() != 6) fail("crop", "a crop box is six numbers X0,X1,Y0,Y1,Z0,Z1");
    for (int a = 0; a < 3; ++a) {
      const float lo = o.crop[size_t(2 * a)], hi = o.crop[size_t(2 * a + 1)];
      if (!(lo < hi))
        fail("crop", std::string("the box is empty along ") + "xyz"[a] + " (" + std::to_string(lo) + " is not below " +
                         std::to_string(hi) + ")");
      Vec3 n;
      n[a] = 1;
      c.add(n, -lo);  // x_a >= lo
      n[a] = -1;
      c.add(n, hi);  // x_a <= hi
    }
  }
  for (const std::string& p : o.clip_planes) {
    float v[4];
    const std::string err = clip_plane_entry(p);
    if (!err.empty()) fail("clip_planes", "'" + p + "': " + err);
    parse_plane(p, v);
    c.add(Vec3(v[0], v[1], v[2]), v[3]);
  }
  return c;
}

void check_isosurfaces(const RenderOptions& o) {
  if (o.isovalues.empty()) return;
  if (o.isovalues.size() > 8) fail("isovalues", "at most 8 isovalues");
  for (float v : o.isovalues)
    if (!std::isfinite(v)) fail("isovalues", "isovalues must be finite");
  if (!(o.iso_opacity >= 0 && o.iso_opacity <= 1)) fail("iso_opacity", "must be in [0, 1]");
  if (o.tf2d || o.presence != PresenceKind::None)
    fail("isovalues", "exact isosurfaces take their colour from the 1D TF: not with tf2d or presence");
  if (o.shading == ShadingChoice::Vicinity || o.silhouette > 0)
    fail("isovalues", "exact isosurfaces are shaded with surface models, phase functions or gooch");
  if (o.interpolation != Interpolation::Trilinear || o.classify != Classification::Post)
    fail("isovalues",
         "exact isosurfaces are those of the trilinear interpolant: they need interpolation trilinear and "
         "post-classification");
}

}  // namespace optivol

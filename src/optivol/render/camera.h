// Pinhole (perspective) and orthographic cameras, VTK-style parameters:
// position, focal_point, view_up, view_angle (vertical field of view, degrees)
// or parallel_scale (half the view height, orthographic). Pixel centres sit at
// NDC x = 2(i + 1/2)/W - 1, y = 1 - 2(j + 1/2)/H: output row 0 is the top.
#pragma once

#include <climits>
#include <string>
#include <vector>

#include "optivol/core/ray.h"
#include "optivol/core/sampler.h"

namespace optivol {

struct CameraView {
  Vec3 position, forward, right, up;  // orthonormal frame
  float tan_half = 0.5f;              // tan(view_angle / 2), perspective
  float parallel_scale = 1.0f;        // half height, orthographic
  bool orthographic = false;

  OPTIVOL_HD OPTIVOL_INLINE Ray ray(int i, int j, int width, int height) const {
    return ray_at(float(i) + 0.5f, float(j) + 0.5f, width, height);
  }
  // The ray through image point (px, py) in pixel units (pixel (i, j) covers
  // [i, i + 1) x [j, j + 1); its centre is ray(i, j)).
  OPTIVOL_HD OPTIVOL_INLINE Ray ray_at(float px, float py, int width, int height) const {
    const float aspect = float(width) / float(height);
    const float x = 2.0f * px / float(width) - 1.0f;
    const float y = 1.0f - 2.0f * py / float(height);
    if (orthographic) {
      const Vec3 o = position + right * (x * parallel_scale * aspect) + up * (y * parallel_scale);
      return {o, forward};
    }
    const Vec3 d = forward + right * (x * tan_half * aspect) + up * (y * tan_half);
    return {position, normalize(d)};
  }
};

// Pixel rectangle [x0, x1) x [y0, y1) outside which no pixel-centre ray can
// meet `box`: the bounding rectangle of the projected corners, widened by a
// pixel against rounding. Returns the whole image when the box reaches behind
// the eye (the projection is then not bounded).
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};
PixelRect project_box(const CameraView& c, const Bbox& box, int width, int height);

// The pixels whose rays can meet the medium: those in `rect` and, where
// `near` is not empty, in the kCoverBlock x kCoverBlock-pixel blocks with
// near <= far (bw blocks per row); a ray of such a block can meet it only at
// t in [near, far] of its block (RaySpan).
constexpr int kCoverShift = 3;
constexpr int kCoverBlock = 1 << kCoverShift;
// A coverage as the tile loop's camera reads it (null near: all of rect).
struct CoverageView {
  PixelRect rect{0, 0, INT_MAX, INT_MAX};
  const float* near = nullptr;
  const float* far = nullptr;
  int bw = 0;
  OPTIVOL_HD size_t block(int x, int y) const {
    return size_t(y >> kCoverShift) * size_t(bw) + size_t(x >> kCoverShift);
  }
  OPTIVOL_HD bool active(int x, int y) const {
    return rect.contains(x, y) && (!near || near[block(x, y)] <= far[block(x, y)]);
  }
  // The part of an active pixel's ray that can meet the medium.
  OPTIVOL_HD RaySpan span(int x, int y) const {
    return near ? RaySpan{near[block(x, y)], far[block(x, y)]} : RaySpan{};
  }
};
struct PixelCoverage {
  PixelRect rect;
  std::vector<float> near, far;
  int bw = 0;
  CoverageView view() const {
    return {rect, near.empty() ? nullptr : near.data(), far.empty() ? nullptr : far.data(), bw};
  }
  bool active(int x, int y) const { return view().active(x, y); }
  RaySpan span(int x, int y) const { return view().span(x, y); }
  // Pixels of this coverage not active: a test's and the stats' count.
  size_t culled(int width, int height) const;
};
// The coverage of the union of n voxel-space boxes mapped to world space by
// p = origin + u * spacing (spacing > 0) and clipped to `clip`: each box's
// project_box, marked block by block, with the least and the greatest ray
// parameter t at which a ray from the eye can be inside the box (its
// distance to the box and to its farthest corner; orthographic: the corners'
// depths along the view), kept per block as its span. Boxes reaching behind
// the eye cover the whole image (project_box). `hull` (voxel space) holds
// all the boxes and what they enclose: where rays can start inside it (the
// eye inside it; orthographic: the hull reaching the eye's plane), a ray may
// be in the medium before it meets a box, and the spans start at 0.
PixelCoverage cover_boxes(const CameraView& c, const Bbox* boxes, int n, const Bbox& hull, Vec3 origin, Vec3 spacing,
                          const Bbox& clip, int width, int height);

// The cameras of the tile loop (backend/cpu/tiles.h): how a pixel sample's
// stream is seeded and where its ray goes.
//
// CentreCamera: emission-absorption's rays through pixel centres, each
// sample's stream the jitter stream (its first draw the ray-start jitter of
// earlier releases: Sampler::jitter_stream), and the pixels outside
// `cover` culled (their rays cannot meet the medium).
struct CentreCamera {
  CameraView view;
  CoverageView cover;  // the pixels whose rays can meet the medium (default: all)
  OPTIVOL_HD Sampler sampler(uint64_t pixel, uint32_t s, uint64_t seed) const {
    return Sampler::jitter_stream(pixel, s, seed);
  }
  OPTIVOL_HD Ray ray(int x, int y, int w, int h, Sampler&) const { return view.ray(x, y, w, h); }
  OPTIVOL_HD bool active(int x, int y) const { return cover.active(x, y); }
  OPTIVOL_HD RaySpan span(int x, int y) const { return cover.span(x, y); }
};

// BoxCamera: a uniformly jittered point of the pixel (a box filter; two
// draws), the stream keyed by (pixel, sample, seed). The scattering
// estimators, and emission-absorption on meshes with several samples per
// pixel (antialiasing), with `jitter`.
struct BoxCamera {
  CameraView view;
  bool jitter = true;  // false: the pixel centre (no draws)
  OPTIVOL_HD Sampler sampler(uint64_t pixel, uint32_t s, uint64_t seed) const { return Sampler(pixel, s, seed); }
  OPTIVOL_HD Ray ray(int x, int y, int w, int h, Sampler& smp) const {
    if (!jitter) return view.ray(x, y, w, h);
    const float jx = smp.next(), jy = smp.next();
    return view.ray_at(float(x) + jx, float(y) + jy, w, h);
  }
  OPTIVOL_HD bool active(int, int) const { return true; }
};

struct Camera {
  Vec3 position{0, 0, 3};
  Vec3 focal_point{0, 0, 0};
  Vec3 view_up{0, 1, 0};
  float view_angle = 30.0f;     // degrees; perspective
  float parallel_scale = 0.0f;  // > 0 selects orthographic
  // Validates (distinct position/focal point, view_up not parallel to the view
  // direction, angle in (0, 180)) and builds the frame; throws naming `source`.
  CameraView view(const std::string& source = "camera") const;
};

}  // namespace optivol

#include "optivol/render/camera.h"

#include <algorithm>
#include <cmath>

#include "optivol/error.h"

namespace optivol {

CameraView Camera::view(const std::string& source) const {
  for (const Vec3& v : {position, focal_point, view_up})
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
      fail(source, "camera vectors must be finite");
  const Vec3 dir = focal_point - position;
  if (!(length(dir) > 0)) fail(source, "camera 'position' and 'focal_point' coincide");
  CameraView c;
  c.position = position;
  c.forward = normalize(dir);
  const Vec3 r = cross(c.forward, view_up);
  if (!(length(r) > 1e-6f * length(view_up)) || !(length(view_up) > 0))
    fail(source, "camera 'view_up' is zero or parallel to the view direction");
  c.right = normalize(r);
  c.up = cross(c.right, c.forward);
  if (parallel_scale > 0) {
    c.orthographic = true;
    c.parallel_scale = parallel_scale;
  } else {
    if (!(view_angle > 0 && view_angle < 180)) fail(source, "camera 'view_angle' must be in (0, 180) degrees");
    c.tan_half = std::tan(view_angle * 3.14159265358979f / 360.0f);
  }
  return c;
}

PixelRect project_box(const CameraView& c, const Bbox& box, int width, int height) {
  const PixelRect all{0, 0, width, height};
  if (!(box.lo.x <= box.hi.x && box.lo.y <= box.hi.y && box.lo.z <= box.hi.z)) return {0, 0, 0, 0};  // empty box
  const float aspect = float(width) / float(height);
  float xmin = 1e30f, xmax = -1e30f, ymin = 1e30f, ymax = -1e30f;
  for (int k = 0; k < 8; ++k) {
    const Vec3 p((k & 1) ? box.hi.x : box.lo.x, (k & 2) ? box.hi.y : box.lo.y, (k & 4) ? box.hi.z : box.lo.z);
    const Vec3 d = p - c.position;
    float xn, yn;
    if (c.orthographic) {
      xn = dot(d, c.right) / (c.parallel_scale * aspect);
      yn = dot(d, c.up) / c.parallel_scale;
    } else {
      const float z = dot(d, c.forward);
      if (!(z > 1e-6f * length(d))) return all;
      xn = dot(d, c.right) / (z * c.tan_half * aspect);
      yn = dot(d, c.up) / (z * c.tan_half);
    }
    // Pixel coordinates of NDC (inverse of CameraView::ray's pixel centres).
    const float i = (xn + 1.0f) * 0.5f * float(width) - 0.5f;
    const float j = (1.0f - yn) * 0.5f * float(height) - 0.5f;
    xmin = std::fmin(xmin, i);
    xmax = std::fmax(xmax, i);
    ymin = std::fmin(ymin, j);
    ymax = std::fmax(ymax, j);
  }
  auto clampi = [](float v, int lo, int hi) { return v < float(lo) ? lo : (v > float(hi) ? hi : int(v)); };
  return {clampi(std::floor(xmin) - 1, 0, width), clampi(std::floor(ymin) - 1, 0, height),
          clampi(std::ceil(xmax) + 2, 0, width), clampi(std::ceil(ymax) + 2, 0, height)};
}

PixelCoverage cover_boxes(const CameraView& c, const Bbox* boxes, int n, const Bbox& hull, Vec3 origin, Vec3 spacing,
                          const Bbox& clip, int width, int height) {
  if (width <= 0 || height <= 0) return {};
  PixelCoverage cov;
  cov.rect = {width, height, 0, 0};
  // The least and the greatest depth along the view of a box's corners.
  auto depths = [&c](const Bbox& b, float& lo, float& hi) {
    lo = 3.0e38f, hi = -3.0e38f;
    for (int k = 0; k < 8; ++k) {
      const Vec3 p((k & 1) ? b.hi.x : b.lo.x, (k & 2) ? b.hi.y : b.lo.y, (k & 4) ? b.hi.z : b.lo.z);
      const float t = dot(p - c.position, c.forward);
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
  };
  cov.bw = (width + kCoverBlock - 1) / kCoverBlock;
  const int bh = (height + kCoverBlock - 1) / kCoverBlock;
  cov.near.assign(size_t(cov.bw) * size_t(bh), 3.0e38f);
  cov.far.assign(cov.near.size(), -3.0e38f);
  for (int i = 0; i < n; ++i) {
    Bbox w{origin + boxes[i].lo * spacing, origin + boxes[i].hi * spacing};
    w = {vmax(w.lo, clip.lo), vmin(w.hi, clip.hi)};
    const PixelRect r = project_box(c, w, width, height);
    if (r.x0 >= r.x1 || r.y0 >= r.y1) continue;
    cov.rect = {std::min(cov.rect.x0, r.x0), std::min(cov.rect.y0, r.y0), std::max(cov.rect.x1, r.x1),
                std::max(cov.rect.y1, r.y1)};
    // The box's t range for rays from the eye, widened by a relative 1e-5
    // against rounding (the walk adds its own margin).
    float t0, t1;
    if (c.orthographic) {
      depths(w, t0, t1);
    } else {
      const Vec3 q = vmin(vmax(c.position, w.lo), w.hi);  // the box's nearest point
      const Vec3 f(std::max(std::abs(w.lo.x - c.position.x), std::abs(w.hi.x - c.position.x)),
                   std::max(std::abs(w.lo.y - c.position.y), std::abs(w.hi.y - c.position.y)),
                   std::max(std::abs(w.lo.z - c.position.z), std::abs(w.hi.z - c.position.z)));
      t0 = length(q - c.position);
      t1 = length(f);
    }
    const float slack = 1e-5f * std::max(std::abs(t0), std::abs(t1));
    t0 -= slack;
    t1 += slack;
    for (int by = r.y0 >> kCoverShift; by <= (r.y1 - 1) >> kCoverShift; ++by)
      for (int bx = r.x0 >> kCoverShift; bx <= (r.x1 - 1) >> kCoverShift; ++bx) {
        const size_t b = size_t(by) * size_t(cov.bw) + size_t(bx);
        cov.near[b] = std::min(cov.near[b], t0);
        cov.far[b] = std::max(cov.far[b], t1);
      }
  }
  if (cov.rect.x0 >= cov.rect.x1) cov.rect = {0, 0, 0, 0};
  const Bbox h{origin + hull.lo * spacing, origin + hull.hi * spacing};
  bool starts_inside;
  if (c.orthographic) {
    float d0, d1;
    depths(h, d0, d1);
    starts_inside = d0 <= 0.0f;
  } else {
    const Vec3& e = c.position;
    starts_inside = e.x >= h.lo.x && e.x <= h.hi.x && e.y >= h.lo.y && e.y <= h.hi.y && e.z >= h.lo.z && e.z <= h.hi.z;
  }
  if (starts_inside)
    for (float& t : cov.near) t = std::min(t, 0.0f);
  return cov;
}

size_t PixelCoverage::culled(int width, int height) const {
  const CoverageView v = view();
  size_t n = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) n += v.active(x, y) ? 0 : 1;
  return n;
}

}  // namespace optivol

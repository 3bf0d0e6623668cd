#include "optivol/render/camera.h"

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

}  // namespace optivol

// Light sources for local illumination (survey §3): directional (the
// direction the light travels), point (a position; no fall-off, so that the
// intensity means the same for both), and the headlight (from the eye). Each
// has an RGB intensity E: a sample of TF colour c lit head-on by a light of
// intensity 1 reflects c kd through the Lambert term.
#pragma once

#include <string>
#include <vector>

#include "optivol/core/vec.h"

namespace optivol {

enum class LightKind : uint8_t { Directional, Point, Headlight };

struct Light {
  LightKind kind = LightKind::Headlight;
  Vec3 v;  // directional: unit travel direction; point: position
  Rgb intensity{1, 1, 1};

  // Unit vector from world point p toward the light, for an eye direction
  // `view` (unit, toward the eye).
  OPTIVOL_HD OPTIVOL_INLINE Vec3 to_light(Vec3 p, Vec3 view) const {
    if (kind == LightKind::Headlight) return view;
    if (kind == LightKind::Directional) return -v;
    const Vec3 d = v - p;
    const float l = length(d);
    return l > 0.0f ? d / l : view;
  }
  // How far from p the light is along to_light: a point light's distance,
  // else unbounded (a shadow ray runs to the medium's end).
  OPTIVOL_HD OPTIVOL_INLINE float distance(Vec3 p) const {
    return kind == LightKind::Point ? length(v - p) : 3.402823466e38f;
  }
};

constexpr int kMaxLights = 8;

struct LightSet {
  Light light[kMaxLights];
  int32_t n = 0;
};

// Parses "headlight", "directional:DX,DY,DZ[:I]" or "point:X,Y,Z[:I]" (I a
// scalar intensity, default 1); throws optivol::Error naming `where`.
Light parse_light(const std::string& spec, const std::string& where);
LightSet make_light_set(const std::vector<std::string>& specs, const std::string& where);

}  // namespace optivol

#include "optivol/light/lights.h"

#include <cmath>

#include "optivol/error.h"
#include "optivol/io/header_text.h"

namespace optivol {

namespace {
// I or R,G,B.
Rgb parse_intensity(const std::string& s, const std::string& where) {
  const std::vector<double> v = parse_number_list(s, ',', where);
  if (v.size() == 1) return Rgb(float(v[0]));
  if (v.size() == 3) return Rgb(float(v[0]), float(v[1]), float(v[2]));
  fail(where, "light intensity '" + s + "': expected I or R,G,B");
}
}  // namespace

Light parse_light(const std::string& spec, const std::string& where) {
  Light l;
  auto bad = [&](const std::string& why) {
    fail(where, "light '" + spec + "': " + why +
                    " (expected headlight[:I], directional:DX,DY,DZ[:I] or point:X,Y,Z[:I], I a number or R,G,B)");
  };
  const auto c1 = spec.find(':');
  const std::string kind = spec.substr(0, c1);
  if (kind == "headlight") {
    if (c1 != std::string::npos) {
      l.intensity = parse_intensity(spec.substr(c1 + 1), where);
    }
  } else if (kind == "directional" || kind == "point") {
    if (c1 == std::string::npos) bad("no coordinates");
    const std::string rest = spec.substr(c1 + 1);
    const auto c2 = rest.find(':');
    const std::string xyz = rest.substr(0, c2);
    // A trailing comma names an empty number (the list parser drops it).
    if (!xyz.empty() && xyz.back() == ',') parse_number("", where);
    const std::vector<double> v = parse_number_list(xyz, ',', where);
    if (v.size() != 3) bad("needs three coordinates");
    l.v = Vec3(float(v[0]), float(v[1]), float(v[2]));
    if (c2 != std::string::npos) l.intensity = parse_intensity(rest.substr(c2 + 1), where);
    if (kind == "directional") {
      l.kind = LightKind::Directional;
      if (!(length(l.v) > 0)) bad("the direction is zero");
      l.v = normalize(l.v);
    } else {
      l.kind = LightKind::Point;
    }
  } else {
    bad("unknown kind '" + kind + "'");
  }
  for (int c = 0; c < 3; ++c)
    if (!(l.intensity[c] >= 0) || !std::isfinite(l.intensity[c])) bad("intensity must be finite and >= 0");
  return l;
}

LightSet make_light_set(const std::vector<std::string>& specs, const std::string& where) {
  if (specs.size() > size_t(kMaxLights)) fail(where, "at most " + std::to_string(kMaxLights) + " lights");
  LightSet s;
  for (const auto& sp : specs) s.light[s.n++] = parse_light(sp, where);
  if (s.n == 0) s.light[s.n++] = Light{};  // a headlight by default
  return s;
}

}  // namespace optivol

// The render keys each part of the renderer declares beside its own code
// (util/params.h): scene/params.cpp gathers them for the scene parser, the
// CLI and `optivol help`.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "optivol/util/params.h"

namespace optivol {

// Declared in render/render_params.cpp; read by the code named.
std::vector<ParamSpec> estimator_params();    // render/scattering_render.cpp
std::vector<ParamSpec> film_params();         // render/film.cpp
std::vector<ParamSpec> integration_params();  // render/pick.cpp

// A clip plane "NX,NY,NZ,D" as four finite numbers into v (false when it is
// not one), and the key's entry check (an error message, or empty).
bool parse_plane(const std::string& text, float v[4]);
std::string clip_plane_entry(const nlohmann::json& e);

}  // namespace optivol

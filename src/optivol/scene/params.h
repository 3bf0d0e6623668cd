// Every declared component (util/params.h), for the scene parser and
// `optivol help`: the renderer's keys, the camera, and the components that
// declare their own beside their code (the TF: optics/transfer_function.h,
// the raw sidecar: io/formats.h), plus the schemes' descriptions.
#pragma once

#include <string>
#include <vector>

#include "optivol/util/params.h"

namespace optivol {

const std::vector<ComponentSpec>& components();
const ComponentSpec* find_component(const std::string& name);

// Help text for one component (or the list of components when name is empty).
std::string help_text(const std::string& name);

// A command-line flag's text as its key's JSON value, typed by the key's
// declaration (numbers, "a,b,c" vectors and lists, "v:n,v:n" pairs, WxH
// sizes, inline JSON objects); the scene loader then validates it as a
// scene file's. Throws naming "command line (FLAG)".
nlohmann::json flag_value(const ParamSpec& p, const std::string& text, const std::string& flag);

}  // namespace optivol

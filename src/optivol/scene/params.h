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

}  // namespace optivol

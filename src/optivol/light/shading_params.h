// The local-illumination, surface and refraction keys, declared beside the
// code that decodes them (light/shading_options.cpp; util/params.h).
#pragma once

#include <vector>

#include "optivol/util/params.h"

namespace optivol {

std::vector<ParamSpec> shading_params();
std::vector<ParamSpec> surface_params();
std::vector<ParamSpec> refraction_params();

}  // namespace optivol

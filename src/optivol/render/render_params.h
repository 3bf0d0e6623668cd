// The render keys each part of the renderer declares beside its own code
// (util/params.h): scene/params.cpp gathers them for the scene parser, the
// CLI and `optivol help`.
#pragma once

#include <vector>

#include "optivol/util/params.h"

namespace optivol {

std::vector<ParamSpec> estimator_params();    // render/scattering_render.cpp
std::vector<ParamSpec> film_params();         // render/film.cpp
std::vector<ParamSpec> integration_params();  // render/pick.cpp

}  // namespace optivol

// A reference file in JSON (written at set-up by VTK, nibabel, GDCM, ...),
// parsed by the library's parse_json.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "optivol/util/mapped_file.h"
#include "optivol/util/params.h"

namespace optivol::test {

// nlohmann's parser is compiled once, in util/params.cpp, rather than in
// every test unit that reads a reference: under ASan + UBSan it was about
// 4.5 s of each such unit's compile (docs/design.md, "A lean CI build").
// A file that is not valid JSON fails naming it.
inline nlohmann::json json_file(const std::string& path) { return parse_json(read_text_file(path), path); }

}  // namespace optivol::test

// Declared parameters (DESIGN.md §4): each named component declares its
// parameters once; the scene parser validates against them and `optivol help`
// prints them.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace optivol {

enum class ParamType { Number, Integer, Bool, String, Choice, Vec3, Size, Dims, Array, PathOrObject };

struct ParamSpec {
  std::string name;
  ParamType type;
  std::string default_value;  // as shown in help
  std::string doc;
  double lo = -1e300, hi = 1e300;  // inclusive range for numbers
  std::vector<std::string> choices;
};

struct ComponentSpec {
  std::string name;
  std::string summary;
  std::vector<ParamSpec> params;
};

const std::vector<ComponentSpec>& components();
const ComponentSpec* find_component(const std::string& name);
std::string type_name(ParamType t);

// Checks every key of `obj` against `spec`: unknown keys, wrong types and
// out-of-range values throw optivol::Error naming the key and `origin(key)`
// (the file or the command-line flag the value came from).
void validate_params(const nlohmann::json& obj, const ComponentSpec& spec,
                     const std::function<std::string(const std::string&)>& origin);

// Help text for one component (or the list of components when name is empty).
std::string help_text(const std::string& name);

}  // namespace optivol

// The declared-parameter machinery (DESIGN.md §4): a component declares its
// parameters once, typed, with defaults, ranges and docs, beside its own code
// (io/ and optics/ declare theirs); scene/params.h lists every component for
// the scene parser and `optivol help`.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "optivol/modes.h"

namespace optivol {

enum class ParamType { Number, Integer, Bool, String, Choice, Vec3, Size, Dims, Array, PathOrObject };

struct ParamSpec {
  std::string name;
  ParamType type;
  std::string default_value;  // as shown in help
  std::string doc;
  double lo = -1e300, hi = 1e300;  // inclusive range for numbers
  std::vector<std::string> choices;
  // The command-line flag (CLI11 spellings, "--iso,--isovalue"; the first
  // names the origin in errors). A Bool flag "--no-X" sets false, any other
  // true. Empty: scene files only.
  std::string flag;
  // How an Array flag's text becomes the JSON array: repeated flags (one
  // string each), "a,b,c" numbers, or "v:n,v:n" pairs.
  enum class ListForm : uint8_t { Repeated, Numbers, Pairs } list = ListForm::Numbers;
  // Fills the component's options (a pointer to its own options struct) from
  // the validated value; empty where the component reads the key itself.
  std::function<void(void* options, const nlohmann::json& value)> assign;
  // The part of the component the key belongs to (help lists keys by group).
  std::string group;
};

struct ComponentSpec {
  std::string name;
  std::string summary;
  std::vector<ParamSpec> params;
};

std::string type_name(ParamType t);

// A key that fills Options::*member by type (the component's own options).
template <class Options, class T>
ParamSpec member_param(ParamSpec p, const char* flag, T Options::*member) {
  p.flag = flag;
  p.assign = [member](void* o, const nlohmann::json& j) { static_cast<Options*>(o)->*member = j.get<T>(); };
  return p;
}
// A mode key (optivol/modes.h): its choices are the mode's names, decoded
// into the enum once, here, at load.
template <class Options, class E>
ParamSpec member_param(ParamSpec p, const char* flag, Mode<E> Options::*member) {
  p.flag = flag;
  p.type = ParamType::Choice;
  p.choices = Mode<E>::names();
  p.assign = [member](void* o, const nlohmann::json& j) {
    static_cast<Options*>(o)->*member = Mode<E>(j.get<std::string>());
  };
  return p;
}
// A key with its flag that the loader reads itself (paths resolved against
// the scene file, files to load, derived fields).
inline ParamSpec reader_param(ParamSpec p, const char* flag, ParamSpec::ListForm list = ParamSpec::ListForm::Numbers) {
  p.flag = flag;
  p.list = list;
  return p;
}
// Sets every key's help group.
inline std::vector<ParamSpec> in_group(std::vector<ParamSpec> v, const char* group) {
  for (ParamSpec& p : v) p.group = group;
  return v;
}

// Checks every key of `obj` against `spec`: unknown keys, wrong types and
// out-of-range values throw optivol::Error naming the key and `origin(key)`
// (the file or the command-line flag the value came from).
void validate_params(const nlohmann::json& obj, const ComponentSpec& spec,
                     const std::function<std::string(const std::string&)>& origin);

// Help text for one component: its summary, then each key with its type,
// default, doc and choices, in declaration order.
std::string format_help(const ComponentSpec& spec);

}  // namespace optivol

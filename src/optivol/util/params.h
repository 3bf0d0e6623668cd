// The declared-parameter machinery (DESIGN.md §4): a component declares its
// parameters once, typed, with defaults, ranges and docs, beside its own code
// (io/ and optics/ declare theirs); scene/params.h lists every component for
// the scene parser and `optivol help`.
#pragma once

#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <typeinfo>
#include <vector>

#include "optivol/modes.h"

namespace optivol {

// Paths: one path, or a non-empty array of them (on the command line, the
// flag takes one or more values: a shell glob).
enum class ParamType { Number, Integer, Bool, String, Choice, Vec3, Size, Dims, Array, PathOrObject, Paths };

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
  // Fills the component's options from the validated value: `options` points
  // to the struct of type *options_type (the component's own; the caller
  // finds that part of its whole options, render_options_part for the render
  // keys). Empty where the loader reads the key itself (files to load).
  std::function<void(void* options, const nlohmann::json& value)> assign;
  const std::type_info* options_type = nullptr;
  // A file path (a String key, or after `path_prefix` where the value has
  // it, as in "merl:PATH"): the loader resolves it (a scene file's paths are
  // relative to the file) before assign.
  bool path = false;
  std::string path_prefix;
  // Arrays: at most this many entries, and each checked by `item` (an error
  // message, or empty when the entry is valid). Run by validate_params.
  size_t max_items = size_t(-1);
  std::function<std::string(const nlohmann::json& entry)> item;
  // The part of the component the key belongs to (help lists keys by group).
  std::string group;
};

struct ComponentSpec {
  std::string name;
  std::string summary;
  std::vector<ParamSpec> params;
};

std::string type_name(ParamType t);

// JSON text parsed, or an Error naming `source` ("invalid JSON: ..."); every
// one of nlohmann's exceptions (a syntax error, a number that overflows a
// double) becomes that Error.
nlohmann::json parse_json(const std::string& text, const std::string& source);

// A key that fills Options::*member by type (the component's own options).
template <class Options, class T>
ParamSpec member_param(ParamSpec p, const char* flag, T Options::*member) {
  p.flag = flag;
  p.options_type = &typeid(Options);
  p.assign = [member](void* o, const nlohmann::json& j) { static_cast<Options*>(o)->*member = j.get<T>(); };
  return p;
}
// A key that fills its component's options through `set` (one key setting
// several members, such as size's width and height).
template <class Options>
ParamSpec options_param(ParamSpec p, const char* flag, void (*set)(Options&, const nlohmann::json&),
                        ParamSpec::ListForm list = ParamSpec::ListForm::Numbers) {
  p.flag = flag;
  p.list = list;
  p.options_type = &typeid(Options);
  p.assign = [set](void* o, const nlohmann::json& j) { set(*static_cast<Options*>(o), j); };
  return p;
}
// An array key: at most n entries, each valid by `item`.
inline ParamSpec items(ParamSpec p, size_t n, std::function<std::string(const nlohmann::json&)> item) {
  p.max_items = n;
  p.item = std::move(item);
  return p;
}
// `items` checker of Array keys whose entries are finite numbers.
inline std::string number_entry(const nlohmann::json& e) {
  return e.is_number() && std::isfinite(e.get<double>()) ? "" : "entries must be numbers";
}
// The flag's list form (ParamSpec::ListForm) of an Array key.
inline ParamSpec listed(ParamSpec p, ParamSpec::ListForm list) {
  p.list = list;
  return p;
}
// A path key (resolved by the loader), optionally only after a prefix.
inline ParamSpec path_param(ParamSpec p, const char* prefix = "") {
  p.path = true;
  p.path_prefix = prefix;
  return p;
}
// A mode key (optivol/modes.h): its choices are the mode's names, decoded
// into the enum once, here, at load.
template <class Options, class E>
ParamSpec member_param(ParamSpec p, const char* flag, Mode<E> Options::*member) {
  p.flag = flag;
  p.type = ParamType::Choice;
  p.choices = Mode<E>::names();
  p.options_type = &typeid(Options);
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

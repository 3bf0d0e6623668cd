#include "optivol/util/params.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "optivol/error.h"

namespace optivol {

std::string type_name(ParamType t) {
  switch (t) {
    case ParamType::Number: return "number";
    case ParamType::Integer: return "integer";
    case ParamType::Bool: return "bool";
    case ParamType::String: return "string";
    case ParamType::Choice: return "choice";
    case ParamType::Vec3: return "[x, y, z]";
    case ParamType::Size: return "[w, h]";
    case ParamType::Dims: return "[nx, ny, nz]";
    case ParamType::Array: return "array";
    case ParamType::PathOrObject: return "path | object";
    case ParamType::Paths: return "path | [paths]";
  }
  return "?";
}

void validate_params(const nlohmann::json& obj, const ComponentSpec& spec,
                     const std::function<std::string(const std::string&)>& origin) {
  if (!obj.is_object()) fail(origin(""), spec.name + " must be a JSON object");
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const std::string& key = it.key();
    const ParamSpec* p = nullptr;
    for (const auto& q : spec.params)
      if (q.name == key) p = &q;
    if (!p) {
      std::string known;
      for (const auto& q : spec.params) known += (known.empty() ? "" : ", ") + q.name;
      fail(origin(key), "unknown key '" + key + "' (known: " + known + ")");
    }
    const nlohmann::json& v = it.value();
    auto bad = [&](const std::string& why) { fail(origin(key), "key '" + key + "': " + why); };
    auto in_range = [&](double x) {
      if (!std::isfinite(x) || x < p->lo || x > p->hi) {
        std::ostringstream s;
        s << "value " << x << " is out of range [" << p->lo << ", " << p->hi << "]";
        bad(s.str());
      }
    };
    switch (p->type) {
      case ParamType::Number:
        if (!v.is_number()) bad("must be a number");
        in_range(v.get<double>());
        break;
      case ParamType::Integer:
        if (!v.is_number_integer()) bad("must be an integer");
        in_range(v.get<double>());
        break;
      case ParamType::Bool:
        if (!v.is_boolean()) bad("must be true or false");
        break;
      case ParamType::String:
        if (!v.is_string()) bad("must be a string");
        break;
      case ParamType::Choice: {
        if (!v.is_string()) bad("must be a string");
        bool ok = false;
        std::string list;
        for (const auto& c : p->choices) {
          ok = ok || v == c;
          list += (list.empty() ? "" : ", ") + c;
        }
        if (!ok) bad("'" + v.get<std::string>() + "' is not one of " + list);
        break;
      }
      case ParamType::Vec3:
      case ParamType::Size:
      case ParamType::Dims: {
        const bool integer = p->type != ParamType::Vec3;
        const size_t n = p->type == ParamType::Size ? 2 : 3;
        if (!v.is_array() || v.size() != n) bad("must be an array of " + std::to_string(n) + " numbers");
        for (const auto& x : v) {
          if (integer ? !x.is_number_integer() : !x.is_number())
            bad(integer ? "entries must be integers" : "components must be numbers");
          in_range(x.get<double>());
        }
        break;
      }
      case ParamType::Array:
        if (!v.is_array()) bad("must be an array");
        if (v.size() > p->max_items) bad("at most " + std::to_string(p->max_items) + " entries");
        if (p->item)
          for (const auto& e : v) {
            const std::string why = p->item(e);
            if (!why.empty()) bad(why);
          }
        break;
      case ParamType::PathOrObject:
        if (!v.is_string() && !v.is_object()) bad("must be a file path or an object");
        break;
      case ParamType::Paths: {
        const bool ok = v.is_string() || (v.is_array() && !v.empty() &&
                                          std::all_of(v.begin(), v.end(), [](const auto& e) { return e.is_string(); }));
        if (!ok) bad("must be a file path or a non-empty array of file paths");
        break;
      }
    }
  }
}

std::string format_help(const ComponentSpec& c) {
  std::ostringstream s;
  s << c.name << ": " << c.summary << "\n";
  std::string group;
  for (const auto& p : c.params) {
    if (p.group != group) {
      group = p.group;
      s << "\n [" << group << "]\n";
    }
    s << "  " << p.name << " (" << type_name(p.type) << ", default " << p.default_value << ")\n      " << p.doc;
    if (!p.choices.empty()) {
      s << " [";
      for (size_t i = 0; i < p.choices.size(); ++i) s << (i ? "|" : "") << p.choices[i];
      s << "]";
    }
    s << "\n";
  }
  return s.str();
}

nlohmann::json parse_json(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    fail(source, std::string("invalid JSON: ") + e.what());
  }
}

}  // namespace optivol

// Raw samples + JSON sidecar: {"file", "dims", "spacing", "origin", "dtype", "endian", "offset"}.
#include <nlohmann/json.hpp>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/header_text.h"
#include "optivol/io/payload.h"
#include "optivol/util/mapped_file.h"
#include "optivol/util/params.h"

namespace optivol {

std::shared_ptr<Volume> read_raw_sidecar(const std::string& path) {
  using nlohmann::json;
  const json j = parse_json(read_text_file(path), path);
  if (!j.is_object()) fail(path, "a raw sidecar must be a JSON object");
  // Keys, types and choices against the declared parameters ('optivol help raw').
  validate_params(j, raw_params(), [&](const std::string&) { return path; });
  auto vec3 = [&](const char* key, bool integer, Vec3 def, std::array<int64_t, 3>* dims) {
    if (!j.contains(key)) {
      if (dims) fail(path, std::string("missing key '") + key + "'");
      return def;
    }
    const json& a = j[key];
    if (!a.is_array() || a.size() != 3) fail(path, std::string("'") + key + "' must be an array of 3 numbers");
    Vec3 v;
    for (int i = 0; i < 3; ++i) {
      if (integer ? !a[i].is_number_integer() : !a[i].is_number())
        fail(path,
             std::string("'") + key + "[" + std::to_string(i) + "]' must be " + (integer ? "an integer" : "a number"));
      if (dims)
        (*dims)[i] = a[i].get<int64_t>();
      else
        v[i] = a[i].get<float>();
    }
    return v;
  };
  PayloadSpec spec;
  vec3("dims", true, Vec3(), &spec.geometry.dims);
  spec.geometry.spacing = vec3("spacing", false, Vec3(1, 1, 1), nullptr);
  spec.geometry.origin = vec3("origin", false, Vec3(0, 0, 0), nullptr);
  if (!j.contains("file") || !j["file"].is_string()) fail(path, "missing string key 'file'");
  spec.data_file = sibling_path(path, j["file"].get<std::string>());
  if (!j.contains("dtype") || !j["dtype"].is_string()) fail(path, "missing string key 'dtype'");
  spec.type = parse_stored_type(j["dtype"].get<std::string>(), path + ": 'dtype'");
  if (j.contains("endian")) {
    const json& e = j["endian"];
    if (!e.is_string() || (e != "little" && e != "big")) fail(path, "'endian' must be \"little\" or \"big\"");
    spec.big_endian = e == "big";
  }
  if (j.contains("offset")) {
    if (!j["offset"].is_number_unsigned()) fail(path, "'offset' must be a non-negative integer");
    spec.offset = j["offset"].get<uint64_t>();
  }
  if (j.contains("encoding")) {
    const json& e = j["encoding"];
    if (!e.is_string() || (e != "raw" && e != "gzip")) fail(path, "'encoding' must be \"raw\" or \"gzip\"");
    spec.gzip = e == "gzip";
  }
  return load_payload(spec, path);
}

const ComponentSpec& raw_params() {
  using P = ParamSpec;
  static const ComponentSpec spec = {
      "raw",
      "JSON sidecar describing a raw volume file.",
      {
          P{"file", ParamType::String, "(required)", "raw data file, relative to the sidecar"},
          P{"dims", ParamType::Dims, "(required)", "samples along x, y, z (x fastest in the file)"},
          P{"spacing", ParamType::Vec3, "[1, 1, 1]", "distance between samples"},
          P{"origin", ParamType::Vec3, "[0, 0, 0]", "position of sample (0, 0, 0)"},
          P{"dtype",
            ParamType::Choice,
            "(required)",
            "stored sample type",
            -1e300,
            1e300,
            {"uint8", "int8", "int16", "uint16", "int32", "uint32", "float32", "float64"}},
          P{"endian", ParamType::Choice, "little", "byte order", -1e300, 1e300, {"little", "big"}},
          P{"offset", ParamType::Integer, "0", "bytes to skip at the start of the file", 0, 9.2e18},
          P{"encoding", ParamType::Choice, "raw", "payload encoding", -1e300, 1e300, {"raw", "gzip"}},
      }};
  return spec;
}

}  // namespace optivol

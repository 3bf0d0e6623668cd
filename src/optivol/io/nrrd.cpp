// NRRD (teem's "nearly raw raster data"): attached (.nrrd) or detached (.nhdr)
// headers, raw and gzip encodings, spacings or space directions + space origin
// (the full affine: rotations, flips, shear), in the `space` frame.
#include <algorithm>
#include <cmath>
#include <map>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/header_text.h"
#include "optivol/io/payload.h"
#include "optivol/util/mapped_file.h"

namespace optivol {

namespace {
// "(1,0,0) (0,2,0) none" -> vectors; "none" gives an empty vector.
std::vector<std::vector<double>> parse_vectors(const std::string& s, const std::string& where) {
  std::vector<std::vector<double>> out;
  for (const std::string& tok : split_ws(s)) {
    if (tok == "none") {
      out.push_back({});
      continue;
    }
    if (tok.size() < 2 || tok.front() != '(' || tok.back() != ')')
      fail(where, "expected (x,y,z) vectors, got '" + tok + "'");
    std::vector<double> v;
    std::string inner = tok.substr(1, tok.size() - 2), cur;
    for (char c : inner + ",") {
      if (c == ',') {
        v.push_back(parse_number(trim(cur), where));
        cur.clear();
      } else {
        cur += c;
      }
    }
    out.push_back(v);
  }
  return out;
}
}  // namespace

std::shared_ptr<Volume> read_nrrd(const std::string& path) {
  const MappedFile file(path);
  const char* p = reinterpret_cast<const char*>(file.data());
  const size_t n = file.size();
  if (n < 8 || std::string(p, 4) != "NRRD") fail(path, "not a NRRD file (no NRRD magic)");
  std::map<std::string, std::string> field;
  size_t pos = 0;
  bool first = true, blank_found = false;
  while (pos < n) {
    const std::string line = next_line(p, n, pos);
    if (first) {
      first = false;
      continue;  // magic line
    }
    if (line.empty()) {
      blank_found = true;
      break;
    }
    if (line[0] == '#') continue;
    if (line.find(":=") != std::string::npos) continue;  // key/value pairs
    const size_t colon = line.find(": ");
    if (colon == std::string::npos) fail(path, "malformed header line '" + line + "'");
    std::string key = line.substr(0, colon);
    std::transform(key.begin(), key.end(), key.begin(), ::tolower);
    field[key] = trim(line.substr(colon + 2));
  }
  auto get = [&](const std::string& k) -> const std::string* {
    auto it = field.find(k);
    return it == field.end() ? nullptr : &it->second;
  };
  const std::string* type = get("type");
  const std::string* dim = get("dimension");
  const std::string* sizes = get("sizes");
  const std::string* enc = get("encoding");
  if (!type || !dim || !sizes || !enc)
    fail(path, "header lacks one of the required fields type, dimension, sizes, encoding");
  PayloadSpec spec;
  spec.type = parse_stored_type(*type, path + ": field 'type'");
  if (parse_integer(*dim, path + ": field 'dimension'") != 3)
    fail(path, "dimension is " + *dim + "; optivol reads 3D scalar volumes");
  const auto sz = split_ws(*sizes);
  if (sz.size() != 3) fail(path, "'sizes' must list 3 sizes");
  for (int a = 0; a < 3; ++a) spec.geometry.dims[a] = parse_integer(sz[a], path + ": field 'sizes'");
  if (*enc == "raw")
    spec.gzip = false;
  else if (*enc == "gzip" || *enc == "gz")
    spec.gzip = true;
  else
    fail(path, "encoding '" + *enc + "' is not supported (raw and gzip are)");
  if (const std::string* e = get("endian")) {
    if (*e != "little" && *e != "big") fail(path, "field 'endian' must be little or big");
    spec.big_endian = *e == "big";
  }
  if (const std::string* s = get("spacings")) {
    const auto v = split_ws(*s);
    if (v.size() != 3) fail(path, "'spacings' must list 3 values");
    for (int a = 0; a < 3; ++a)
      spec.geometry.spacing[a] = float(std::fabs(parse_number(v[a], path + ": field 'spacings'")));
  }
  // The world frame (`space`): RAS, LAS and LPS declare anatomy (LAS is
  // turned into RAS here, x negated); scanner-xyz and the 3D-handed spaces do
  // not. Spaces with time are not 3D scalar volumes.
  double flip_x = 1.0;
  if (const std::string* s = get("space")) {
    std::string sp = *s;
    std::transform(sp.begin(), sp.end(), sp.begin(), ::tolower);
    if (sp == "right-anterior-superior" || sp == "ras") {
      spec.geometry.frame = AnatomicalFrame::RAS;
    } else if (sp == "left-anterior-superior" || sp == "las") {
      spec.geometry.frame = AnatomicalFrame::RAS;
      flip_x = -1.0;
    } else if (sp == "left-posterior-superior" || sp == "lps") {
      spec.geometry.frame = AnatomicalFrame::LPS;
    } else if (sp == "scanner-xyz" || sp == "3d-right-handed" || sp == "3d-left-handed") {
      spec.geometry.frame = AnatomicalFrame::None;
    } else {
      fail(path, "space '" + *s +
                     "' is not a 3D space optivol reads (RAS, LAS, LPS, scanner-xyz, 3D-right-handed, 3D-left-handed)");
    }
  }
  if (const std::string* s = get("space dimension")) {
    if (parse_integer(*s, path + ": field 'space dimension'") != 3) fail(path, "'space dimension' must be 3");
  }
  // Index-to-world: `space directions` are the columns (the world step of
  // each index axis), `space origin` the offset; both in the `space` frame.
  double M[9] = {spec.geometry.spacing.x, 0, 0, 0, spec.geometry.spacing.y, 0, 0, 0, spec.geometry.spacing.z};
  double t[3] = {0, 0, 0};
  if (const std::string* s = get("space directions")) {
    const auto v = parse_vectors(*s, path + ": field 'space directions'");
    if (v.size() != 3) fail(path, "'space directions' must give 3 vectors");
    for (int a = 0; a < 3; ++a) {
      if (v[a].size() != 3)
        fail(path,
             "'space directions' vector " + std::to_string(a) + " must have 3 components (none: a non-spatial axis)");
      for (int r = 0; r < 3; ++r) M[3 * r + a] = v[a][size_t(r)];
    }
  }
  if (const std::string* s = get("space origin")) {
    const auto v = parse_vectors(*s, path + ": field 'space origin'");
    if (v.size() != 1 || v[0].size() != 3) fail(path, "'space origin' must be one (x,y,z) vector");
    for (int a = 0; a < 3; ++a) t[a] = v[0][size_t(a)];
  }
  for (int c = 0; c < 3; ++c) M[c] *= flip_x;
  t[0] *= flip_x;
  set_index_to_world(spec.geometry, M, t, path);
  const std::string* data_file = get("data file");
  if (!data_file) data_file = get("datafile");
  uint64_t line_skip = 0;
  if (const std::string* s = get("line skip")) line_skip = uint64_t(parse_integer(*s, path + ": field 'line skip'"));
  if (const std::string* s = get("lineskip")) line_skip = uint64_t(parse_integer(*s, path + ": field 'lineskip'"));
  long long byte_skip = 0;
  if (const std::string* s = get("byte skip")) byte_skip = parse_integer(*s, path + ": field 'byte skip'");
  if (const std::string* s = get("byteskip")) byte_skip = parse_integer(*s, path + ": field 'byteskip'");
  if (data_file) {
    if (split_ws(*data_file).size() != 1 || *data_file == "LIST")
      fail(path, "multi-file 'data file' lists are not supported");
    spec.data_file = sibling_path(path, *data_file);
    if (line_skip > 0) {
      const MappedFile df(spec.data_file);
      uint64_t off = 0, lines = 0;
      while (off < df.size() && lines < line_skip)
        if (df.data()[off++] == '\n') ++lines;
      spec.offset = off;
    }
  } else {
    if (!blank_found) fail(path, "header has no blank line ending it and no 'data file'");
    spec.data_file = path;
    spec.offset = pos;
  }
  if (byte_skip == -1) {
    if (spec.gzip) fail(path, "'byte skip: -1' is not allowed with gzip encoding");
    spec.data_at_end = true;
  } else if (byte_skip < 0) {
    fail(path, "'byte skip' must be >= 0 or -1");
  } else if (spec.gzip) {
    // With gzip, byte skip applies to the decompressed stream in the NRRD spec;
    // only 0 is supported.
    if (byte_skip != 0) fail(path, "'byte skip' with gzip encoding is not supported");
  } else {
    spec.offset += uint64_t(byte_skip);
  }
  return load_payload(spec, path);
}

}  // namespace optivol

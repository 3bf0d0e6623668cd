// MetaImage (ITK's MetaIO): "Key = Value" header (.mha with the data attached
// after ElementDataFile = LOCAL, or .mhd naming a data file), zlib compression,
// TransformMatrix and Offset as the index-to-world affine.
#include <algorithm>
#include <cmath>
#include <map>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/header_text.h"
#include "optivol/io/payload.h"
#include "optivol/util/mapped_file.h"

namespace optivol {

std::shared_ptr<Volume> read_metaimage(const std::string& path) {
  const MappedFile file(path);
  const char* p = reinterpret_cast<const char*>(file.data());
  const size_t n = file.size();
  std::map<std::string, std::string> field;
  size_t pos = 0;
  bool have_data_key = false;
  while (pos < n && !have_data_key) {
    const std::string line = trim(next_line(p, n, pos));
    if (line.empty()) continue;
    const size_t eq = line.find('=');
    if (eq == std::string::npos) fail(path, "malformed MetaImage header line '" + line.substr(0, 60) + "'");
    const std::string key = trim(line.substr(0, eq));
    field[key] = trim(line.substr(eq + 1));
    if (key == "ElementDataFile") have_data_key = true;  // always the last key
  }
  auto get = [&](const std::string& k) -> const std::string* {
    auto it = field.find(k);
    return it == field.end() ? nullptr : &it->second;
  };
  if (!have_data_key) fail(path, "not a MetaImage header (no ElementDataFile)");
  auto truth = [&](const std::string& k) {
    const std::string* v = get(k);
    return v && (*v == "True" || *v == "true" || *v == "1");
  };
  const std::string* ndims = get("NDims");
  if (!ndims || parse_integer(*ndims, path + ": NDims") != 3) fail(path, "NDims must be 3");
  if (const std::string* ch = get("ElementNumberOfChannels"))
    if (parse_integer(*ch, path + ": ElementNumberOfChannels") != 1)
      fail(path, "only single-channel images are supported");
  PayloadSpec spec;
  const std::string* dimsize = get("DimSize");
  if (!dimsize) fail(path, "missing DimSize");
  const auto d = split_ws(*dimsize);
  if (d.size() != 3) fail(path, "DimSize must list 3 sizes");
  for (int a = 0; a < 3; ++a) spec.geometry.dims[a] = parse_integer(d[a], path + ": DimSize");
  const std::string* sp = get("ElementSpacing");
  if (!sp) sp = get("ElementSize");
  if (sp) {
    const auto v = split_ws(*sp);
    if (v.size() != 3) fail(path, "ElementSpacing must list 3 values");
    for (int a = 0; a < 3; ++a) spec.geometry.spacing[a] = float(parse_number(v[a], path + ": ElementSpacing"));
  }
  // Index-to-world: Offset + D diag(ElementSpacing) index, where
  // TransformMatrix (or its synonyms Rotation, Orientation) lists the world
  // direction of index axis 0, then 1, then 2, as ITK's MetaImageIO reads it
  // (the rows as written are D's columns). ITK's physical space is LPS: a
  // file whose AnatomicalOrientation names one (ITK writes e.g. RAI) is in
  // LPS; VTK's writer puts "???" there, and such files, and files without
  // the key, declare no anatomy.
  double M[9] = {spec.geometry.spacing.x, 0, 0, 0, spec.geometry.spacing.y, 0, 0, 0, spec.geometry.spacing.z};
  double off[3] = {0, 0, 0};
  for (const char* k : {"TransformMatrix", "Rotation", "Orientation"}) {
    if (const std::string* o = get(k)) {
      const auto v = split_ws(*o);
      if (v.size() != 9) fail(path, std::string(k) + " must list 9 values");
      for (int axis = 0; axis < 3; ++axis)
        for (int r = 0; r < 3; ++r)
          M[3 * r + axis] = parse_number(v[size_t(3 * axis + r)], path + ": " + k) * spec.geometry.spacing[axis];
      break;
    }
  }
  for (const char* k : {"Offset", "Position", "Origin"}) {
    if (const std::string* o = get(k)) {
      const auto v = split_ws(*o);
      if (v.size() != 3) fail(path, std::string(k) + " must list 3 values");
      for (int a = 0; a < 3; ++a) off[a] = parse_number(v[size_t(a)], path + ": " + k);
      break;
    }
  }
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(spec.geometry.spacing[a]) || !(spec.geometry.spacing[a] > 0))
      fail(path, "ElementSpacing along axis " + std::to_string(a) + " must be finite and positive");
  set_index_to_world(spec.geometry, M, off, path);
  if (const std::string* ao = get("AnatomicalOrientation"))
    if (ao->find('?') == std::string::npos && !ao->empty()) spec.geometry.frame = AnatomicalFrame::LPS;
  const std::string* et = get("ElementType");
  if (!et) fail(path, "missing ElementType");
  static const std::map<std::string, StoredType> types = {
      {"MET_UCHAR", StoredType::U8},   {"MET_CHAR", StoredType::I8},   {"MET_SHORT", StoredType::I16},
      {"MET_USHORT", StoredType::U16}, {"MET_INT", StoredType::I32},   {"MET_UINT", StoredType::U32},
      {"MET_FLOAT", StoredType::F32},  {"MET_DOUBLE", StoredType::F64}};
  const auto t = types.find(*et);
  if (t == types.end()) fail(path, "ElementType " + *et + " is not supported");
  spec.type = t->second;
  spec.big_endian = truth("BinaryDataByteOrderMSB") || truth("ElementByteOrderMSB");
  spec.gzip = truth("CompressedData");
  const std::string& df = *get("ElementDataFile");
  long long header_size = 0;
  if (const std::string* hs = get("HeaderSize")) header_size = parse_integer(*hs, path + ": HeaderSize");
  if (df == "LOCAL") {
    spec.data_file = path;
    spec.offset = pos;
  } else {
    if (df == "LIST" || split_ws(df).size() != 1) fail(path, "multi-file ElementDataFile is not supported");
    spec.data_file = sibling_path(path, df);
    if (header_size == -1) {
      if (spec.gzip) fail(path, "HeaderSize = -1 with compressed data is not supported");
      spec.data_at_end = true;
    } else if (header_size < 0) {
      fail(path, "HeaderSize must be >= 0 or -1");
    } else {
      spec.offset = uint64_t(header_size);
    }
  }
  return load_payload(spec, path);
}

}  // namespace optivol

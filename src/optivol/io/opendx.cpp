// OpenDX native files (.dx) holding tetrahedral fields, as in Debian's
// dxsamples (hyper.dx): a text header of objects -- arrays with
// "type float|int rank R shape S items N msb|lsb ieee data OFFSET" (or
// "data follows" with the values inline as text), and fields naming their
// "positions", "connections" and "data" components -- then "end" and a binary
// section that the offsets point into. There is no OpenDX
// library for C++ in Debian; the format is small enough to read here (see
// docs/design.md).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

#include "optivol/bulk_allocator.h"
#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/header_text.h"
#include "optivol/util/mapped_file.h"

namespace optivol {

namespace {
struct DxArray {
  bool is_float = true;
  int rank = 0, shape = 1;
  int64_t items = 0;
  bool msb = false;
  int64_t offset = -1;  // into the binary section; -1 for inline arrays
  bool inline_data = false;
  std::vector<float> values;  // inline ("data follows") arrays
  std::string element_type, dep;
};

struct DxField {
  std::map<std::string, std::string> components;  // component -> object id
};

// Tokens of one header line, quotes removed.
std::vector<std::string> tokens(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
      if (!quoted) {
        out.push_back(cur);
        cur.clear();
      }
    } else if (!quoted && (c == ' ' || c == '\t' || c == '\r')) {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}
}  // namespace

std::shared_ptr<TetMesh> read_opendx(const std::string& path) {
  const MappedFile file(path);
  const char* p = reinterpret_cast<const char*>(file.data());
  const size_t n = file.size();
  std::map<std::string, DxArray> arrays;
  std::map<std::string, DxField> fields;
  std::vector<std::string> field_order;
  std::string current;
  bool current_is_field = false;
  size_t pos = 0, data_start = 0;
  bool ended = false;
  while (pos < n) {
    const std::string line = next_line(p, n, pos);
    const auto t = tokens(line);
    if (t.empty() || t[0][0] == '#') continue;
    if (t[0] == "end") {
      ended = true;
      data_start = pos;
      break;
    }
    if (t[0] == "object" && t.size() >= 4 && t[2] == "class") {
      current = t[1];
      current_is_field = t[3] == "field";
      if (t[3] == "array") {
        DxArray a;
        for (size_t i = 4; i + 1 < t.size(); ++i) {
          const std::string where = path + ": object " + current;
          if (t[i] == "type") a.is_float = t[i + 1] == "float";
          if (t[i] == "type" && t[i + 1] != "float" && t[i + 1] != "int")
            fail(path, "object " + current + ": array type '" + t[i + 1] + "' is not supported (float, int)");
          auto small = [&](const std::string& s) {
            const long long v = parse_integer(s, where);
            if (v < 0 || v > 16) fail(path, "object " + current + ": rank or shape " + s + " is out of range (0-16)");
            return int(v);
          };
          if (t[i] == "rank") a.rank = small(t[i + 1]);
          if (t[i] == "shape") a.shape = small(t[i + 1]);
          if (t[i] == "items") a.items = parse_integer(t[i + 1], where);
          if (t[i] == "data") {
            if (t[i + 1] == "follows")
              a.inline_data = true;
            else
              a.offset = parse_integer(t[i + 1], where);
          }
        }
        a.msb = std::find(t.begin(), t.end(), "msb") != t.end();
        if (a.items < 0 || a.shape < 1) fail(path, "object " + current + ": bad items or shape");
        if (a.inline_data) {
          // The values follow as text, items x shape numbers across lines.
          size_t count = 0;
          if (__builtin_mul_overflow(size_t(a.items), size_t(a.rank == 0 ? 1 : a.shape), &count) || count > n)
            fail(path, "object " + current + ": more inline values than the file has bytes");
          check_memory(path, "object " + current + "'s " + std::to_string(count) + " values", count * sizeof(float));
          a.values.reserve(count);
          const std::string where = path + ": object " + current + " data";
          while (a.values.size() < count) {
            if (pos >= n) fail(path, "object " + current + ": the file ends inside its inline data");
            const auto words = tokens(next_line(p, n, pos));
            if (!words.empty() && words[0][0] == '#') continue;
            for (const auto& w : words) a.values.push_back(float(parse_number(w, where)));
          }
          if (a.values.size() != count)
            fail(path, "object " + current + ": " + std::to_string(a.values.size()) + " inline values for " +
                           std::to_string(count));
        } else if (std::find(t.begin(), t.end(), "ieee") == t.end() &&
                   std::find(t.begin(), t.end(), "binary") == t.end()) {
          fail(path, "object " + current + ": only binary (ieee) or inline text arrays are supported");
        }
        arrays[current] = a;
      } else if (current_is_field) {
        fields[current];
        field_order.push_back(current);
      }
      continue;
    }
    if (t[0] == "attribute" && t.size() >= 4 && arrays.count(current)) {
      if (t[1] == "element type") arrays[current].element_type = t[3];
      if (t[1] == "dep") arrays[current].dep = t[3];
      continue;
    }
    if (t[0] == "component" && t.size() >= 4 && current_is_field) fields[current].components[t[1]] = t[3];
  }
  if (!ended) fail(path, "no 'end' line closing the OpenDX header");
  // Every array must lie inside the file, used or not: a short file is truncated.
  for (const auto& [id, a] : arrays) {
    if (a.inline_data) continue;
    size_t bytes = 0;
    const bool overflow = __builtin_mul_overflow(size_t(a.items), size_t(a.rank == 0 ? 1 : a.shape) * 4, &bytes);
    if (overflow || a.offset < 0 || uint64_t(a.offset) > n - data_start || bytes > n - data_start - size_t(a.offset))
      fail(path, "object " + id + ": " + std::to_string(bytes) + " bytes at offset " + std::to_string(a.offset) +
                     " run past the end of the file (truncated file or a header that lies)");
  }

  // The array a field's component names (an error when it names none).
  auto array = [&](const std::string& id) -> const DxArray& {
    const auto it = arrays.find(id);
    if (it == arrays.end()) fail(path, "a field references object " + id + ", which is not an array");
    return it->second;
  };
  // Reads array `id` as floats (ints converted), checking it lies in the file.
  auto values = [&](const std::string& id) {
    const DxArray& a = array(id);
    if (a.inline_data) return a.values;
    const size_t count = size_t(a.items) * size_t(a.rank == 0 ? 1 : a.shape);  // in the file: checked above
    std::vector<float> out(count);
    const char* src = p + data_start + size_t(a.offset);
    const bool swap = a.msb != (__BYTE_ORDER__ == __ORDER_BIG_ENDIAN__);
    for (size_t i = 0; i < count; ++i) {
      char b[4];
      std::memcpy(b, src + 4 * i, 4);
      if (swap) {
        std::swap(b[0], b[3]);
        std::swap(b[1], b[2]);
      }
      if (a.is_float) {
        std::memcpy(&out[i], b, 4);
      } else {
        int32_t v;
        std::memcpy(&v, b, 4);
        out[i] = float(v);
      }
    }
    return out;
  };

  // The mesh: the first field whose connections are tetrahedra.
  std::string mesh_field;
  for (const auto& name : field_order) {
    const auto& c = fields[name].components;
    if (c.count("positions") && c.count("connections") && arrays.count(c.at("connections")) &&
        arrays[c.at("connections")].element_type == "tetrahedra") {
      mesh_field = name;
      break;
    }
  }
  if (mesh_field.empty()) fail(path, "no field with tetrahedral connections");
  const auto& mc = fields[mesh_field].components;
  const DxArray& pa = array(mc.at("positions"));
  const DxArray& ca = array(mc.at("connections"));
  if (pa.shape != 3 || ca.shape != 4 || pa.rank != 1 || ca.rank != 1 || ca.is_float)
    fail(path, "positions must be 3-vectors and connections int 4-tuples (rank 1)");
  auto m = std::make_shared<TetMesh>(path);
  const std::vector<float> pos_v = values(mc.at("positions"));
  for (int64_t i = 0; i < pa.items; ++i)
    m->points.push_back(Vec3(pos_v[size_t(3 * i)], pos_v[size_t(3 * i + 1)], pos_v[size_t(3 * i + 2)]));
  const std::vector<float> con = values(mc.at("connections"));
  // Vertex indices: whole numbers an int32 holds (inline text may give any
  // number; finalize checks that they name a vertex).
  auto index = [&](float x) {
    if (!(x >= -2147483648.0f && x < 2147483648.0f) || x != std::floor(x))
      fail(path, "a connection's vertex index " + std::to_string(x) + " is not an integer index");
    return int32_t(x);
  };
  for (int64_t i = 0; i < ca.items; ++i)
    m->add_tetrahedron({index(con[size_t(4 * i)]), index(con[size_t(4 * i + 1)]), index(con[size_t(4 * i + 2)]),
                        index(con[size_t(4 * i + 3)])});
  // Data of every field defined on the same positions (the same values, even
  // if stored in another object): scalars as they are, vectors as magnitudes.
  for (const auto& name : field_order) {
    const auto& c = fields[name].components;
    if (!c.count("data") || !c.count("positions")) continue;
    if (c.at("positions") != mc.at("positions") && values(c.at("positions")) != pos_v) continue;
    const DxArray& da = array(c.at("data"));
    const std::vector<float> d = values(c.at("data"));
    const int k = da.rank == 0 ? 1 : da.shape;
    std::vector<float> f(size_t(da.items));
    for (int64_t i = 0; i < da.items; ++i) {
      double s = 0;
      for (int j = 0; j < k; ++j) s += double(d[size_t(i * k + j)]) * d[size_t(i * k + j)];
      f[size_t(i)] = k == 1 ? d[size_t(i)] : float(std::sqrt(s));
    }
    const bool per_cell = da.dep == "connections";
    m->fields.push_back({k == 1 ? name : name + "_magnitude", per_cell, std::move(f)});
  }
  return m;
}

}  // namespace optivol

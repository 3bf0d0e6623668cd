// Gmsh meshes (.msh), format versions 2.2 and 4.1, ASCII and binary
// (Gmsh reference manual, "MSH file format"): $Nodes, $Elements, and point
// fields from $NodeData (1 component, or 3 read as their magnitude, as the
// VTK readers do). Volume elements are tets, hexahedra, prisms and pyramids,
// first order or the corner nodes of higher-order ones; points, lines and
// surfaces are counted as skipped. Other sections are skipped. Debian's only
// Gmsh library is Gmsh itself with OpenCASCADE behind it, far too heavy for a
// reader of this size (docs/design.md).
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "optivol/bulk_allocator.h"
#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/header_text.h"
#include "optivol/util/mapped_file.h"

namespace optivol {

namespace {

// Element type -> (dimension, node count, corner count).
struct ElementInfo {
  int dim, nodes, corners;
};
bool element_info(int type, ElementInfo& e) {
  switch (type) {
    case 15: e = {0, 1, 1}; return true;   // point
    case 1: e = {1, 2, 2}; return true;    // line
    case 8: e = {1, 3, 2}; return true;    // line3
    case 2: e = {2, 3, 3}; return true;    // triangle
    case 9: e = {2, 6, 3}; return true;    // triangle6
    case 3: e = {2, 4, 4}; return true;    // quad
    case 10: e = {2, 9, 4}; return true;   // quad9
    case 16: e = {2, 8, 4}; return true;   // quad8
    case 4: e = {3, 4, 4}; return true;    // tetrahedron
    case 11: e = {3, 10, 4}; return true;  // tetrahedron10
    case 5: e = {3, 8, 8}; return true;    // hexahedron
    case 12: e = {3, 27, 8}; return true;  // hexahedron27
    case 17: e = {3, 20, 8}; return true;  // hexahedron20
    case 6: e = {3, 6, 6}; return true;    // prism
    case 13: e = {3, 18, 6}; return true;  // prism18
    case 18: e = {3, 15, 6}; return true;  // prism15
    case 7: e = {3, 5, 5}; return true;    // pyramid
    case 14: e = {3, 14, 5}; return true;  // pyramid14
    case 19: e = {3, 13, 5}; return true;  // pyramid13
    default: return false;
  }
}

class Reader {
 public:
  explicit Reader(const std::string& path) : m_path(path), m_file(path) {
    m_p = reinterpret_cast<const char*>(m_file.data());
    m_n = m_file.size();
  }

  std::shared_ptr<TetMesh> read() {
    auto mesh = std::make_shared<TetMesh>(m_path);
    bool have_format = false, have_nodes = false, have_elements = false;
    std::vector<std::pair<std::string, std::vector<std::pair<int64_t, double>>>> node_data;
    while (m_pos < m_n) {
      const std::string line = trim(next_line(m_p, m_n, m_pos));
      if (line.empty()) continue;
      if (line == "$MeshFormat") {
        read_format();
        have_format = true;
      } else if (line == "$Nodes") {
        need(have_format, "$Nodes before $MeshFormat");
        read_nodes(*mesh);
        have_nodes = true;
      } else if (line == "$Elements") {
        need(have_nodes, "$Elements before $Nodes");
        read_elements(*mesh);
        have_elements = true;
      } else if (line == "$NodeData") {
        need(have_nodes, "$NodeData before $Nodes");
        read_node_data(*mesh);
      } else if (line.size() > 1 && line[0] == '$' && line.compare(0, 4, "$End") != 0) {
        skip_section(line.substr(1));
      } else {
        bad("unexpected line '" + line.substr(0, 40) + "'");
      }
    }
    need(have_format, "no $MeshFormat section");
    need(have_nodes && have_elements, "no $Nodes or $Elements section");
    mesh->set_skipped_cells(m_skipped);
    mesh->finalize();
    return mesh;
  }

 private:
  [[noreturn]] void bad(const std::string& why) const { fail(m_path, why); }
  void need(bool ok, const std::string& why) const {
    if (!ok) bad(why);
  }

  std::string line() { return trim(next_line(m_p, m_n, m_pos)); }
  std::vector<std::string> words() { return split_ws(line()); }
  long long integer(const std::string& s) { return parse_integer(s, m_path); }
  double number(const std::string& s) { return parse_number(s, m_path); }

  template <class T>
  T bin() {
    if (m_pos + sizeof(T) > m_n) bad("binary data runs past the end of the file");
    T v;
    std::memcpy(&v, m_p + m_pos, sizeof(T));
    m_pos += sizeof(T);
    return v;
  }
  // An ASCII integer token (across line breaks), for the ASCII sections.
  long long token_int() { return integer(token()); }
  double token_number() { return number(token()); }
  std::string token() {
    while (m_pos < m_n && std::strchr(" \t\r\n", m_p[m_pos])) ++m_pos;
    const size_t start = m_pos;
    while (m_pos < m_n && !std::strchr(" \t\r\n", m_p[m_pos])) ++m_pos;
    if (start == m_pos) bad("the file ends inside a section");
    return std::string(m_p + start, m_pos - start);
  }
  // A tag or count of version 4.1: size_t in binary files, text otherwise.
  int64_t count() { return m_binary ? int64_t(bin<uint64_t>()) : token_int(); }
  void expect_end(const char* section) {
    std::string l = line();
    while (l.empty() && m_pos < m_n) l = line();  // blank lines before it (a loop: any number of them)
    if (l != std::string("$End") + section)
      bad(std::string("expected $End") + section + ", got '" + l.substr(0, 40) + "'");
  }

  void read_format() {
    const auto w = words();
    if (w.size() < 3) bad("$MeshFormat needs 'version file-type data-size'");
    const double version = number(w[0]);
    m_binary = integer(w[1]) == 1;
    m_v4 = version >= 4.0;
    if (!(version == 2.2 || version == 2.0 || version == 2.1 || version == 4.1))
      bad("Gmsh format version " + w[0] + " is not supported (2.2 or 4.1)");
    if (m_binary) {
      if (integer(w[2]) != 8) bad("binary Gmsh files must have data-size 8");
      if (bin<int32_t>() != 1) bad("binary Gmsh file of the other byte order");
    }
    expect_end("MeshFormat");
  }

  int32_t point_index(int64_t tag) const {
    const auto it = m_node.find(tag);
    if (it == m_node.end())
      fail(m_path, "an element references node " + std::to_string(tag) + ", which is not defined");
    return it->second;
  }

  void add_node(TetMesh& m, int64_t tag, double x, double y, double z) {
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      bad("node " + std::to_string(tag) + " is not finite");
    if (!m_node.emplace(tag, int32_t(m.points.size())).second) bad("node " + std::to_string(tag) + " is defined twice");
    m.points.push_back(Vec3(float(x), float(y), float(z)));
  }

  // A node takes at least 8 bytes of text ("1 0 0 0\n") or 24 of binary
  // coordinates: a count the rest of the file cannot hold is refused before
  // anything is allocated for it.
  void fits(int64_t nodes) const {
    const size_t each = m_binary ? 24 : 8, left = m_n - m_pos;
    if (uint64_t(nodes) > left / each)
      bad("the header claims " + std::to_string(nodes) + " nodes, more than the " + std::to_string(left) +
          " bytes left in the file can hold (truncated file or a header that lies)");
  }

  void read_nodes(TetMesh& m) {
    if (!m_v4) {
      // Version 2: the count is a text line even in binary files.
      const int64_t n = integer(line());
      if (n < 0 || n > (int64_t(1) << 31)) bad("absurd node count " + std::to_string(n));
      fits(n);
      check_memory(m_path, "its " + std::to_string(n) + " nodes", size_t(n) * sizeof(Vec3));
      m.points.reserve(size_t(n));
      for (int64_t i = 0; i < n; ++i) {
        if (m_binary) {
          const int32_t tag = bin<int32_t>();
          const double x = bin<double>(), y = bin<double>(), z = bin<double>();
          add_node(m, tag, x, y, z);
        } else {
          const int64_t tag = token_int();
          const double x = token_number(), y = token_number(), z = token_number();
          add_node(m, tag, x, y, z);
        }
      }
    } else {
      const int64_t blocks = count();
      const int64_t total = count();
      count();
      count();
      if (total < 0 || total > (int64_t(1) << 31) || blocks < 0 || blocks > total + 1) bad("absurd node count");
      fits(total);
      check_memory(m_path, "its " + std::to_string(total) + " nodes", size_t(total) * sizeof(Vec3));
      m.points.reserve(size_t(total));
      for (int64_t b = 0; b < blocks; ++b) {
        int32_t parametric;
        int64_t nb;
        if (m_binary) {
          bin<int32_t>();
          bin<int32_t>();
          parametric = bin<int32_t>();
          nb = int64_t(bin<uint64_t>());
        } else {
          token_int();
          token_int();
          parametric = int32_t(token_int());
          nb = token_int();
        }
        if (parametric) bad("parametric node coordinates are not supported");
        if (nb < 0 || nb > total) bad("absurd node block size");
        std::vector<int64_t> tags(static_cast<size_t>(nb));
        for (auto& t : tags) t = count();
        for (int64_t i = 0; i < nb; ++i) {
          double c[3];
          for (double& v : c) v = m_binary ? bin<double>() : token_number();
          add_node(m, tags[size_t(i)], c[0], c[1], c[2]);
        }
      }
    }
    expect_end("Nodes");
  }

  void add_element(TetMesh& m, int type, const int64_t* nodes) {
    ElementInfo e;
    if (!element_info(type, e)) bad("unknown element type " + std::to_string(type));
    if (e.dim < 3) {
      ++m_skipped;
      return;
    }
    int32_t v[8];
    for (int k = 0; k < e.corners; ++k) v[k] = point_index(nodes[k]);
    switch (e.corners) {
      case 4: m.add_tetrahedron({v[0], v[1], v[2], v[3]}); break;
      case 8: m.add_hexahedron({v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]}); break;
      case 6: m.add_wedge({v[0], v[1], v[2], v[3], v[4], v[5]}); break;
      case 5: m.add_pyramid({v[0], v[1], v[2], v[3], v[4]}); break;
    }
  }

  void read_elements(TetMesh& m) {
    std::vector<int64_t> nodes(27);
    if (!m_v4) {
      const int64_t n = integer(line());
      if (n < 0 || n > (int64_t(1) << 31)) bad("absurd element count " + std::to_string(n));
      if (!m_binary) {
        for (int64_t i = 0; i < n; ++i) {
          token_int();  // tag
          const int type = int(token_int());
          const int64_t ntags = token_int();
          if (ntags < 0 || ntags > 64) bad("absurd tag count");
          for (int64_t k = 0; k < ntags; ++k) token_int();
          ElementInfo e;
          if (!element_info(type, e)) bad("unknown element type " + std::to_string(type));
          for (int k = 0; k < e.nodes; ++k) nodes[size_t(k)] = token_int();
          add_element(m, type, nodes.data());
        }
      } else {
        int64_t done = 0;
        while (done < n) {
          const int type = bin<int32_t>(), follow = bin<int32_t>(), ntags = bin<int32_t>();
          ElementInfo e;
          if (!element_info(type, e)) bad("unknown element type " + std::to_string(type));
          if (follow <= 0 || follow > n - done || ntags < 0 || ntags > 64) bad("corrupt element block header");
          for (int i = 0; i < follow; ++i) {
            bin<int32_t>();
            for (int k = 0; k < ntags; ++k) bin<int32_t>();
            for (int k = 0; k < e.nodes; ++k) nodes[size_t(k)] = bin<int32_t>();
            add_element(m, type, nodes.data());
          }
          done += follow;
        }
      }
    } else {
      const int64_t blocks = count();
      const int64_t total = count();
      count();
      count();
      if (total < 0 || total > (int64_t(1) << 31) || blocks < 0 || blocks > total + 1) bad("absurd element count");
      for (int64_t b = 0; b < blocks; ++b) {
        int type;
        int64_t nb;
        if (m_binary) {
          bin<int32_t>();
          bin<int32_t>();
          type = bin<int32_t>();
          nb = int64_t(bin<uint64_t>());
        } else {
          token_int();
          token_int();
          type = int(token_int());
          nb = token_int();
        }
        ElementInfo e;
        if (!element_info(type, e)) bad("unknown element type " + std::to_string(type));
        if (nb < 0 || nb > total) bad("absurd element block size");
        for (int64_t i = 0; i < nb; ++i) {
          count();  // tag
          for (int k = 0; k < e.nodes; ++k) nodes[size_t(k)] = count();
          add_element(m, type, nodes.data());
        }
      }
    }
    expect_end("Elements");
  }

  void read_node_data(TetMesh& m) {
    // String tags (the first is the field's name), real tags, integer tags
    // (time step, components, entries), then "tag value..." per entry.
    const int64_t nstr = integer(line());
    if (nstr < 0 || nstr > 16) bad("absurd $NodeData string tag count");
    std::string name = "nodedata" + std::to_string(m.fields.size());
    for (int64_t i = 0; i < nstr; ++i) {
      std::string s = line();
      if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
      if (i == 0) name = s;
    }
    const int64_t nreal = integer(line());
    if (nreal < 0 || nreal > 16) bad("absurd $NodeData real tag count");
    for (int64_t i = 0; i < nreal; ++i) line();
    const int64_t nint = integer(line());
    if (nint < 3 || nint > 16) bad("$NodeData needs 3 integer tags (step, components, entries)");
    std::vector<long long> it;
    for (int64_t i = 0; i < nint; ++i) it.push_back(integer(line()));
    const long long comps = it[1], entries = it[2];
    if (!(comps == 1 || comps == 3 || comps == 9))
      bad("$NodeData '" + name + "' has " + std::to_string(comps) + " components");
    if (entries < 0 || entries > (long long)(m.points.size())) bad("$NodeData '" + name + "' has too many entries");
    MeshField f{comps == 1 ? name : name + "_magnitude", false, std::vector<float>(m.points.size(), NAN)};
    for (long long i = 0; i < entries; ++i) {
      const int64_t tag = m_binary ? bin<int32_t>() : token_int();
      double s = 0;
      for (long long c = 0; c < comps; ++c) {
        const double v = m_binary ? bin<double>() : token_number();
        s += comps == 1 ? v : v * v;
      }
      const auto p = m_node.find(tag);
      if (p == m_node.end())
        bad("$NodeData '" + name + "' names node " + std::to_string(tag) + ", which is not defined");
      f.values[size_t(p->second)] = float(comps == 1 ? s : std::sqrt(s));
    }
    for (float v : f.values)
      if (std::isnan(v)) bad("$NodeData '" + name + "' does not give a value for every node");
    if (comps != 9) m.fields.push_back(std::move(f));  // tensors: not rendered
    expect_end("NodeData");
  }

  void skip_section(const std::string& name) {
    // Binary sections may hold any bytes: find the end marker at a line start.
    const std::string marker = "\n$End" + name;
    const char* hit = static_cast<const char*>(memmem(m_p + m_pos - 1, m_n - m_pos + 1, marker.data(), marker.size()));
    if (!hit) bad("section $" + name + " has no $End" + name);
    m_pos = size_t(hit - m_p) + 1;
    line();
  }

  std::string m_path;
  MappedFile m_file;
  const char* m_p = nullptr;
  size_t m_n = 0, m_pos = 0;
  bool m_binary = false, m_v4 = false;
  std::unordered_map<int64_t, int32_t> m_node;
  size_t m_skipped = 0;
};

}  // namespace

std::shared_ptr<TetMesh> read_gmsh(const std::string& path) { return Reader(path).read(); }

}  // namespace optivol

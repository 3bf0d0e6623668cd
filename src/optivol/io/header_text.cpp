#include "optivol/io/header_text.h"

#include <cerrno>
#include <cstdlib>
#include <sstream>

#include "optivol/error.h"

namespace optivol {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

std::string next_line(const char* p, size_t n, size_t& pos) {
  size_t eol = pos;
  while (eol < n && p[eol] != '\n') ++eol;
  std::string line(p + pos, eol - pos);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  pos = eol < n ? eol + 1 : n;
  return line;
}

std::vector<std::string> split_ws(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  std::string w;
  while (in >> w) out.push_back(w);
  return out;
}

std::vector<double> parse_number_list(const std::string& s, char sep, const std::string& where) {
  std::vector<double> out;
  std::stringstream in(s);
  std::string part;
  while (std::getline(in, part, sep)) out.push_back(parse_number(part, where));
  return out;
}

double parse_number(const std::string& s, const std::string& where) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE) fail(where, "'" + s + "' is not a number");
  return v;
}

long long parse_integer(const std::string& s, const std::string& where) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE) fail(where, "'" + s + "' is not an integer");
  return v;
}

std::string sibling_path(const std::string& path, const std::string& name) {
  if (!name.empty() && name[0] == '/') return name;
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? name : path.substr(0, slash + 1) + name;
}

}  // namespace optivol

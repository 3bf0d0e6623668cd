// Small helpers for the text headers of NRRD and MetaImage.
#pragma once

#include <string>
#include <vector>

namespace optivol {

std::string trim(const std::string& s);
// The line starting at `pos` in p[0..n) without its '\n' (and a '\r' before
// it); advances `pos` past it.
std::string next_line(const char* p, size_t n, size_t& pos);
std::vector<std::string> split_ws(const std::string& s);
// Parses a number; throws naming `where` (file and field).
double parse_number(const std::string& s, const std::string& where);
long long parse_integer(const std::string& s, const std::string& where);
// Numbers separated by `sep` ("1,2,3"); throws naming `where`.
std::vector<double> parse_number_list(const std::string& s, char sep, const std::string& where);
// Directory of `path` joined with a relative `name` (absolute names pass through).
std::string sibling_path(const std::string& path, const std::string& name);

}  // namespace optivol

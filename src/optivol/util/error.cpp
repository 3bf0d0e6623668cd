#include "optivol/error.h"

#include <cstdio>

namespace optivol {

std::string one_line(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += ' ';
    } else if (u < 0x20 || u == 0x7f) {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02x", u);
      out += b;
    } else {
      out += c;
    }
  }
  return out;
}

void fail(const std::string& file, const std::string& message) {
  if (file.empty()) throw Error(one_line(message));
  throw Error(one_line(file + ": " + message));
}

}  // namespace optivol

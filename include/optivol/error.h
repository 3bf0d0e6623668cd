// The one exception type of optivol's host code (DESIGN.md §4, Errors at the
// edges). The message names the file, scene key or byte offset at fault; the
// CLI prints it and exits non-zero. Kernels never throw.
#pragma once

#include <stdexcept>
#include <string>

namespace optivol {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// "FILE: message" (or just message when file is empty), on one line: control
// bytes in either (a newline, a NUL in a name taken from JSON) are escaped.
[[noreturn]] void fail(const std::string& file, const std::string& message);
// `s` with its control bytes escaped ("\n", "\x00"), as fail writes them.
std::string one_line(const std::string& s);

// fn() through a library that reports by exception (OpenEXR, OpenVDB,
// NanoVDB): its std::exception becomes an Error naming `file`, `what`
// before the library's message; optivol's own Errors pass as they are.
template <class Fn>
auto library_call(const std::string& file, const std::string& what, Fn&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail(file, what + e.what());
  }
}

}  // namespace optivol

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

// "FILE: message" (or just message when file is empty).
[[noreturn]] void fail(const std::string& file, const std::string& message);

}  // namespace optivol

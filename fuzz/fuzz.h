// What every fuzz target shares (docs/reliability.md, "Fuzzing"): the
// input's files in the virtual file layer (util/mapped_file.h), the answer
// that bad input must get, and a memory limit that refuses claimed sizes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "optivol/bulk_allocator.h"
#include "optivol/error.h"
#include "optivol/util/mapped_file.h"

namespace optivol::fuzz {

// Where a target's files live in the virtual file layer.
inline constexpr const char* kDir = "/fuzz/";
// Separates the files of one input (a header, then its data file); the
// text formats' dictionaries hold it.
inline constexpr std::string_view kNextFile = "\n--optivol-fuzz-next-file--\n";

// The input cut at kNextFile into at most `n` parts (the last one holds
// the rest, separators included).
inline std::vector<std::string> parts(const uint8_t* data, size_t size, size_t n) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> out;
  size_t at = 0;
  while (out.size() + 1 < n) {
    const size_t cut = in.find(kNextFile, at);
    if (cut == std::string_view::npos) break;
    out.emplace_back(in.substr(at, cut - at));
    at = cut + kNextFile.size();
  }
  out.emplace_back(in.substr(at));
  return out;
}

// Once per process: large arrays over 256 MiB are refused (a header may
// claim any size; the readers must refuse it before allocating, by the
// limit's Error), well below libFuzzer's 2 GiB RSS limit.
inline void init_limits() {
  static const bool once = [] {
    set_memory_limit(size_t(256) << 20);
    return true;
  }();
  (void)once;
}

// Runs `f` on bad or good input. An optivol::Error is the answer bad input
// must get; its message must be one line that names one of `names` (the
// file, or the source the target gave) or starts with `starts_with`.
// Anything else (another exception, a crash, a sanitizer report, a leak, a
// hang, large arrays left held) is a finding: another exception escapes to
// std::terminate, which libFuzzer reports.
template <class F>
int run(const std::vector<std::string>& names, F&& f, const char* starts_with = nullptr) {
  init_limits();
  try {
    f();
  } catch (const Error& e) {
    const std::string what = e.what();
    bool named = false;
    for (const std::string& n : names) named = named || (!n.empty() && what.find(n) != std::string::npos);
    named = named || (starts_with && what.rfind(starts_with, 0) == 0);
    if (!named || what.find('\n') != std::string::npos) {
      std::fprintf(stderr, "optivol fuzz: the error does not name '%s' on one line: %s\n", names.front().c_str(),
                   what.c_str());
      std::abort();
    }
  }
  clear_memory_files();
  if (memory_in_use() != 0) {
    std::fprintf(stderr, "optivol fuzz: %zu bytes of large arrays still held after the input\n", memory_in_use());
    std::abort();
  }
  return 0;
}

inline std::string path(const char* name) { return std::string(kDir) + name; }

}  // namespace optivol::fuzz

// Atomic file output: write to a temporary name in the same folder, then
// sync it and rename it, so that a failure, a kill or a crash leaves the old
// file or the whole new one, never a part (Cli.KilledWhileWritingLeavesTheOldFileOrTheWholeNewOne).
#pragma once

#include <functional>
#include <string>

namespace optivol {

// Calls write(tmp_path); on success renames tmp_path to path, on any exception
// removes tmp_path and rethrows.
void write_atomically(const std::string& path, const std::function<void(const std::string& tmp_path)>& write);

}  // namespace optivol

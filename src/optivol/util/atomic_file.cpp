#include "optivol/util/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "optivol/error.h"

namespace optivol {

void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write) {
  // The folder first: its absence is the user's error, named as such (not
  // as the temporary file's).
  std::error_code ec;
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  if (!folder.empty() && !std::filesystem::is_directory(folder, ec))
    fail(path, "cannot write: the folder '" + folder.string() + "' does not exist");
  if (std::filesystem::is_directory(path, ec)) fail(path, "cannot write: it is a folder");
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  try {
    write(tmp);
    // On disk before the rename, so that a crash of the machine (not only
    // of optivol) cannot leave the new name on an empty file.
    const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 || ::fsync(fd) != 0) {
      const int e = errno;
      if (fd >= 0) ::close(fd);
      fail(path, std::string("cannot write: ") + std::strerror(e));
    }
    ::close(fd);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    fail(path, std::string("cannot write: ") + std::strerror(e));
  }
  // The rename itself, on disk: the folder synced (best effort).
  const int dir = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    (void)::fsync(dir);
    ::close(dir);
  }
}

}  // namespace optivol

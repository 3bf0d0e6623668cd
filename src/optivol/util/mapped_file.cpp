#include "optivol/util/mapped_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <utility>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"

namespace optivol {

MappedFile::MappedFile(const std::string& path) : m_path(path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(path, std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    fail(path, "not a regular file");
  }
  m_size = size_t(st.st_size);
  if (m_size > 0) {
    void* p = ::mmap(nullptr, m_size, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p == MAP_FAILED) {
      ::close(fd);
      fail(path, std::string("cannot map: ") + std::strerror(errno));
    }
    m_data = static_cast<const uint8_t*>(p);
  }
  ::close(fd);
}

MappedFile::~MappedFile() {
  if (m_data) ::munmap(const_cast<uint8_t*>(m_data), m_size);
}

MappedFile::MappedFile(MappedFile&& o) noexcept
    : m_data(std::exchange(o.m_data, nullptr)), m_size(std::exchange(o.m_size, 0)), m_path(std::move(o.m_path)) {}

MappedFile& MappedFile::operator=(MappedFile&& o) noexcept {
  if (this != &o) {
    if (m_data) ::munmap(const_cast<uint8_t*>(m_data), m_size);
    m_data = std::exchange(o.m_data, nullptr);
    m_size = std::exchange(o.m_size, 0);
    m_path = std::move(o.m_path);
  }
  return *this;
}

void read_file_range(const std::string& path, uint64_t offset, size_t n, void* out, const std::string& source) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(source, std::string("cannot open: ") + std::strerror(errno));
  constexpr size_t kChunk = size_t(32) << 20;
  std::atomic<bool> short_read{false};
  std::atomic<int> error{0};
  parallel_for((n + kChunk - 1) / kChunk, 0, [&](size_t c) {
    size_t at = c * kChunk;
    const size_t end = std::min(n, at + kChunk);
    while (at < end) {
      const ssize_t r = ::pread(fd, static_cast<uint8_t*>(out) + at, end - at, off_t(offset + at));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) {
        if (r < 0) error = errno;
        short_read = true;
        return;
      }
      at += size_t(r);
    }
  });
  ::close(fd);
  if (error) fail(source, std::string("cannot read: ") + std::strerror(error));
  if (short_read)
    fail(source, "the file ended before its " + std::to_string(n) + " bytes of samples at offset " +
                     std::to_string(offset) + " (truncated while reading?)");
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace optivol

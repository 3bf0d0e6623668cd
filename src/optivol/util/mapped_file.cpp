#include "optivol/util/mapped_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <utility>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/bulk_allocator.h"
#include "optivol/error.h"

namespace optivol {

namespace {
std::atomic<bool> g_any_memory_file{false};
std::mutex g_memory_mutex;
std::map<std::string, std::shared_ptr<const std::string>>& memory_files() {
  static std::map<std::string, std::shared_ptr<const std::string>> files;
  return files;
}
// A name with a NUL byte (a JSON string may hold one) would open the file
// named by its part before the NUL: refused.
constexpr const char* kNulInName = "a file name must not hold a NUL byte";
bool has_nul(const std::string& path) { return path.find('\0') != std::string::npos; }
void check_name(const std::string& path) {
  if (has_nul(path)) fail(path, kNulInName);
}
}  // namespace

std::shared_ptr<const std::string> memory_file(const std::string& path) {
  if (!g_any_memory_file.load(std::memory_order_relaxed)) return nullptr;
  const std::lock_guard<std::mutex> lock(g_memory_mutex);
  const auto it = memory_files().find(path);
  return it == memory_files().end() ? nullptr : it->second;
}

void set_memory_file(const std::string& path, std::string bytes) {
  const std::lock_guard<std::mutex> lock(g_memory_mutex);
  memory_files()[path] = std::make_shared<const std::string>(std::move(bytes));
  g_any_memory_file = true;
}

void clear_memory_files() {
  const std::lock_guard<std::mutex> lock(g_memory_mutex);
  memory_files().clear();
  g_any_memory_file = false;
}

FileStatus file_status(const std::string& path) {
  FileStatus s;
  if (const auto m = memory_file(path)) {
    s.exists = true;
    s.size = m->size();
    return s;
  }
  if (has_nul(path)) {
    s.problem = kNulInName;
    return s;
  }
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) {
    s.problem = ec ? ec.message() : "No such file or directory";
    return s;
  }
  s.exists = true;
  s.directory = std::filesystem::is_directory(st);
  if (std::filesystem::is_regular_file(st)) s.size = std::filesystem::file_size(path, ec);
  return s;
}

MappedFile::MappedFile(const std::string& path) : m_path(path) {
  if ((m_memory = memory_file(path))) {
    m_data = reinterpret_cast<const uint8_t*>(m_memory->data());
    m_size = m_memory->size();
    return;
  }
  check_name(path);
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
  if (m_data && !m_memory) ::munmap(const_cast<uint8_t*>(m_data), m_size);
}

MappedFile::MappedFile(MappedFile&& o) noexcept
    : m_data(std::exchange(o.m_data, nullptr)),
      m_size(std::exchange(o.m_size, 0)),
      m_path(std::move(o.m_path)),
      m_memory(std::move(o.m_memory)) {}

MappedFile& MappedFile::operator=(MappedFile&& o) noexcept {
  if (this != &o) {
    if (m_data && !m_memory) ::munmap(const_cast<uint8_t*>(m_data), m_size);
    m_data = std::exchange(o.m_data, nullptr);
    m_size = std::exchange(o.m_size, 0);
    m_path = std::move(o.m_path);
    m_memory = std::move(o.m_memory);
  }
  return *this;
}

void read_file_range(const std::string& path, uint64_t offset, size_t n, void* out, const std::string& source) {
  if (const auto m = memory_file(path)) {
    if (offset > m->size() || n > m->size() - offset)
      fail(source,
           "the file ended before its " + std::to_string(n) + " bytes of samples at offset " + std::to_string(offset));
    if (n) std::memcpy(out, m->data() + offset, n);
    return;
  }
  check_name(path);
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
  if (const auto m = memory_file(path)) return *m;
  check_name(path);
  if (file_status(path).directory) fail(path, "cannot read: it is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, std::string("cannot open: ") + std::strerror(errno));
  // Headers, scenes and compressed payloads: at most the memory limit, or
  // 1 GiB (a device such as /dev/zero named as a scene ends here too).
  const size_t most = std::min(memory_limit(), size_t(1) << 30);
  std::string text;
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, size_t(in.gcount()));
    if (text.size() > most) fail(path, "is larger than " + format_bytes(most) + ": not a file optivol reads whole");
  }
  return text;
}

}  // namespace optivol

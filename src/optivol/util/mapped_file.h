// Read-only memory mapping of a whole file (host only).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace optivol {

class MappedFile {
 public:
  MappedFile() = default;
  // Throws optivol::Error naming the file when it cannot be opened or mapped.
  explicit MappedFile(const std::string& path);
  ~MappedFile();
  MappedFile(MappedFile&& o) noexcept;
  MappedFile& operator=(MappedFile&& o) noexcept;
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  const uint8_t* data() const { return m_data; }
  size_t size() const { return m_size; }
  const std::string& path() const { return m_path; }

 private:
  const uint8_t* m_data = nullptr;
  size_t m_size = 0;
  std::string m_path;
  std::shared_ptr<const std::string> m_memory;  // a memory file's bytes (below), not mapped
};

// A small virtual file layer. Bytes registered under a path are what
// MappedFile, read_file_range, read_text_file and file_status give for that
// path; the disk is not asked. The fuzz targets (fuzz/, docs/reliability.md)
// feed a reader this way, a header and its data file as two such files.
// Nothing else registers any; with none registered every call goes to the
// disk at the cost of one relaxed atomic load.
void set_memory_file(const std::string& path, std::string bytes);
void clear_memory_files();
// The bytes registered under `path`, or null (for readers of a library that
// takes a stream: GDCM's, io/dicom).
std::shared_ptr<const std::string> memory_file(const std::string& path);

// What a path is: a memory file first, else the file system's answer.
struct FileStatus {
  bool exists = false;
  bool directory = false;
  uint64_t size = 0;    // of a regular file
  std::string problem;  // why it cannot be read, when !exists ("No such file or directory")
};
FileStatus file_status(const std::string& path);

// Bytes [offset, offset + n) of file `path` into out, read by pread in
// parallel chunks; throws naming `source` when the file holds fewer bytes.
// (What a large uncompressed payload is read with rather than referenced in
// a memory map: reading into huge pages (bulk_allocator.h) costs a tenth of
// the first touches of a map's 4 KiB file pages on this project's VMs, and
// every later access avoids their TLB misses; docs/performance.md.)
void read_file_range(const std::string& path, uint64_t offset, size_t n, void* out, const std::string& source);

// Whole file into memory (for small headers and compressed payloads).
// Throws naming the file when it is missing or a directory.
std::string read_text_file(const std::string& path);

}  // namespace optivol

// Decoding of the sample payload shared by the header-plus-data readers
// (raw + JSON sidecar, NRRD, NIfTI-1, MetaImage): raw or zlib/gzip encoding,
// either byte order, any stored sample type. Payloads are read into memory
// the volume owns (samples in the host's byte order and a kernel sample
// type kept as read, not converted), so that a data file truncated or
// replaced while optivol runs cannot fault the renderer; only payloads
// beyond half the machine's memory are memory-mapped.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "optivol/field/volume.h"

namespace optivol {

enum class StoredType { U8, I8, I16, U16, I32, U32, F32, F64 };
StoredType parse_stored_type(const std::string& name, const std::string& where);
size_t stored_size(StoredType t);

struct PayloadSpec {
  std::string data_file;      // file holding the samples
  uint64_t offset = 0;        // bytes to skip in data_file before the payload (before decoding)
  bool gzip = false;          // zlib or gzip stream from `offset` on
  uint64_t skip_decoded = 0;  // with gzip: decoded bytes before the samples
  bool big_endian = false;
  bool data_at_end = false;  // the payload is the last bytes of the file (offset ignored)
  StoredType type = StoredType::U8;
  double slope = 1, intercept = 0;  // value = slope * stored + intercept
  GridGeometry geometry;
};

// `source` names the file the user gave (the header) in errors.
std::shared_ptr<Volume> load_payload(const PayloadSpec& spec, const std::string& source);

// Streaming inflate (gzip or zlib, detected) over a memory range.
class Inflater {
 public:
  Inflater(const uint8_t* data, size_t size, std::string source);
  ~Inflater();
  Inflater(const Inflater&) = delete;
  Inflater& operator=(const Inflater&) = delete;
  // Fills exactly n bytes or throws naming the source (truncated or corrupt stream).
  void read(void* out, size_t n);
  void skip(size_t n);
  size_t produced() const { return m_produced; }

 private:
  struct State;
  std::unique_ptr<State> m_state;
  std::string m_source;
  size_t m_produced = 0;
};

}  // namespace optivol
